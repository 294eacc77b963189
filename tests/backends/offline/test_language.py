from hypothesis import given, settings
from hypothesis import strategies as st

from procompnav.backends.offline.language import (
    CONTRADICTED,
    ENTAILED,
    NEUTRAL,
    Claim,
    Nearby,
    ObjectFacts,
    claims_of,
    judge,
    judge_all,
    parse_claims,
    parse_description,
    render_claim,
    render_description,
)
from procompnav.backends.offline.proposer import atoms
from procompnav.backends.offline.vocabulary import default_vocabulary

V = default_vocabulary()
COLORS = V.values["color"]
SHAPES = V.values["shape"]
CATS = V.values["category"]
RELS = ("on_top_of", "under", "next_to", None)


def opt(values):
    return st.one_of(st.none(), st.sampled_from(values))


nearby_st = st.builds(Nearby, st.sampled_from(RELS), st.sampled_from(CATS), opt(COLORS), opt(SHAPES))
facts_st = st.builds(
    lambda c, s, m, z, r, nb: ObjectFacts.make(
        {"color": c, "shape": s, "material": m, "size": z, "room": r}, nb
    ),
    opt(COLORS),
    opt(SHAPES),
    opt(V.values["material"]),
    opt(V.values["size"]),
    opt(V.values["room"]),
    st.lists(nearby_st, max_size=6),
)
# the word the object is called by: a canonical category or a synonym the agent may be told
target_st = st.sampled_from([*CATS, "cupboard", "couch", "television", "fridge", "bookcase"])


@settings(max_examples=300, deadline=None)
@given(facts_st, target_st, st.integers(0, 10_000))
def test_render_then_parse_gives_the_same_facts(facts, target, seed):
    text = render_description(facts, target, seed)
    assert parse_description(text, target) == facts, text


@settings(max_examples=100, deadline=None)
@given(facts_st, st.lists(nearby_st, max_size=2), target_st)
def test_negative_facts_round_trip(facts, absent, target):
    f = ObjectFacts.make(
        dict(facts.own),
        facts.nearby,
        absent=[Nearby(a.relation, a.category) for a in absent],
        not_own=[("color", "red")] if facts.get("color") != "red" else [],
    )
    assert parse_description(render_description(f, target, None), target) == f


@settings(max_examples=200, deadline=None)
@given(facts_st, target_st)
def test_every_claim_phrase_parses_back_to_itself(facts, target):
    for claim in atoms(facts):
        phrase = render_claim(claim)
        assert len(phrase.split()) <= 10
        assert parse_claims(phrase, target) == [claim], phrase


def test_wording_varies_with_the_seed_but_is_deterministic():
    f = ObjectFacts.make({"color": "red", "shape": "rectangular"}, [Nearby("on_top_of", "box", "blue")])
    texts = {render_description(f, "cabinet", s) for s in range(20)}
    assert len(texts) > 3
    assert render_description(f, "cabinet", 7) == render_description(f, "cabinet", 7)


def test_attribute_phrases_of_the_brief():
    assert parse_claims("red box nearby", "cabinet") == [Claim("nearby", Nearby(None, "box", "red"))]
    assert parse_claims("a TV on top", "cabinet") == [Claim("nearby", Nearby("on_top_of", "tv"))]
    assert parse_claims("wooden", "cabinet") == [Claim("material", "wood")]
    assert parse_claims("has a blue vase next to it", "cabinet") == [
        Claim("nearby", Nearby("next_to", "vase", "blue"))
    ]
    assert parse_claims("large", "cabinet") == [Claim("size", "large")]
    assert parse_claims("round", "cabinet") == [Claim("shape", "round")]
    assert parse_claims("a television on top of it", "cabinet") == [
        Claim("nearby", Nearby("on_top_of", "tv"))
    ]
    assert parse_claims("no tv on top", "cabinet") == [
        Claim("nearby", Nearby("on_top_of", "tv"), negated=True)
    ]
    assert parse_claims("purple and shiny", "cabinet") == [Claim("color", "purple")]
    assert parse_claims("looks nice", "cabinet") == []


def test_category_synonyms_are_one_category():
    d = "The cupboard is red. Next to it there is a couch."
    assert parse_description(d, "cabinet") == ObjectFacts.make({"color": "red"}, [Nearby("next_to", "sofa")])


def test_free_wording_of_a_model_parses():
    d = (
        "A tall white cupboard with a small red box on top of it and a green plant beside it. "
        "Under the cupboard lies a grey rug."
    )
    f = parse_description(d, "cupboard")
    assert f.get("color") == "white" and f.get("shape") == "tall"
    assert set(f.nearby) == {
        Nearby("on_top_of", "box", "red"),
        Nearby("next_to", "plant", "green"),
        Nearby("under", "rug", "gray"),
    }


def test_judge_open_and_closed_world():
    f = ObjectFacts.make({"color": "red"}, [Nearby("on_top_of", "box", "blue")])
    assert judge(Claim("color", "red"), f) == ENTAILED
    assert judge(Claim("color", "blue"), f) == CONTRADICTED
    assert judge(Claim("material", "wood"), f) == NEUTRAL
    assert judge(Claim("material", "wood"), f, closed_world=True) == CONTRADICTED
    assert judge(Claim("nearby", Nearby(None, "box")), f) == ENTAILED
    assert judge(Claim("nearby", Nearby("on_top_of", "box", "red")), f) == CONTRADICTED  # the box is blue
    assert judge(Claim("nearby", Nearby("on_top_of", "tv")), f) == CONTRADICTED  # the top is in view
    assert judge(Claim("nearby", Nearby("next_to", "lamp")), f) == NEUTRAL
    assert judge(Claim("nearby", Nearby("on_top_of", "box"), negated=True), f) == CONTRADICTED
    nothing = ObjectFacts.make(absent=[Nearby("on_top_of", None)])
    assert judge(Claim("nearby", Nearby("on_top_of", "tv")), nothing) == CONTRADICTED
    assert judge(Claim("nearby", Nearby(None, "tv")), nothing) == NEUTRAL  # could be next to it


def test_conjunctions():
    f = ObjectFacts.make({"color": "red", "material": "wood"})
    assert judge_all(parse_claims("red and wooden", "cabinet"), f) == ENTAILED
    assert judge_all(parse_claims("red and metal", "cabinet"), f) == CONTRADICTED
    assert judge_all(parse_claims("red and large", "cabinet"), f) == NEUTRAL
    assert judge_all([], f) == NEUTRAL


def test_merge_replaces_and_clears_negations():
    a = ObjectFacts.make({"color": "red"}, absent=[Nearby("on_top_of", None)])
    b = ObjectFacts.make({"color": "blue"}, [Nearby("on_top_of", "box")])
    m = a.merged(b)
    assert (
        m.get("color") == "blue" and m.absent == () and claims_of(m)[-1].value == Nearby("on_top_of", "box")
    )
