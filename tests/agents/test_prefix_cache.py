"""The shared pool stage: an agent resumed from another's saved state writes its own record."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from agent_fakes import small_prochouse

from procompnav.agents import make_agent
from procompnav.agents.episode import run_episode
from procompnav.agents.prefix_cache import PrefixCache
from procompnav.config import load_config

# small frames and a short horizon (RCJ forced at step 100) keep the file to seconds
FAST = ["sim.width=96", "sim.height=96", "agent.trigger_step=100"]
N_EPISODES = 3
MAX_STEPS = 160


def _cfg(agent: str, *extra: str):
    return load_config(None, [*FAST, f"agent.name={agent}", *extra])


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    return small_prochouse(tmp_path_factory.mktemp("datasets"), _cfg("procompnav"), N_EPISODES, MAX_STEPS)


def _stable(rec) -> dict:
    d = rec.to_dict()
    d.pop("timings")
    return d


@pytest.fixture(scope="module")
def solo(world):
    """Each agent's records played from the start, without a cache."""
    episodes, sim, models = world
    return {
        agent: [run_episode(_cfg(agent), ep, sim, models, seed=3) for ep in episodes]
        for agent in ("procompnav", "pooled")
    }


@pytest.mark.parametrize("first,second", [("procompnav", "pooled"), ("pooled", "procompnav")])
def test_the_second_agent_resumes_and_writes_the_record_of_a_run_from_the_start(
    world, solo, tmp_path, first, second
):
    episodes, sim, models = world
    cache = PrefixCache(tmp_path / "prefixes")
    resumed = 0
    for i, ep in enumerate(episodes):
        saver = run_episode(_cfg(first), ep, sim, models, seed=3, prefix_cache=cache)
        assert _stable(saver) == _stable(solo[first][i])  # saving changes nothing either
        rec = run_episode(_cfg(second), ep, sim, models, seed=3, prefix_cache=cache)
        assert rec.error is None, rec.error
        assert _stable(rec) == _stable(solo[second][i])
        if "prefix_shared" in rec.timings:
            resumed += 1
            # the saved steps count in the resumed record's time, as if played here
            assert rec.timings["total"] >= rec.timings["prefix_shared"] > 0
    assert resumed >= 2, "the test episodes should reach the trigger; lower agent.trigger_step"
    assert len(list((tmp_path / "prefixes").glob("*.pkl"))) == resumed


def test_only_agents_of_one_prefix_and_config_share(world):
    episodes, sim, _ = world
    ep = episodes[0]
    pcn, pooled = make_agent("procompnav", _cfg("procompnav")), make_agent("pooled", _cfg("pooled"))
    assert PrefixCache.key(pcn, _cfg("procompnav"), ep, 3) == PrefixCache.key(pooled, _cfg("pooled"), ep, 3)
    assert PrefixCache.key(pcn, _cfg("procompnav"), ep, 3) != PrefixCache.key(pcn, _cfg("procompnav"), ep, 4)
    # any other field makes another key; the rcj section is read only after the pool stage
    other = _cfg("procompnav", "pool.verification=verified")
    assert PrefixCache.key(pcn, other, ep, 3) != PrefixCache.key(pcn, _cfg("procompnav"), ep, 3)
    ablation = _cfg("procompnav", "rcj.tau=0.7", "rcj.policy=belief")
    assert PrefixCache.key(pcn, ablation, ep, 3) == PrefixCache.key(pcn, _cfg("procompnav"), ep, 3)
    # the eval section (workers, output) does not act on the episode
    assert PrefixCache.key(pcn, _cfg("procompnav", "eval.workers=4"), ep, 3) == PrefixCache.key(
        pcn, _cfg("procompnav"), ep, 3
    )
    for agent in ("aiuta", "first-detection"):
        assert not PrefixCache.shares(make_agent(agent, _cfg(agent)), sim)
    assert PrefixCache.shares(pcn, sim) and not PrefixCache.shares(pcn, object())


def test_a_damaged_file_is_ignored_and_the_episode_played_from_its_start(world, solo, tmp_path, caplog):
    episodes, sim, models = world
    cache = PrefixCache(tmp_path)
    run_episode(_cfg("procompnav"), episodes[0], sim, models, seed=3, prefix_cache=cache)
    (saved,) = tmp_path.glob("*.pkl")
    saved.write_bytes(saved.read_bytes()[: saved.stat().st_size // 2])
    with caplog.at_level(logging.WARNING, logger="procompnav.agents.prefix_cache"):
        rec = run_episode(_cfg("pooled"), episodes[0], sim, models, seed=3, prefix_cache=cache)
    assert "playing the episode from its start" in caplog.text
    assert "prefix_shared" not in rec.timings
    assert _stable(rec) == _stable(solo["pooled"][0])
    # the unusable file was replaced by pooled's own state at the end of its pool stage
    again = run_episode(_cfg("procompnav"), episodes[0], sim, models, seed=3, prefix_cache=cache)
    assert "prefix_shared" in again.timings and _stable(again) == _stable(solo["procompnav"][0])


@pytest.mark.parametrize(
    "extra",
    [["pool.verification=verified"], ["agent.trigger=early"], ["user.error_rate=0.2"]],
    ids=["verified_pool", "early_trigger", "user_errors"],
)
def test_options_that_act_before_the_trigger_share_alike(world, tmp_path, extra):
    episodes, sim, models = world
    cache = PrefixCache(tmp_path)
    resumed = 0
    for ep in episodes[:2]:
        alone = run_episode(_cfg("pooled", *extra), ep, sim, models, seed=5)
        run_episode(_cfg("procompnav", *extra), ep, sim, models, seed=5, prefix_cache=cache)
        rec = run_episode(_cfg("pooled", *extra), ep, sim, models, seed=5, prefix_cache=cache)
        resumed += "prefix_shared" in rec.timings
        assert _stable(rec) == _stable(alone)
    assert resumed >= 1


@pytest.mark.parametrize(
    "agent,rcj",
    [
        ("procompnav", ["rcj.policy=belief"]),
        ("procompnav", ["rcj.tau=0.7", "rcj.question_budget=2"]),
        ("procompnav", ["rcj.policy=belief", "rcj.policy.confirm=false"]),
        ("pooled", ["rcj.question_budget=2"]),
    ],
    ids=["belief", "tau_budget", "belief_ablation", "pooled_budget"],
)
def test_comparison_variants_resume_the_default_pool_stage(world, tmp_path, agent, rcj):
    """RCJ variants load the pool stage another RCJ setting saved, and write their own records."""
    episodes, sim, models = world
    cache = PrefixCache(tmp_path)
    resumed = 0
    for ep in episodes[:2]:
        alone = run_episode(_cfg(agent, *rcj), ep, sim, models, seed=5)
        run_episode(_cfg("procompnav"), ep, sim, models, seed=5, prefix_cache=cache)
        rec = run_episode(_cfg(agent, *rcj), ep, sim, models, seed=5, prefix_cache=cache)
        resumed += "prefix_shared" in rec.timings
        assert rec.error is None and _stable(rec) == _stable(alone)
    assert resumed >= 1


def test_textnav_episodes_share_alike(tmp_path_factory, tmp_path):
    cfg = load_config("textnav", FAST)
    episodes, sim, models = small_prochouse(tmp_path_factory.mktemp("textnav"), cfg, 2, MAX_STEPS, "textnav")
    cache = PrefixCache(tmp_path)
    resumed = 0
    for ep in episodes:
        cfgs = {a: load_config("textnav", [*FAST, f"agent.name={a}"]) for a in ("procompnav", "pooled")}
        alone = run_episode(cfgs["procompnav"], ep, sim, models, seed=1)
        run_episode(cfgs["pooled"], ep, sim, models, seed=1, prefix_cache=cache)
        rec = run_episode(cfgs["procompnav"], ep, sim, models, seed=1, prefix_cache=cache)
        resumed += "prefix_shared" in rec.timings
        assert rec.error is None and _stable(rec) == _stable(alone)
    assert resumed >= 1


def test_a_subclass_shares_only_when_it_declares_the_prefix_itself(world):
    from procompnav.agents.procompnav import ProCompNavAgent

    _, sim, _ = world

    class Eager(ProCompNavAgent):  # a plug-in that may act otherwise before the trigger
        pass

    class Declared(ProCompNavAgent):
        prefix = "pool_stage"

    cfg = _cfg("procompnav")
    assert not PrefixCache.shares(Eager(cfg), sim)
    assert PrefixCache.shares(Declared(cfg), sim)


def test_with_an_observer_nothing_is_saved_or_read(world, tmp_path):
    episodes, sim, models = world
    steps = []

    class Watch:
        def on_step(self, state, action, detections):
            steps.append(state.step)

    cache = PrefixCache(tmp_path)
    run_episode(_cfg("procompnav"), episodes[0], sim, models, seed=3, prefix_cache=cache, observer=Watch())
    assert steps and not list(tmp_path.glob("*.pkl"))


def test_simulator_checkpoint_restores_pose_measures_and_frame(world):
    episodes, sim, _ = world
    ep = episodes[0]
    sim.reset(ep)
    for action in (2, 1, 1, 3, 1):
        obs = sim.step(action)
    cp, before = sim.checkpoint(), sim.measure()
    sim.reset(ep)
    again = sim.restore(cp)
    assert sim.measure() == before and again.step == obs.step == 5
    assert np.array_equal(again.depth, obs.depth) and np.array_equal(again.instance_ids, obs.instance_ids)
    assert np.array_equal(again.rgb, obs.rgb)
    with pytest.raises(Exception, match="checkpoint is of episode"):
        sim.reset(episodes[1])
        sim.restore(cp)
    sim.reset(ep)
    with pytest.raises(Exception, match="another house"):
        sim.restore({**cp, "house": "0" * 32})
