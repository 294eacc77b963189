"""Property tests of the RCJ driver with a truthful user and ground-truth-consistent models."""

import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from rcj_stubs import FactEntailment, SharedProposer, TruthfulUser, make_candidates, truth_of

from procompnav.core.config import RCJConfig
from procompnav.core.rcj import RecursiveComparativeJudgment

VOCAB = ["red", "wooden", "tv on top", "lamp nearby", "plant next to it", "under a window"]


@st.composite
def episodes(draw, min_n=1):
    n = draw(st.integers(min_n, 7))
    sets = [frozenset(a for a in VOCAB if draw(st.booleans())) for _ in range(n)]
    target = draw(st.integers(0, n - 1))
    seed = draw(st.integers(0, 2**31 - 1))
    cfg = RCJConfig(
        refinement_mode=draw(st.sampled_from(["paper", "reference"])),
        question_budget=draw(st.integers(0, 6)),
        grouping=draw(st.sampled_from(["core_set", "kmeans"])),
        max_rounds=draw(st.integers(1, 8)),
    )
    return sets, target, seed, cfg


def run(sets, target, seed, cfg, ids=None, order=None):
    cands = make_candidates(sets, VOCAB, np.random.default_rng(seed), ids=ids)
    truth = truth_of(cands, sets)
    rcj = RecursiveComparativeJudgment(cfg, SharedProposer(truth), FactEntailment(truth))
    pool = cands if order is None else [cands[k] for k in order]
    return rcj.run(pool, "cabinet", TruthfulUser(sets[target])), cands


@settings(max_examples=150, deadline=None)
@given(episodes())
def test_truthful_user_never_loses_the_target_and_each_round_shrinks_or_ends(ep):
    sets, target, seed, cfg = ep
    res, cands = run(sets, target, seed, cfg)
    tid = cands[target].id
    assert res.status in ("target_found", "forced_choice")  # never "target not in pool"
    assert tid in res.pool
    if res.status == "target_found":
        assert res.selected == tid and res.pool == (tid,)
    assert len(res.rounds) <= cfg.max_rounds and res.questions_asked <= cfg.question_budget
    for r in res.rounds:
        if r.answer_value is None:
            continue  # a round that asked nothing
        assert tid in r.pruned_pool
        # the pool shrinks, unless the split was degenerate and the answer Yes (paper mode)
        assert len(r.pruned_pool) < len(r.pool) or (r.refined_remainder == () and r.answer_value)
    asked = [r.chosen_attribute for r in res.rounds if r.answer_value is not None]
    assert len(asked) == len(set(asked))  # never the same attribute twice


@settings(max_examples=80, deadline=None)
@given(episodes(), st.randoms(use_true_random=False))
def test_result_does_not_depend_on_input_order(ep, rnd):
    sets, target, seed, cfg = ep
    order = list(range(len(sets)))
    rnd.shuffle(order)
    a, _ = run(sets, target, seed, cfg)
    b, _ = run(sets, target, seed, cfg, order=order)
    assert a == b


def _by_description(cands, ids):
    desc = {c.id: c.description for c in cands}
    return frozenset(desc[i] for i in ids)


@settings(max_examples=80, deadline=None)
@given(episodes(min_n=3), st.randoms(use_true_random=False))
def test_relabelling_ids_chooses_the_same_candidates(ep, rnd):
    """With distinct similarities, ids only break ties in pools of two and in forced choices."""
    sets, target, seed, cfg = ep
    cfg = dataclasses.replace(cfg, grouping="core_set")
    ids = list(range(100, 100 + len(sets)))
    rnd.shuffle(ids)
    a, ca = run(sets, target, seed, cfg)
    b, cb = run(sets, target, seed, cfg, ids=ids)
    for ra, rb in zip(a.rounds, b.rounds, strict=False):
        if len(ra.pool) < 3 or "distinctive" in (ra.attribute_source, rb.attribute_source):
            # the n = 2 rule (G_c = smallest id) and the distinctive-attribute fallback (single
            # candidates tried in ascending id) legitimately depend on the labels
            break
        for field in ("pool", "core", "remainder", "refined_core", "refined_remainder", "pruned_pool"):
            assert _by_description(ca, getattr(ra, field)) == _by_description(cb, getattr(rb, field))
        assert ra.chosen_attribute == rb.chosen_attribute
