import pytest

from procompnav.backends.offline.language import parse_description
from procompnav.backends.offline.reasoner import OfflineMatchingReasoner
from procompnav.users.knowledge import OracleKnowledge


@pytest.mark.parametrize(
    "attribute,truth",
    [
        ("red color", True),
        ("red", True),
        ("wooden", True),
        ("large", True),
        ("rectangular shape", True),
        ("in the kitchen", True),
        ("blue box nearby", True),
        ("a box on top", True),
        ("a blue square box on top", True),
        ("a lamp next to it", True),
        ("a rug under it", True),
        ("red and wooden", True),
        ("blue", False),
        ("metal", False),
        ("small", False),
        ("a tv on top", False),
        ("red box nearby", False),
        ("a lamp on top", False),
        ("in the bedroom", False),
        ("red and metal", False),
        ("looks nice", False),
        ("no tv on top", True),
        ("nothing on top", False),
        ("not blue", True),
    ],
)
def test_holds_is_the_closed_world_truth(scene, attribute, truth):
    assert OracleKnowledge(scene, 1).holds(attribute) is truth


def test_the_other_cabinet(scene):
    o = OracleKnowledge(scene, 6)
    assert o.holds("a yellow vase on top") and not o.holds("a box on top") and not o.holds("lamp nearby")


def test_answer_open_is_truthful_and_parseable(scene):
    o = OracleKnowledge(scene, 1)
    assert o.answer_open("What colour is the cabinet?") == "It is red."
    assert o.answer_open("What is it made of?") == "It is made of wood."
    assert o.answer_open("What is on top of the cabinet?") == "There is a blue square box on top of it."
    assert o.answer_open("What is under it?") == "There is a gray long rug under it."
    six = OracleKnowledge(scene, 6)
    assert six.answer_open("What is next to it?") == "There is nothing next to it."
    assert six.answer_open("Which room is it in?") == "It is in the kitchen."
    both = o.answer_open("What color and shape is it, and what is next to it?")
    assert both == "It is red and rectangular, with a white tall lamp next to it."
    for q in ("What is around it?", "Tell me about it.", "How big is it?"):
        answer = o.answer_open(q)
        assert answer.endswith(".") and answer.count(".") == 1
        facts = parse_description(answer, "cabinet")
        assert not facts.empty
        for claim_fact in facts.nearby:
            assert claim_fact in o.facts.nearby


def test_description_holds_every_fact(scene):
    o = OracleKnowledge(scene, 1)
    assert parse_description(o.description(), "cabinet") == o.facts


def test_reasoner_reads_the_oracle_answers(scene):
    o, r = OracleKnowledge(scene, 1), OfflineMatchingReasoner()
    facts = ""
    for _ in range(4):
        q = r.question(o.description(), facts, "cabinet")
        facts = r.update_facts(facts, q, o.answer_open(q), "cabinet")
    known = parse_description(facts, "cabinet")
    assert known.get("color") == "red" and len(known.nearby) == 3
    assert r.score(o.description(), facts, "cabinet") == 10.0


@pytest.mark.parametrize(
    "attribute,readable",
    [("red", True), ("a box on top", True), ("blue", True), ("looks nice", False), ("zzz qqq", False)],
)
def test_understands_tells_unreadable_attributes_from_false_ones(scene, attribute, readable):
    assert OracleKnowledge(scene, 1).understands(attribute) is readable


def test_an_unparseable_attribute_is_a_recorded_user_error_not_a_no(scene):
    import numpy as np

    from procompnav.agents.dialogue import Dialogue
    from procompnav.agents.timing import Timer
    from procompnav.core.types import Question
    from procompnav.users import OracleUser

    user = OracleUser(OracleKnowledge(scene, 1), np.random.default_rng(0))
    dialogue = Dialogue(user, Timer(), step=lambda: 12)
    ask = [
        Question(text=f"Is it {a}?", kind="yes_no", category="cabinet", attribute=a)
        for a in ("blue", "looks nice")
    ]
    no, bad = dialogue.answer(ask[0]), dialogue.answer(ask[1])
    assert (no.value, no.error) == (False, None)  # a readable, false attribute is a real "No"
    assert bad.value is None and "'looks nice'" in bad.error
    entry = dialogue.entries[1]  # what the episode record's dialogue shows
    assert entry["attribute"] == "looks nice" and "cannot parse" in entry["error"] and entry["value"] is None
    assert dialogue.nq == 1  # the failed answer is not counted


def test_the_text_user_reads_the_targets_ground_truth_description(scene):
    import types

    from procompnav.backends.remote.chat import ChatResult
    from procompnav.sim.types import Episode, Goal
    from procompnav.users import UserConfig, make_user

    class Client:
        config = types.SimpleNamespace(jpeg_quality=90)
        prompts: list[str] = []

        def complete(self, prompt, images=(), **kwargs):
            self.prompts.append(prompt)
            return ChatResult(text="yes", completion_tokens=1, usage_reported=True)

    ep = Episode("e", "s", "cabinet", Goal(6, (0, 0, 0), ((0, 0),)), (0, 0), 0.0, instruction="ignored")
    sim = types.SimpleNamespace(scene_graph=scene)
    user = make_user(UserConfig(kind="llm"), ep, sim, client=Client())
    assert user.description == OracleKnowledge(scene, 6).description()
    assert "vase" in user.description and "ignored" not in user.description
