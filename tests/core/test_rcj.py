import numpy as np
import pytest
from rcj_stubs import FailingUser, ScriptedProposer, TableEntailment, TruthfulUser

from procompnav.core.config import RCJConfig
from procompnav.core.rcj import QUESTION_TEMPLATE, RecursiveComparativeJudgment, make_question
from procompnav.core.refinement import OUTCOME_DEGENERATE_KEPT, OUTCOME_NEXT_ATTRIBUTE
from procompnav.core.types import NOT_YES_NO, Answer, Candidate, Fact
from procompnav.errors import ConfigError

# --- the paper's Figure 5: "Find the dresser" -------------------------------------------------
D1 = "A brown wooden dresser with a red box next to it and a TV on top of it."  # the target
D2 = "A brown wooden dresser with a red box next to it and a lamp on top of it."
D3 = "A white dresser next to a bed, with a mirror on top of it."
D4 = "A white dresser with a green plant next to it."
D5 = "A grey dresser under a window, with books on top of it."
DESCS = [D1, D2, D3, D4, D5]
TEXT = np.array(
    [[1, 0.1, 0, 0], [1, 0.15, 0.05, 0], [0.3, 1, 0, 0.1], [0.2, 0.8, 0.4, 0], [0.1, 0.3, 0.2, 1]]
)
IMG = np.array([[1, 0.2, 0], [0.9, 0.3, 0], [0.2, 1, 0.1], [0.3, 0.7, 0.5], [0, 0.2, 1]])
E_LOGITS = {
    "red box nearby": [4.0, 3.5, -3.0, -2.0, -4.0],
    "brown wooden drawers": [3.0, 3.0, 1.0, 2.5, -1.0],
    "TV on top": [5.0, -3.0, -5.0, -5.0, -5.0],
    "lamp on top": [-3.0, 5.0, -5.0, -5.0, -5.0],
}
FIG5_TRUTH = {
    1: frozenset({"red box nearby", "brown wooden drawers", "TV on top"}),
    2: frozenset({"red box nearby", "brown wooden drawers", "lamp on top"}),
}


def fig5_candidates():
    return [
        Candidate(id=k + 1, description=d, text_embedding=TEXT[k], image_embedding=IMG[k])
        for k, d in enumerate(DESCS)
    ]


def fig5_models():
    table = {(d, a): e[k] for a, e in E_LOGITS.items() for k, d in enumerate(DESCS)}
    proposer = ScriptedProposer(
        {
            frozenset({D1, D2}): ["red box nearby", "brown wooden drawers"],
            frozenset({D1}): ["TV on top", "red box nearby"],
        }
    )
    return proposer, TableEntailment(table)


@pytest.mark.parametrize("target", [1, 2])
def test_figure5_find_the_dresser(target):
    proposer, nli = fig5_models()
    rcj = RecursiveComparativeJudgment(RCJConfig(), proposer, nli)
    user = TruthfulUser(FIG5_TRUTH[target])
    res = rcj.run(fig5_candidates(), "dresser", user)
    assert res.status == "target_found" and res.selected == target and not res.forced
    assert res.questions_asked == 2 and res.response_tokens == 2 and len(res.rounds) == 2
    r1, r2 = res.rounds
    # round 1: "red box nearby" splits the pool; one Yes eliminates three distractors
    assert (r1.core, r1.remainder) == ((1, 2), (3, 4, 5))
    assert r1.chosen_attribute == "red box nearby" and r1.answer_value is True
    assert r1.refined_remainder == (3, 4, 5) and r1.pruned_pool == (1, 2)
    assert r1.contrast[0] > r1.contrast[1] and r1.refinement_outcome == "applied"
    assert r1.question == QUESTION_TEMPLATE.format(category="dresser", attribute="red box nearby")
    # round 2: "TV on top" isolates the target (the already-asked attribute is dropped)
    assert r2.core == (1,) and r2.attributes == ("TV on top",)
    assert r2.pruned_pool == (target,) and r2.answer_value is (target == 1)
    assert res.facts == (Fact("red box nearby", True), Fact("TV on top", target == 1))
    assert nli.calls == 2  # one batched NLI call per round


def test_question_renderings():
    q = make_question("dresser", "red box nearby")
    assert q.kind == "yes_no" and q.attribute == "red box nearby" and q.category == "dresser"
    assert q.text.startswith("Does this [dresser] have the following property?\nPROPERTY: [red box nearby]\n")
    assert q.text.endswith("Answer strictly with 'yes' or 'no'. Do not say anything else.")
    assert (
        make_question("dresser", "a TV on top", "human").text
        == "Does the dresser have this property: a TV on top?"
    )
    proposer, nli = fig5_models()
    user = TruthfulUser(FIG5_TRUTH[1])
    RecursiveComparativeJudgment(RCJConfig(question_style="human"), proposer, nli).run(
        fig5_candidates(), "dresser", user
    )
    assert user.questions[0].text == "Does the dresser have this property: red box nearby?"


# --- degenerate pools ---------------------------------------------------------------------------
def test_empty_pool_needs_candidates():
    proposer, nli = fig5_models()
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(
        [], "dresser", TruthfulUser(frozenset())
    )
    assert res.status == "need_more_candidates" and res.pool == () and res.selected is None


def test_single_candidate_selected_without_questions_or_models():
    proposer, nli = fig5_models()
    user = TruthfulUser(frozenset())
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(fig5_candidates()[:1], "dresser", user)
    assert res.status == "target_found" and res.selected == 1 and res.rounds == ()
    assert nli.calls == 0 and proposer.calls == [] and user.questions == []


def test_two_candidates_core_is_smallest_id_and_needs_no_embeddings():
    c = [Candidate(id=9, description=D2), Candidate(id=4, description=D1)]
    proposer, nli = fig5_models()
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(
        c, "dresser", TruthfulUser(FIG5_TRUTH[2])
    )
    assert res.rounds[0].core == (4,) and res.rounds[0].remainder == (9,)
    assert res.selected == 9 and res.rounds[0].chosen_attribute == "TV on top"


def test_input_order_does_not_matter():
    proposer, nli = fig5_models()
    rcj = RecursiveComparativeJudgment(RCJConfig(), proposer, nli)
    a = rcj.run(fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1]))
    b = rcj.run(fig5_candidates()[::-1], "dresser", TruthfulUser(FIG5_TRUTH[1]))
    assert a == b


def test_bad_inputs():
    proposer, nli = fig5_models()
    rcj = RecursiveComparativeJudgment(RCJConfig(), proposer, nli)
    dup = [Candidate(id=1, description=D1), Candidate(id=1, description=D2)]
    with pytest.raises(ValueError, match="unique"):
        rcj.run(dup, "dresser", TruthfulUser(frozenset()))
    no_emb = [Candidate(id=k, description=d) for k, d in enumerate(DESCS)]
    with pytest.raises(ValueError, match="text_embedding"):
        rcj.run(no_emb, "dresser", TruthfulUser(frozenset()))
    with pytest.raises(ConfigError, match="entailment"):
        RecursiveComparativeJudgment(RCJConfig(), proposer, None)


def test_text_only_similarity():
    proposer, nli = fig5_models()
    cands = [Candidate(id=k + 1, description=d, text_embedding=TEXT[k]) for k, d in enumerate(DESCS)]
    res = RecursiveComparativeJudgment(RCJConfig(similarity="text"), proposer, nli).run(
        cands, "dresser", TruthfulUser(FIG5_TRUTH[1])
    )
    assert res.selected == 1 and res.rounds[0].core == (1, 2)


# --- budget and forced choice -------------------------------------------------------------------
def test_budget_exhausted_forces_most_consistent_candidate():
    proposer, nli = fig5_models()
    res = RecursiveComparativeJudgment(RCJConfig(question_budget=1), proposer, nli).run(
        fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1])
    )
    assert res.status == "forced_choice" and res.forced and res.pool == (1, 2)
    assert res.selected == 1  # s(d1, red box) = σ(4) > s(d2, red box) = σ(3.5)
    assert res.questions_asked == 1 and "budget" in res.reason


def test_budget_already_spent_before_the_run():
    proposer, nli = fig5_models()
    user = TruthfulUser(FIG5_TRUTH[1])
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(
        fig5_candidates(), "dresser", user, facts=[], questions_asked=4
    )
    assert res.forced and res.selected == 1 and user.questions == [] and res.rounds == ()
    res0 = RecursiveComparativeJudgment(RCJConfig(question_budget=0), proposer, nli).run(
        fig5_candidates()[1:], "dresser", user
    )
    assert res0.forced and res0.selected == 2  # no facts: smallest id


def test_no_attributes_tries_whole_pool_then_forces():
    _, nli = fig5_models()
    proposer = ScriptedProposer({})  # always []
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(
        fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1])
    )
    assert res.status == "forced_choice" and res.forced and res.reason == "no discriminative attribute"
    # G_c first, then the whole pool, then each single candidate (distinctive attributes)
    assert [len(c) for c in proposer.calls] == [2, 5, 1, 1, 1, 1, 1]
    pool_proposer = ScriptedProposer({frozenset(DESCS): ["red box nearby"]})
    res2 = RecursiveComparativeJudgment(RCJConfig(question_budget=1), pool_proposer, nli).run(
        fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1])
    )
    assert res2.rounds[0].attribute_source == "pool" and res2.rounds[0].chosen_attribute == "red box nearby"


def test_same_attribute_guard_with_a_proposer_that_ignores_exclude():
    _, nli = fig5_models()
    proposer = ScriptedProposer({}, default=["brown wooden drawers"])
    user = TruthfulUser(FIG5_TRUTH[1])
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(fig5_candidates(), "dresser", user)
    assert [q.attribute for q in user.questions] == ["brown wooden drawers"]
    assert res.forced
    user2 = TruthfulUser(FIG5_TRUTH[1])
    RecursiveComparativeJudgment(RCJConfig(max_same_attribute=2), proposer, nli).run(
        fig5_candidates(), "dresser", user2
    )
    assert [q.attribute for q in user2.questions] == ["brown wooden drawers"] * 2


def test_rounds_are_bounded():
    nli = TableEntailment({}, default=6.0)  # everything entailed: every split is degenerate

    class Fresh:
        n = 0

        def propose(self, descriptions, category, exclude):
            self.n += 1
            return [f"attribute {self.n}"]

    user = TruthfulUser(frozenset({f"attribute {k}" for k in range(100)}))  # always Yes
    cfg = RCJConfig(question_budget=100, max_rounds=3, min_contrast=-1.0)  # ask degenerate splits too
    res = RecursiveComparativeJudgment(cfg, Fresh(), nli).run(fig5_candidates(), "dresser", user)
    assert len(res.rounds) == 3 and res.forced and res.reason == "max_rounds reached"


# --- empty G_r after refinement -------------------------------------------------------------------
SHARED = {"dresser": [5.0] * 5, "has drawers": [4.0] * 5, "red box nearby": E_LOGITS["red box nearby"]}


def shared_models(order):
    table = {(d, a): SHARED[a][k] for a in SHARED for k, d in enumerate(DESCS)}
    return ScriptedProposer({}, default=order), TableEntailment(table)


def test_paper_mode_degenerate_no_means_target_not_in_pool_then_pre_prunes():
    proposer, nli = shared_models(["dresser"])
    # min_contrast=-1: ask the argmax whatever its contrast, as the paper's formula alone does
    rcj = RecursiveComparativeJudgment(RCJConfig(min_contrast=-1.0), proposer, nli)
    res = rcj.run(fig5_candidates()[:4], "dresser", TruthfulUser(frozenset()))  # a user who says No
    r = res.rounds[0]
    assert r.refinement_outcome == OUTCOME_DEGENERATE_KEPT and r.refined_remainder == ()
    assert res.status == "need_more_candidates" and res.pool == () and res.facts == (Fact("dresser", False),)
    # the caller adds a candidate; pre-pruning with (dresser, No) removes the old pool (s >= tau)
    new = Candidate(
        id=6, description="A cabinet-like dresser", text_embedding=TEXT[4], image_embedding=IMG[4]
    )
    res2 = rcj.run(
        fig5_candidates()[:4] + [new],
        "dresser",
        TruthfulUser(frozenset()),
        facts=res.facts,
        questions_asked=res.questions_asked,
    )
    assert res2.prepruned_pool == (6,) and res2.status == "target_found" and res2.selected == 6


def test_paper_mode_degenerate_yes_makes_no_progress():
    proposer, nli = shared_models(["dresser"])
    res = RecursiveComparativeJudgment(RCJConfig(min_contrast=-1.0), proposer, nli).run(
        fig5_candidates(), "dresser", TruthfulUser(frozenset({"dresser"}))
    )
    assert res.rounds[0].pruned_pool == (1, 2, 3, 4, 5) and res.rounds[0].note == "no progress"
    assert res.forced and res.questions_asked == 1  # "dresser" cannot be asked again; nothing else


def test_reference_mode_fallback_attribute_recorded():
    # "dresser" gets the higher contrast (G_c fully entailed, G_r just above tau: 0.09) but absorbs
    # G_r; "red box nearby" (contrast about -0.02) absorbs only candidate 3 and so splits
    table = {(d, "dresser"): e for d, e in zip(DESCS, [9.0, 9.0, 2.3, 2.3, 2.3], strict=True)}
    table.update(
        {(d, "red box nearby"): e for d, e in zip(DESCS, [0.0, 0.0, 3.0, -0.85, -0.85], strict=True)}
    )
    nli = TableEntailment(table)
    proposer = ScriptedProposer({}, default=["dresser", "red box nearby"])
    ref = RecursiveComparativeJudgment(
        RCJConfig(refinement_mode="reference", question_budget=1), proposer, nli
    )
    r = ref.run(fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1])).rounds[0]
    assert r.contrast[0] > r.contrast[1]
    assert r.chosen_attribute == "red box nearby" and r.fallback_attribute
    assert r.refinement_outcome == OUTCOME_NEXT_ATTRIBUTE and r.refined_remainder == (4, 5)
    paper = RecursiveComparativeJudgment(RCJConfig(question_budget=1), proposer, nli)
    rp = paper.run(fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1])).rounds[0]
    assert rp.chosen_attribute == "dresser" and rp.refined_remainder == () and not rp.fallback_attribute


def test_refinement_disabled_keeps_similarity_split():
    table = {(d, "red box nearby"): e for d, e in zip(DESCS, [4.0, 4.0, 4.0, -5.0, -5.0], strict=True)}
    proposer = ScriptedProposer({}, default=["red box nearby"])
    on = RecursiveComparativeJudgment(RCJConfig(question_budget=1), proposer, TableEntailment(table))
    off = RecursiveComparativeJudgment(
        RCJConfig(question_budget=1, refinement=False), proposer, TableEntailment(table)
    )
    user = TruthfulUser(frozenset({"red box nearby"}))
    assert on.run(fig5_candidates(), "dresser", user).rounds[0].refined_core == (1, 2, 3)
    r = off.run(fig5_candidates(), "dresser", user).rounds[0]
    assert r.refined_core == (1, 2) and r.refinement_outcome == "disabled"


# --- pre-pruning --------------------------------------------------------------------------------
def test_pre_prune_with_input_facts():
    proposer, nli = fig5_models()
    rcj = RecursiveComparativeJudgment(RCJConfig(), proposer, nli)
    facts = [Fact("red box nearby", True)]
    res = rcj.run(fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1]), facts=facts, questions_asked=1)
    assert res.prepruned_pool == (1, 2) and res.selected == 1 and res.questions_asked == 2
    assert res.facts[0] == facts[0]


def test_pre_prune_empty_policies():
    proposer, nli = fig5_models()
    facts = [Fact("red box nearby", True), Fact("brown wooden drawers", False)]  # d1, d2 both fail
    wait = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(
        fig5_candidates()[:2], "dresser", TruthfulUser(FIG5_TRUTH[1]), facts=facts
    )
    assert wait.status == "need_more_candidates" and wait.prepruned_pool == () and wait.rounds == ()
    keep = RecursiveComparativeJudgment(RCJConfig(pre_prune_empty_policy="unpruned"), proposer, nli).run(
        fig5_candidates()[:2], "dresser", TruthfulUser(FIG5_TRUTH[1]), facts=facts
    )
    assert keep.status == "target_found" and keep.selected == 1
    off = RecursiveComparativeJudgment(RCJConfig(pre_prune=False), proposer, nli).run(
        fig5_candidates()[:2], "dresser", TruthfulUser(FIG5_TRUTH[1]), facts=facts
    )
    assert off.prepruned_pool is None and off.selected == 1


# --- user errors ---------------------------------------------------------------------------------
def test_user_error_is_recorded_not_a_fact():
    proposer, nli = fig5_models()
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(
        fig5_candidates(), "dresser", FailingUser()
    )
    assert res.status == "user_error" and res.selected is None and res.facts == ()
    assert res.questions_asked == 0 and res.response_tokens == 0
    r = res.rounds[0]
    assert r.answer_error == "server timed out after 4 tries" and r.answer_value is None
    assert r.question is not None and r.pruned_pool == ()
    assert res.pool == (1, 2, 3, 4, 5)


def test_answer_without_value_is_a_user_error():
    class Mumbling:
        def answer(self, question):
            return Answer(text="maybe", value=None, tokens=1)

    proposer, nli = fig5_models()
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(
        fig5_candidates(), "dresser", Mumbling()
    )
    # the one validity rule's reason (core.types.answer_problem), as the agents' dialogue records it
    assert res.status == "user_error" and res.rounds[0].answer_error == NOT_YES_NO


def test_unanswerable_attribute_is_set_aside_and_another_is_asked():
    class CannotJudgeRedBoxes:
        def __init__(self):
            self.inner = TruthfulUser(FIG5_TRUTH[1])
            self.asked = []

        def answer(self, question):
            self.asked.append(question.attribute)
            if question.attribute == "red box nearby":
                return Answer(text="", error="cannot judge 'red box nearby'", unanswerable=True)
            return self.inner.answer(question)

    proposer, nli = fig5_models()
    user = CannotJudgeRedBoxes()
    res = RecursiveComparativeJudgment(RCJConfig(), proposer, nli).run(fig5_candidates(), "dresser", user)
    assert res.status == "target_found" and res.selected == 1
    assert user.asked.count("red box nearby") == 1  # never asked again
    first = res.rounds[0]
    assert first.answer_error == "cannot judge 'red box nearby'" and first.answer_value is None
    assert "set aside" in first.note
    assert all(f.attribute != "red box nearby" for f in res.facts)  # no fact, no NQ
    assert res.questions_asked == len(res.facts)


def test_a_user_that_can_judge_nothing_ends_in_a_bounded_forced_choice():
    class JudgesNothing:
        def answer(self, question):
            return Answer(text="", error="cannot judge", unanswerable=True)

    proposer, nli = fig5_models()
    res = RecursiveComparativeJudgment(RCJConfig(max_rounds=4), proposer, nli).run(
        fig5_candidates(), "dresser", JudgesNothing()
    )
    assert res.status != "user_error" and res.questions_asked == 0 and res.facts == ()
    assert 1 <= len(res.rounds) <= 4


# --- ablations -----------------------------------------------------------------------------------
def test_llm_da_mode_needs_no_entailment():
    proposer, _ = fig5_models()
    rcj = RecursiveComparativeJudgment(RCJConfig(da_mode="llm"), proposer, None)
    res = rcj.run(fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1]))
    r1 = res.rounds[0]
    assert r1.chosen_attribute == "red box nearby" and r1.scores == {} and r1.contrast == ()
    assert r1.refined_core == r1.core == (1, 2)
    assert res.selected == 1 and res.status == "target_found"
    _, nli = fig5_models()
    RecursiveComparativeJudgment(RCJConfig(da_mode="llm"), proposer, nli).run(
        fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1]), facts=[Fact("red box nearby", True)]
    )
    assert nli.calls == 0  # the ablation never consults the NLI model, not even to pre-prune


def test_kmeans_grouping():
    proposer, nli = fig5_models()
    for modality in ("text", "image"):
        rcj = RecursiveComparativeJudgment(
            RCJConfig(grouping="kmeans", kmeans_modality=modality), proposer, nli
        )
        res = rcj.run(fig5_candidates(), "dresser", TruthfulUser(FIG5_TRUTH[1]))
        assert res.rounds[0].core == (1, 2) and res.selected == 1


def test_paper_hypothesis_wording_reaches_the_nli_model():
    seen = []

    class Recorder:
        def logits(self, premises, hypotheses):
            seen.extend(hypotheses)
            return np.zeros((len(premises), 3))

    proposer, _ = fig5_models()
    cfg = RCJConfig(hypothesis_style="instance", question_budget=1)
    RecursiveComparativeJudgment(cfg, proposer, Recorder()).run(
        fig5_candidates(), "dresser", TruthfulUser(frozenset())
    )
    assert seen and all(h.startswith("the instance has attribute ") for h in seen)


def test_attribute_without_contrast_is_not_asked_distinctive_one_is():
    # G_c = {0, 1} (identical embeddings) shares only "white", which candidate 2 has too: asking it
    # would prune nothing. The driver asks a distinctive attribute of a single candidate instead.
    from rcj_stubs import FactEntailment, SharedProposer, make_candidates, truth_of

    sets = [
        frozenset({"white", "lamp on top"}),
        frozenset({"white", "plant"}),
        frozenset({"white", "red box"}),
    ]
    vocab = ["white", "tall"]
    cands = make_candidates([frozenset({"white", "tall"})] * 2 + [frozenset({"white"})], vocab)
    cands = [
        Candidate(
            id=c.id,
            description=f"d{c.id}: " + ", ".join(sorted(s)),
            text_embedding=c.text_embedding,
            image_embedding=c.image_embedding,
        )
        for c, s in zip(cands, sets)
    ]
    truth = truth_of(cands, sets)
    user = TruthfulUser(sets[2])
    rcj = RecursiveComparativeJudgment(RCJConfig(), SharedProposer(truth), FactEntailment(truth))
    result = rcj.run(cands, "cabinet", user)
    assert result.status == "target_found" and result.selected == 2
    asked = [q.attribute for q in user.questions]
    assert "white" not in asked
    assert result.rounds[0].attribute_source == "distinctive"
    assert max(result.rounds[0].contrast) > 0


def test_min_contrast_minus_one_asks_the_argmax_as_the_formula_alone():
    from rcj_stubs import FactEntailment, SharedProposer, truth_of

    sets = [frozenset({"white"}), frozenset({"white"}), frozenset({"white", "red box"})]
    emb = [np.array([1.0, 0.0]), np.array([1.0, 0.0]), np.array([0.0, 1.0])]
    cands = [
        Candidate(id=k, description=f"d{k}", text_embedding=e, image_embedding=e) for k, e in enumerate(emb)
    ]
    truth = truth_of(cands, sets)
    user = TruthfulUser(sets[0])
    cfg = RCJConfig(min_contrast=-1.0, question_budget=1)
    rcj = RecursiveComparativeJudgment(cfg, SharedProposer(truth), FactEntailment(truth))
    rcj.run(cands, "cabinet", user)
    assert [q.attribute for q in user.questions] == ["white"]
