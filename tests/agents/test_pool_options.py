"""pool.verification and agent.trigger=early end to end on small ProcHouse episodes."""

from __future__ import annotations

import dataclasses

import pytest

from procompnav.agents.episode import run_episode
from procompnav.agents.models import build_models
from procompnav.agents.record import TARGET_STAGES
from procompnav.config import load_config
from procompnav.sim.datasets import load_dataset
from procompnav.sim.prochouse.simulator import ProcHouseSimulator

FAST = ["sim.width=96", "sim.height=96", "agent.trigger_step=100"]
# a detector that labels another object as the category in 30 % of frames plants false positives
# (the category check's own errors off, so that every verdict is the ground truth)
NOISY = [
    "models.noise.detector_false_positive_rate=0.3",
    "models.offline.category_false_accept_rate=0.0",
    "models.offline.category_false_reject_rate=0.0",
]


@pytest.fixture(scope="module")
def episodes(tmp_path_factory):
    ds = load_dataset("prochouse:val_seen?n=2", cache_dir=tmp_path_factory.mktemp("datasets"))
    return ds, [dataclasses.replace(ep, max_steps=150) for ep in ds.episodes]


def _run(episodes, *overrides):
    ds, eps = episodes
    cfg = load_config(None, [*FAST, *overrides])
    sim = ProcHouseSimulator(cfg.sim, scenes_dir=ds.scenes_dir)
    models = build_models(cfg)
    return [run_episode(cfg, ep, sim, models, seed=0) for ep in eps]


def test_verified_pool_compares_only_accepted_candidates_and_records_the_rejected(episodes):
    records = _run(episodes, *NOISY, "pool.verification=verified")
    rejected_junk = 0
    for rec in records:
        assert rec.error is None, rec.error
        verdicts = {c["id"]: c["verification"] for c in rec.candidates}
        assert verdicts and all(v["status"] in ("pending", "accepted", "rejected") for v in verdicts.values())
        for c in rec.candidates:
            if c["verification"]["status"] == "rejected":
                assert "not a" in c["verification"]["reason"]
                # (a candidate that merged a false positive into a real instance may be judged by
                # the false positive's larger views; one that is all junk is always rejected)
                rejected_junk += not c["is_target"] and not c["is_distractor"]
        q = rec.extra["pool_quality"]
        assert q["rejected"] == sum(v["status"] == "rejected" for v in verdicts.values())
        if q["trigger_step"] is not None:  # where the target was, consistent with target_in_pool
            assert q["target_stage"] in TARGET_STAGES
            assert (q["target_stage"] == "in_pool") == q["target_in_pool"]
            if q["target_stage"] == "rejected":  # a candidate on the target was rejected by then
                assert any(
                    c["is_target"] and c["verification"]["status"] == "rejected" for c in rec.candidates
                )
        for run in rec.extra["notes"]["rcj_runs"]:  # comparison saw accepted candidates only
            assert all(verdicts[cid]["status"] == "accepted" for cid in run["pool"] if cid in verdicts)
    assert rejected_junk > 0  # the planted false positives were caught


def test_early_trigger_compares_with_its_estimate_as_the_prior_and_explores_on(episodes):
    records = _run(episodes, "agent.trigger=early", "rcj.policy=belief")
    compared = 0
    for rec in records:
        assert rec.error is None, rec.error
        notes = rec.extra["notes"]
        triggers = notes.get("triggers") or []
        runs = notes["rcj_runs"]
        if not triggers:
            continue
        first = triggers[0]
        assert "p_in_pool" in first and 0.0 < first["p_in_pool"] < 1.0
        assert rec.extra["pool_quality"]["trigger_reason"] in (
            "n_min",
            "trigger_step",
            "exhausted",
            "saturated",
            "budget",
            "in_pool",
        )
        # every comparison started from 1 - the estimate of that moment as P(not in the pool),
        # unless the map said the pool was complete (None: rcj.policy.prior_out)
        assert len(notes["prior_out"]) == len(runs) >= 1
        prior = notes["prior_out"][0]
        assert prior is None or prior == pytest.approx(1.0 - first["p_in_pool"], abs=1e-3)
        compared += prior is not None
        for run, after in zip(runs, runs[1:]):
            # a run that ended without a choice was followed by exploration and another run
            assert run["status"] in ("need_more_candidates", "forced_choice")
            if run["status"] == "forced_choice":  # uncertain: explored on
                assert run["belief"]["out"] >= 0.3
            assert after["step"] > run["step"]
        # out of steps or frontiers with questions left: a last comparison, not a blind pick
        for forced in notes.get("forced", []):
            if "while re-exploring" in forced["reason"]:
                assert rec.nq == load_config(None, FAST).rcj.question_budget
    assert compared


def test_early_trigger_with_verification_checks_candidates_found_while_exploring_on(episodes):
    records = _run(
        episodes,
        *NOISY,
        "pool.verification=verified",
        "agent.trigger=early",
        "rcj.policy=belief",
        # these short episodes compare without a counted candidate's estimate, so the configured
        # prior applies: above the resume threshold, every first comparison explores on
        "rcj.policy.prior_out=0.6",
    )
    maturity = load_config(None, FAST).pool.maturity_steps
    explored_on = 0
    for rec in records:
        assert rec.error is None, rec.error
        verdicts = {c["id"]: c["verification"] for c in rec.candidates}
        notes = rec.extra["notes"]
        runs = notes["rcj_runs"]
        for run in runs:  # every comparison saw accepted candidates only
            assert all(verdicts[cid]["status"] == "accepted" for cid in run["pool"] if cid in verdicts)
        if not runs or runs[0]["status"] == "target_found":
            continue
        # while exploring on, a candidate gets its category check once mature, not only with
        # enough evidence: none that matured before exploring on ended is left pending
        ends = [r["step"] for r in runs[1:]] + [f["step"] for f in notes.get("forced", [])]
        end = min(ends) if ends else rec.steps
        matured = [c for c in rec.candidates if c["first_seen_step"] + maturity < end]
        assert all(verdicts[c["id"]]["status"] != "pending" for c in matured)
        explored_on += 1
    assert explored_on  # the episodes did explore on


def test_a_belief_round_reaches_the_progress_callback_right_after_its_answer(tmp_path):
    # what `procompnav demo` prints: each answer, then the belief it left, then the next question
    ds = load_dataset("prochouse:val_seen?n=3", cache_dir=tmp_path)
    ep = dataclasses.replace(ds.episodes[2], max_steps=150)  # one that asks its 4 questions
    cfg = load_config(None, [*FAST, "rcj.policy=belief"])
    sim = ProcHouseSimulator(cfg.sim, scenes_dir=ds.scenes_dir)
    events: list[tuple[str, dict]] = []
    rec = run_episode(cfg, ep, sim, build_models(cfg), seed=0, progress=lambda e, p: events.append((e, p)))
    names = [e for e, _ in events]
    answers = [i for i, name in enumerate(names) if name == "answer"]
    assert len(answers) == rec.nq > 0
    assert all(names[i + 1] == "round" and "belief" in events[i + 1][1] for i in answers)
    shown = [(p["chosen_attribute"], p["belief"]) for e, p in events if e == "round"]
    assert shown == [(r["chosen_attribute"], r["belief"]) for r in rec.rounds]  # the record's, in order
