"""Every agent end to end on small ProcHouse episodes with the offline models and the oracle user."""

from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest
from agent_fakes import small_prochouse

from procompnav.agents.episode import run_episode
from procompnav.agents.models import Models, build_models
from procompnav.agents.record import EpisodeRecord
from procompnav.config import Config, load_config
from procompnav.core.types import Answer
from procompnav.sim.datasets import load_dataset
from procompnav.sim.prochouse.simulator import ProcHouseSimulator
from procompnav.users import HumanUser

# small frames and a short horizon (150 steps, RCJ forced at 100) keep the file to seconds
FAST = ["sim.width=96", "sim.height=96", "agent.trigger_step=100", "agent.aiuta_best_step=100"]
N_EPISODES = 4
MAX_STEPS = 150


def _cfg(agent: str, *extra: str) -> Config:
    return load_config(None, [*FAST, f"agent.name={agent}", *extra])


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    cfg = _cfg("procompnav")
    episodes, sim, models = small_prochouse(tmp_path_factory.mktemp("datasets"), cfg, N_EPISODES, MAX_STEPS)
    return cfg, episodes, sim, models


def _strip(rec: EpisodeRecord) -> dict:
    d = rec.to_dict()
    d.pop("timings")
    return d


@pytest.fixture(scope="module")
def asking(world):
    """An episode in which the ProCompNav agent asks the oracle at least one question."""
    cfg, episodes, sim, models = world
    for ep in episodes:
        rec = run_episode(cfg, ep, sim, models, seed=0)
        if rec.nq > 0:
            return ep, rec
    raise AssertionError("no episode of the test dataset leads to a question; enlarge N_EPISODES")


@pytest.mark.parametrize("agent", ["procompnav", "aiuta", "pooled", "first-detection"])
def test_agent_runs_end_to_end(world, agent):
    _, episodes, sim, models = world
    episodes = episodes[:2]
    cfg = _cfg(agent)
    for i, ep in enumerate(episodes):
        rec = run_episode(cfg, ep, sim, models, seed=i)
        assert rec.error is None, rec.error
        assert rec.agent == agent and rec.episode_id == ep.episode_id
        assert rec.termination and rec.termination != "error"
        assert 0 < rec.steps <= ep.max_steps and len(rec.trajectory) == rec.steps + 1
        assert rec.timings["total"] > 0 and "render" in rec.timings
        assert rec.nq == sum(e["error"] is None for e in rec.dialogue)
        if rec.selected_candidate is not None:
            assert rec.selected_candidate in {c["id"] for c in rec.candidates}
        if agent == "procompnav":
            assert {e["kind"] for e in rec.dialogue} <= {"yes_no"}
            assert rec.nq <= cfg.rcj.question_budget
            assert rec.rl == rec.nq  # the oracle answers "Yes"/"No": one token each
        if agent == "first-detection":
            assert rec.dialogue == []
        if agent in ("aiuta", "pooled"):
            assert {e["kind"] for e in rec.dialogue} <= {"open"}


def test_aiuta_asks_open_questions(world):
    _, episodes, sim, models = world
    recs = [run_episode(_cfg("aiuta"), ep, sim, models, seed=i) for i, ep in enumerate(episodes)]
    asked = [e for r in recs for e in r.dialogue]
    assert asked and all(e["kind"] == "open" and e["answer"] for e in asked)
    assert sum(r.rl for r in recs) > sum(r.nq for r in recs)  # sentences, not single tokens


def test_same_seed_gives_the_same_record(world):
    cfg, episodes, sim, models = world
    a = run_episode(cfg, episodes[0], sim, models, seed=3)
    b = run_episode(cfg, episodes[0], sim, models, seed=3)
    assert _strip(a) == _strip(b)


def test_record_candidates_carry_ground_truth(asking):
    ep, rec = asking
    assert rec.candidates and rec.target_id == ep.goal.object_id
    for c in rec.candidates:
        assert c["instance_id"] > 0 and c["is_target"] == (c["instance_id"] == rec.target_id)
    EpisodeRecord.from_dict(rec.to_dict())


class _BrokenCaptioner:
    def describe(self, collage, views, category):
        raise RuntimeError("captioner exploded")


def test_a_failing_component_is_recorded_not_raised(world, asking):
    cfg, _, sim, models = world
    broken = Models(**{**models.__dict__, "captioner": _BrokenCaptioner()})
    rec = run_episode(cfg, asking[0], sim, broken, seed=0)
    assert rec.termination == "error" and not rec.success
    assert "captioner exploded" in rec.error and "Traceback" in rec.error
    assert rec.steps > 0 and rec.pool_size > 0 and len(rec.trajectory) == rec.steps + 1


class _Failing:
    def answer(self, question):
        return Answer(text="", error="user simulator unreachable")


def test_a_failing_user_is_recorded_and_never_counted(world, asking):
    cfg, _, sim, models = world
    rec = run_episode(cfg, asking[0], sim, models, seed=0, user=_Failing())
    assert rec.error is None and rec.nq == 0 and rec.rl == 0
    assert rec.dialogue and all(e["error"] == "user simulator unreachable" for e in rec.dialogue)
    assert all(e["value"] is None for e in rec.dialogue)


def test_human_user_with_a_scripted_terminal(world, asking, tmp_path):
    _, _, sim, models = world
    cfg = _cfg("procompnav", "agent.write_collages=true", f"agent.collage_dir={tmp_path}")
    out = io.StringIO()
    user = HumanUser(io.StringIO("what?\n" + "yes\nno\n" * 10), out)
    events: list[str] = []
    rec = run_episode(cfg, asking[0], sim, models, seed=0, user=user, progress=lambda e, p: events.append(e))
    assert rec.error is None and rec.dialogue
    assert rec.dialogue[0]["value"] is True and rec.nq == len(rec.dialogue)
    assert "Please answer 'yes' or 'no'." in out.getvalue()
    collages = sorted(tmp_path.rglob("candidate_*.png"))
    assert collages and str(collages[0]) in out.getvalue()
    assert events[0] == "episode_start" and events[-1] == "episode_end" and "question" in events
    assert np.isfinite(rec.distance_to_goal)


@pytest.fixture(scope="module")
def textnav(tmp_path_factory):
    cfg = _cfg("procompnav")
    ds = load_dataset("prochouse:textnav?n=2", cache_dir=tmp_path_factory.mktemp("textnav"))
    sim = ProcHouseSimulator(cfg.sim, scenes_dir=ds.scenes_dir)
    episodes = [dataclasses.replace(ep, max_steps=MAX_STEPS) for ep in ds.episodes]
    return episodes, sim, build_models(cfg)


def test_textnav_agents_ask_nothing_and_use_the_text_goal(textnav):
    episodes, sim, models = textnav
    assert all(ep.text_goal is not None for ep in episodes)
    for agent in ("procompnav", "aiuta"):
        cfg = _cfg(agent, "agent.trigger_step_textnav=100")
        recs = [run_episode(cfg, ep, sim, models, seed=0) for ep in episodes]
        assert all(r.error is None and r.dialogue == [] and r.nq == 0 for r in recs)
        if agent == "procompnav":  # TextNav RCJ (paper App. D): goal attributes, no user
            assert all(r.extra["notes"]["goal_attributes"] for r in recs if r.rounds)
            assert {rd["attribute_source"] for r in recs for rd in r.rounds if rd["chosen_attribute"]} <= {
                "goal"
            }
        else:  # AIUTA on TextNav: Stop or Skip only
            assert {rd["action"] for r in recs for rd in r.rounds} <= {"stop", "skip"}


def test_user_seed_moves_only_the_user_stream(world):
    from procompnav.agents.episode import _seeds

    cfg, episodes, _, _ = world

    def draws(c, seed):
        return [g.random(16) for g in _seeds(c, episodes[0], seed)]

    explorer_a, user_a = draws(cfg, 3)
    explorer_b, user_b = draws(load_config(None, [*FAST, "user.seed=7"]), 3)
    assert np.array_equal(explorer_a, explorer_b)  # exploration is unchanged
    assert not np.array_equal(user_a, user_b)  # another simulated user
    explorer_c, user_c = draws(cfg, 4)  # the episode seed still moves both
    assert not np.array_equal(explorer_a, explorer_c) and not np.array_equal(user_a, user_c)


def test_default_user_seed_keeps_the_streams_of_earlier_releases(world):
    # the evidence in docs/results/ was recorded with SeedSequence([seed, episode seed, key, 0]).spawn(2)
    import zlib

    from procompnav.agents.episode import _seeds

    cfg, episodes, _, _ = world
    ep = episodes[0]
    key = zlib.crc32(f"{ep.scene_id}/{ep.episode_id}".encode())
    old = np.random.SeedSequence([int(cfg.seed), 3, key, 0]).spawn(2)
    for new, ref in zip(_seeds(cfg, ep, 3), old, strict=True):
        assert np.array_equal(new.random(8), np.random.default_rng(ref).random(8))


def test_a_truthful_user_with_another_seed_gives_the_same_record(world):
    cfg, episodes, sim, models = world
    a = run_episode(cfg, episodes[0], sim, models, seed=3)
    b = run_episode(_cfg("procompnav", "user.seed=7"), episodes[0], sim, models, seed=3)
    assert _strip(a) == _strip(b)


def test_textnav_with_the_early_trigger_has_no_in_pool_rule(textnav):
    # TextNav compares with its verifier, not a belief: "early" adds no in_pool rule there
    episodes, sim, models = textnav
    early = _cfg("procompnav", "agent.trigger_step_textnav=100", "agent.trigger=early", "rcj.policy=belief")
    for ep in episodes:
        a = run_episode(early, ep, sim, models, seed=0)
        assert a.error is None and a.nq == 0
        triggers = a.extra["notes"].get("triggers") or []
        assert all(t["reason"] != "in_pool" and "p_in_pool" not in t for t in triggers)
        assert "prior_out" not in a.extra["notes"]
