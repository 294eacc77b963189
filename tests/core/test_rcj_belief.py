"""The belief policy of RCJ (rcj.policy = "belief"): unit and property tests."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rcj_stubs import (
    FailingUser,
    ScriptedProposer,
    ScriptedUser,
    ThreeWayEntailment,
    TruthfulUser,
    UnionProposer,
    make_candidates,
    truth_of,
)

from procompnav.core.config import BeliefPolicy, RCJConfig
from procompnav.core.rcj import RecursiveComparativeJudgment
from procompnav.core.rcj_belief import BeliefStrategy, content_words, overlaps
from procompnav.core.rcj_driver import RunState
from procompnav.core.types import Candidate, Fact
from procompnav.errors import ConfigError

BELIEF = RCJConfig(policy="belief")


def run_belief(cfg, cands, stated, user, silent=None, proposer=None, facts=(), asked=0, margin=6.0):
    nli = ThreeWayEntailment(stated, silent, margin)
    rcj = RecursiveComparativeJudgment(cfg, proposer or UnionProposer(stated), nli)
    return rcj.run(cands, "cabinet", user, facts, asked)


def plain(descs, ids=None):
    """Candidates with equally dissimilar embeddings (the core set needs some for 3 or more)."""
    ids = ids or list(range(len(descs)))
    emb = np.eye(len(descs)) + 0.05
    return [
        Candidate(id=i, description=d, text_embedding=emb[k], image_embedding=emb[k])
        for k, (i, d) in enumerate(zip(ids, descs, strict=True))
    ]


# --- the case: a description that leaves out a fact the target has ---------------------
D_OTHER = "a cabinet with a red box nearby and a lamp on top"
D_TARGET = "a cabinet with a TV on top"  # the target also has a red box nearby; the caption omits it
STATED = {D_OTHER: frozenset({"red box nearby", "lamp on top"}), D_TARGET: frozenset({"TV on top"})}
SILENT = {D_TARGET: frozenset({"red box nearby"})}
TARGET = frozenset({"red box nearby", "TV on top"})
SCRIPT = ScriptedProposer({frozenset({D_OTHER}): ["red box nearby"], frozenset({D_TARGET}): ["TV on top"]})


def omission_case(cfg):
    cands = plain([D_OTHER, D_TARGET], ids=[1, 2])
    nli = ThreeWayEntailment(STATED, SILENT)
    return RecursiveComparativeJudgment(cfg, SCRIPT, nli).run(cands, "cabinet", TruthfulUser(TARGET))


def test_the_paper_policy_loses_a_target_whose_caption_omits_the_fact():
    res = omission_case(RCJConfig())
    assert res.rounds[0].chosen_attribute == "red box nearby" and res.rounds[0].answer_value is True
    assert res.selected == 1  # the Yes discarded the target for good
    assert res.belief is None and all(r.belief is None for r in res.rounds)  # paper: no belief


def test_neutral_as_unknown_keeps_the_target_and_finds_it():
    res = omission_case(BELIEF)
    assert res.selected == 2 and res.status == "target_found"
    first = res.rounds[0].belief
    assert first is not None and first.after["2"] > 0.0  # the Yes lowered the target, kept it
    # with the paper's score as the likelihood, silence counts as "no" and the target is lost
    assert omission_case(RCJConfig(policy=BeliefPolicy(likelihood="score"))).selected == 1


def test_every_round_records_its_belief_and_why_the_question_was_asked():
    res = omission_case(BELIEF)
    assert res.rounds
    for r in res.rounds:
        t = r.belief
        assert t is not None and t.kind in ("info_gain", "confirmation")
        assert math.isclose(sum(t.before.values()), 1.0) and math.isclose(sum(t.after.values()), 1.0)
        assert set(t.before) == {"1", "2", "out"} and t.answer_probability is not None
        assert all(t.gain >= g - 1e-12 for _, g in t.runners_up)  # the best was asked
        assert r.question and r.chosen_attribute and set(r.scores) == {1, 2}
    assert math.isclose(sum(res.belief.values()), 1.0) and max(res.belief, key=res.belief.get) == "2"


# --- resume exploration when the target is probably not in the pool ----------------------------
def test_a_pool_without_the_target_resumes_exploration_keeping_the_facts():
    stated = {"a white cabinet": frozenset({"white"}), "a grey cabinet": frozenset({"grey"})}
    proposer = ScriptedProposer({}, default=["red box nearby"])  # both captions contradict it
    user = TruthfulUser(frozenset({"red box nearby"}))
    cands = plain(list(stated))
    res = run_belief(BELIEF, cands, stated, user, proposer=proposer)
    assert res.status == "need_more_candidates" and res.selected is None
    assert "not in the pool" in res.reason and res.belief["out"] >= BELIEF.policy.resume_probability
    assert Fact("red box nearby", True) in res.facts
    # one more candidate joins; the facts alone identify it
    stated2 = dict(stated, **{"a cabinet with a red box nearby": frozenset({"red box nearby"})})
    again = run_belief(
        BELIEF,
        plain(list(stated2)),
        stated2,
        user,
        proposer=proposer,
        facts=res.facts,
        asked=res.questions_asked,
    )
    assert again.status in ("target_found", "forced_choice") and again.selected == 2


# --- confirmation and the user's reliability ----------------------------------------------------
RED, BLUE = "a red cabinet", "a blue cabinet"
COLOURS = {RED: frozenset({"red"}), BLUE: frozenset({"blue"})}


@pytest.mark.parametrize("estimate", [False, True])
def test_an_answer_against_strong_evidence_is_confirmed(estimate):
    cfg = RCJConfig(question_budget=6, policy=BeliefPolicy(stop_probability=0.99, estimate_epsilon=estimate))
    # truthful about "red" (target = the red one), then one wrong answer, then truthful
    user = ScriptedUser([True, True], attributes=frozenset({"red"}))
    proposer = ScriptedProposer({}, default=["red", "blue"])
    res = run_belief(cfg, plain([RED, BLUE]), COLOURS, user, proposer=proposer)
    kinds = [r.belief.kind for r in res.rounds]
    assert kinds[:3] == ["info_gain", "info_gain", "confirmation"]
    assert res.rounds[2].chosen_attribute == res.rounds[1].chosen_attribute == "blue"
    assert res.rounds[2].answer_value is False and res.selected == 0
    if estimate:  # the contradicting answers raise the estimated error rate
        assert res.rounds[-1].belief.epsilon > res.rounds[0].belief.epsilon
    off = run_belief(
        RCJConfig(question_budget=6, policy=BeliefPolicy(stop_probability=0.99, confirm=False)),
        plain([RED, BLUE]),
        COLOURS,
        ScriptedUser([True, True], attributes=frozenset({"red"})),
        proposer=proposer,
    )
    assert all(r.belief.kind != "confirmation" for r in off.rounds)


def test_budget_user_failure_and_config_errors():
    cands = plain([RED, BLUE])
    res = run_belief(BELIEF, cands, COLOURS, TruthfulUser(frozenset({"red"})), asked=4)
    assert res.status == "forced_choice" and res.questions_asked == 4 and not res.rounds
    failed = run_belief(BELIEF, cands, COLOURS, FailingUser())
    assert failed.status == "user_error" and len(failed.pool) == 1 and failed.rounds[0].answer_error
    with pytest.raises(ConfigError, match="rcj.policy"):
        RCJConfig(policy="bayes")
    with pytest.raises(ConfigError, match="da_mode=nli"):
        RecursiveComparativeJudgment(RCJConfig(policy="belief", da_mode="llm"), UnionProposer({}), None)
    assert RCJConfig().policy.name == "paper" and RCJConfig(policy="belief").policy == BeliefPolicy()


# --- the options of this session's diagnosis (presets/robust.yaml) --------------------------------
TWIN = "a red cabinet with a lamp on top"
TWINS = {TWIN: frozenset({"red", "lamp on top"}), BLUE: frozenset({"blue"}), "a green cabinet": frozenset()}


def twin_pool():
    """Two candidates of one description (one object seen twice) and two others."""
    descs = [TWIN, TWIN, BLUE, "a green cabinet"]
    emb = np.eye(4) + 0.05
    return [
        Candidate(id=i, description=d, text_embedding=emb[i], image_embedding=emb[i])
        for i, d in enumerate(descs)
    ]


def test_twins_count_as_one_for_the_stop_rule():
    user = TruthfulUser(TWINS[TWIN])
    alone = run_belief(RCJConfig(policy="belief"), twin_pool(), TWINS, user)
    grouped = run_belief(RCJConfig(policy=BeliefPolicy(group_identical=True)), twin_pool(), TWINS, user)
    assert grouped.status == "target_found" and grouped.selected == 0
    assert "twin" in grouped.reason
    # alone, no question can split the twins: it asks on until nothing gains, then forces a choice
    assert alone.status == "forced_choice" and alone.selected == 0
    assert grouped.questions_asked < alone.questions_asked


def test_neutral_by_omission_depends_on_how_common_the_attribute_is():
    # the target (id 1) is silent on "red"; red is common among the others (3 of 4 state it)
    descs = ["a red cabinet one", "a cabinet", "a red cabinet two", "a red cabinet three"]
    stated = {d: frozenset({"red"}) if "red" in d else frozenset() for d in descs}
    silent = {"a cabinet": frozenset({"red"})}
    proposer = ScriptedProposer({}, default=["red"])
    user = TruthfulUser(frozenset({"red"}))
    cfg = RCJConfig(question_budget=1, policy=BeliefPolicy(neutral_mode="omission"))
    res = run_belief(cfg, plain(descs), stated, user, silent=silent, proposer=proposer)
    assert res.rounds[0].scores[1] > BeliefPolicy().neutral_yes  # common: silence is likely an omission
    off = run_belief(
        RCJConfig(question_budget=1, policy=BeliefPolicy(neutral_mode="omission", caption_omit_rate=0.0)),
        plain(descs),
        stated,
        user,
        silent=silent,
        proposer=proposer,
    )
    assert off.rounds[0].scores[1] < 0.01  # a caption that never omits: silence means no


@pytest.mark.parametrize("if_best", [False, True])
def test_a_confirmation_is_asked_only_when_it_pays(if_best):
    # the red cabinet is silent on "blue", so asking "blue" again says less than asking "red"
    stated = {RED: frozenset({"red"}), BLUE: frozenset({"blue"})}
    nli = ThreeWayEntailment(stated, {RED: frozenset({"blue"})})
    cfg = RCJConfig(policy=BeliefPolicy(confirm_if_best=if_best))
    user = TruthfulUser(frozenset({"red"}))
    strategy = BeliefStrategy(cfg, ScriptedProposer({}, default=["red", "blue"]), nli, user)
    cands = plain([RED, BLUE])
    blue = Fact("blue", True)  # a wrong answer
    run = RunState(cands=cands, ids=[0, 1], category="cabinet", facts=[blue], asked=1, pool=[0, 1])
    strategy.begin(run)
    strategy.confirm = "blue"  # as if the answer had contradicted strong evidence
    assert strategy.round(run) is None
    asked = run.rounds[-1]
    if if_best:
        assert asked.chosen_attribute == "red" and asked.belief.kind == "info_gain"
    else:
        assert asked.chosen_attribute == "blue" and asked.belief.kind == "confirmation"


def test_overlapping_attributes_are_not_asked_twice():
    assert content_words("A pink chair next to it") == {"pink", "chair", "next-to"}
    assert overlaps("a chair next to it", ["a pink chair next to it"])
    assert not overlaps("orange color", ["green color"])


# --- properties -----------------------------------------------------------------------------------
VOCAB = ["red", "wooden", "tv on top", "lamp nearby", "plant next to it", "under a window"]


@st.composite
def pools(draw):
    n = draw(st.integers(2, 8))
    sets = draw(st.lists(st.frozensets(st.sampled_from(VOCAB)), min_size=n, max_size=n, unique=True))
    target = draw(st.integers(0, n - 1))
    cfg = RCJConfig(
        question_budget=draw(st.integers(1, 10)),
        max_rounds=10,
        policy=BeliefPolicy(
            epsilon=draw(st.sampled_from([0.0, 0.05, 0.2])),
            estimate_epsilon=draw(st.booleans()),
            neutral_mode=draw(st.sampled_from(["fixed", "omission"])),
            group_identical=draw(st.booleans()),
            confirm_if_best=draw(st.booleans()),
        ),
    )
    return sets, target, cfg, draw(st.integers(0, 2**31 - 1))


@settings(max_examples=120, deadline=None)
@given(pools())
def test_a_truthful_user_with_exact_models_never_loses_the_target(ep):
    sets, target, cfg, seed = ep
    cands = make_candidates(sets, VOCAB, np.random.default_rng(seed))
    truth = truth_of(cands, sets)
    res = run_belief(cfg, cands, truth, TruthfulUser(sets[target]))
    final = res.belief
    assert final is not None and math.isclose(sum(final.values()), 1.0)
    assert res.questions_asked <= cfg.question_budget
    if res.status == "target_found":
        assert res.selected == target
    else:  # undecided: the target is still among the most probable, or exploration resumes
        assert res.status in ("forced_choice", "need_more_candidates")
        best = max(final[str(c.id)] for c in cands)
        assert res.status == "need_more_candidates" or final[str(target)] >= best - 1e-12
    for r in res.rounds:
        assert math.isclose(sum(r.belief.before.values()), 1.0)
        assert math.isclose(sum(r.belief.after.values()), 1.0) and r.belief.gain >= 0.0


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 16), st.data())
@pytest.mark.parametrize("robust", [False, True])
def test_a_perfect_user_with_crisp_scores_needs_no_more_than_binary_search(robust, n, data):
    bits = max(1, math.ceil(math.log2(n)))
    codes = data.draw(st.permutations(range(2**bits)))[:n]
    target = data.draw(st.integers(0, n - 1))
    sets = [frozenset(f"bit {j}" for j in range(bits) if code >> j & 1) for code in codes]
    descs = [f"cabinet {k}" for k in range(n)]
    stated = dict(zip(descs, sets, strict=True))
    cfg = RCJConfig(question_budget=20, max_rounds=20, policy=BeliefPolicy(epsilon=0.0))
    if robust:  # the options of presets/robust.yaml other than the estimated epsilon
        cfg = dataclasses.replace(
            cfg,
            policy=dataclasses.replace(
                cfg.policy, neutral_mode="omission", group_identical=True, confirm_if_best=True
            ),
        )
    res = run_belief(cfg, plain(descs), stated, TruthfulUser(sets[target]), margin=60.0)
    # the target is chosen; a forced choice only when it states no attribute at all (code 0):
    # once the answers leave it alone, no proposed attribute tells it from "not in the pool"
    assert res.selected == target
    assert res.status == "target_found" or (res.status == "forced_choice" and not sets[target])
    assert res.questions_asked <= bits


# --- a prior on "not in the pool" from the caller (agent.trigger = "early") ---------------------
def test_the_callers_prior_on_not_in_the_pool_replaces_the_configured_one():
    stated = {RED: frozenset({"red"}), BLUE: frozenset({"blue"})}
    proposer = ScriptedProposer({}, default=["red", "blue"])
    nli = ThreeWayEntailment(stated)
    user = TruthfulUser(frozenset({"red"}))
    rcj = RecursiveComparativeJudgment(BELIEF, proposer, nli)
    default = rcj.run(plain(list(stated)), "cabinet", user)
    assert default.rounds[0].belief.before["out"] == pytest.approx(BELIEF.policy.prior_out)
    early = rcj.run(plain(list(stated)), "cabinet", user, prior_out=0.4)
    assert early.rounds[0].belief.before["out"] == pytest.approx(0.4)
    assert early.rounds[0].belief.before["0"] == pytest.approx(0.3)
    # at or above the resume threshold nothing is asked: the agent explores on
    far = rcj.run(plain(list(stated)), "cabinet", user, prior_out=BELIEF.policy.resume_probability)
    assert far.status == "need_more_candidates" and far.questions_asked == 0
    with pytest.raises(ValueError, match="prior_out"):
        rcj.run(plain(list(stated)), "cabinet", user, prior_out=1.0)
    # the paper policy has no such hypothesis and ignores it
    paper = RecursiveComparativeJudgment(RCJConfig(), proposer, nli)
    assert paper.run(plain(list(stated)), "cabinet", user, prior_out=0.4).selected == 0


# --- rounds shown as they happen ------------------------------------------------------------------
@pytest.mark.parametrize("cfg", [BELIEF, RCJConfig()], ids=["belief", "paper"])
def test_each_round_is_shown_after_its_answer_and_before_the_next_question(cfg):
    events: list[str] = []

    class Watched(TruthfulUser):
        def answer(self, question):
            events.append("question")
            return super().answer(question)

    shown = []

    def on_round(rnd):
        events.append("round")
        shown.append(rnd)

    cands = plain([D_OTHER, D_TARGET], ids=[1, 2])
    rcj = RecursiveComparativeJudgment(cfg, SCRIPT, ThreeWayEntailment(STATED, SILENT))
    res = rcj.run(cands, "cabinet", Watched(TARGET), on_round=on_round)
    assert tuple(shown) == res.rounds and res.rounds  # the same rounds, in order, each once
    asked = [i for i, e in enumerate(events) if e == "question"]
    assert asked and all(events[i + 1] == "round" for i in asked)  # its round right after each answer
