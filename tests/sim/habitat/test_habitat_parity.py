"""Real habitat-sim against the ProcHouse simulator on the same ProcHouse episodes (``sim.backend=habitat``).

Skipped where habitat_sim does not import (CI); docs/habitat.md builds it on a CPU. What must agree:

* the start pose (position, heading, camera height): the episode's, placed by both (habitat-sim's
  agent stands on the navmesh surface, within one voxel, 1 cm, above the floor);
* d0, within a stated tolerance: the grid's 8-connected paths over-estimate a shortest path by
  up to 8.3 % (1 / cos 22.5 deg), and the grid and the navmesh each snap the start and the goal
  view points to their own 5 cm cells: ``|d0_habitat - d0_prochouse| <= 0.09 d0_prochouse + 0.2 m``;
* the positions along a fixed action script (the ProcHouse shortest-path follower's actions,
  replayed), step by step until habitat-sim's navmesh first alters a forward step (near
  obstacles the two collision rules differ: grid cells vs a navmesh eroded by the radius);
* success and SPL of that trajectory (SPL within the d0 tolerance, as d0 is its numerator);
* the four agents play episodes end to end through habitat-sim with the embedded models.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math

import numpy as np
import pytest

from procompnav.sim.habitat.prochouse import NAVMESH_CELL_HEIGHT
from procompnav.sim.types import Action

pytestmark = [
    pytest.mark.habitat,
    pytest.mark.skipif(
        importlib.util.find_spec("habitat_sim") is None,
        reason="habitat_sim is not importable here (conda with an NVIDIA GPU, or the CPU rig of docs/habitat.md)",
    ),
]

SIZE = 96
N_EPISODES = 4
D0_REL, D0_ABS = 0.09, 0.2  # module docstring: grid metric bound + two cell snaps
CLEARANCE = 0.1  # two navmesh cells: the follower's margin beyond the agent radius


@pytest.fixture(scope="module")
def cfg():
    from procompnav.sim.prochouse.config import ProcHouseConfig

    # ProcHouse's ray caster: its moderngl context and habitat-sim's cannot share one process
    # (whichever was made current last receives the other's draws); the frames are the same
    return ProcHouseConfig(width=SIZE, height=SIZE, renderer="raycast")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, cfg):
    from procompnav.sim.datasets import load_dataset

    root = tmp_path_factory.mktemp("cache")
    return load_dataset(f"prochouse:val_seen?n={N_EPISODES}&seed=0", cache_dir=root, config=cfg)


@pytest.fixture(scope="module")
def sims(dataset, cfg):
    native = dataset.make_simulator(cfg)
    habitat = dataset.make_simulator(dataclasses.replace(cfg, backend="habitat"))
    yield native, habitat
    native.close()
    habitat.close()


def follow_shortest_path(sim, max_steps: int = 400) -> list[Action]:
    """The actions of a greedy follower of the ProcHouse geodesic field, ending with STOP near the goal.

    Each step turns towards, or moves along, whichever of the 12 reachable headings gives the
    free forward step with the lowest geodesic distance, keeping ``CLEARANCE`` beyond the agent
    radius from every obstacle where it can (the navmesh's border lies up to a cell inside the
    grid's); it stops within half the success radius.
    """
    from procompnav.sim.prochouse.navgrid import point_rect_distance

    body = sim.embodiment
    rects = sim.navgrid.obstacle_rects
    actions: list[Action] = []
    turn = math.radians(body.turn_angle)
    for _ in range(max_steps):
        if sim.measure().distance_to_goal < 0.5 * body.success_distance:
            break
        pos, yaw = sim._pos.copy(), sim._yaw
        best = (math.inf, math.inf, 0)
        for k in range(12):
            heading = yaw + k * turn
            new = pos + body.forward_step * np.array([math.cos(heading), math.sin(heading)])
            if sim._path_free(pos, new):
                tight = float(point_rect_distance(new[None], rects).min()) < body.agent_radius + CLEARANCE
                d = float(sim.navgrid.lookup(sim._goal_field, new)[0])
                best = min(best, (float(tight), d, k))
        k = best[2]
        action = Action.MOVE_FORWARD if k == 0 else Action.TURN_LEFT if k <= 6 else Action.TURN_RIGHT
        sim.step(action)
        actions.append(action)
    sim.step(Action.STOP)
    return [*actions, Action.STOP]


def test_start_pose_and_d0_agree(dataset, sims):
    native, habitat = sims
    for episode in dataset.episodes:
        a, b = native.reset(episode), habitat.reset(episode)
        assert (b.pose.x, b.pose.y) == pytest.approx((a.pose.x, a.pose.y), abs=1e-4)
        assert math.remainder(b.pose.yaw - a.pose.yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-5)
        # the same camera (OpenCV axes), up to the navmesh surface's height above the floor
        np.testing.assert_allclose(b.camera_to_world, a.camera_to_world, atol=NAVMESH_CELL_HEIGHT + 1e-3)
        d_native, d_habitat = native.measure().shortest_path, habitat.measure().shortest_path
        assert abs(d_habitat - d_native) <= D0_REL * d_native + D0_ABS, (
            episode.episode_id,
            d_native,
            d_habitat,
        )
        assert b.instance_ids is not None and b.depth.max() > 0


def test_first_frames_see_the_same_instances(dataset, sims):
    native, habitat = sims
    for episode in dataset.episodes:
        a, b = native.reset(episode), habitat.reset(episode)
        # the same geometry from the same camera: most pixels carry the same instance id
        # (edges differ by rasterisation; both use 0 for the structure)
        assert (a.instance_ids == b.instance_ids).mean() > 0.95, episode.episode_id
        valid = (a.depth > 0) & (b.depth > 0)
        assert np.median(np.abs(a.depth[valid] - b.depth[valid])) < 0.01


def test_a_replayed_action_script_gives_the_same_positions_success_and_spl(dataset, sims):
    native, habitat = sims
    body = habitat.embodiment
    matched = total = altered_episodes = 0
    for episode in dataset.episodes:
        native.reset(episode)
        script = follow_shortest_path(native)
        m_native = native.measure()
        assert m_native.success, f"the follower did not reach the goal of episode {episode.episode_id}"
        native.reset(episode)
        before = habitat.reset(episode)
        altered = False
        for action in script:
            a, b = native.step(action), habitat.step(action)
            if action == Action.MOVE_FORWARD:
                # habitat-sim's navmesh shortens or bends a step near its border (without
                # always calling it a collision); until it first does, both move by one rule
                moved = math.hypot(b.pose.x - before.pose.x, b.pose.y - before.pose.y)
                altered |= abs(moved - body.forward_step) > 1e-3
            if not altered:
                assert (b.pose.x, b.pose.y) == pytest.approx((a.pose.x, a.pose.y), abs=2e-3)
                matched += 1
            assert math.remainder(b.pose.yaw - a.pose.yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-4)
            total += 1
            before = b
        m_native, m_habitat = native.measure(), habitat.measure()
        assert m_habitat.steps == m_native.steps == len(script) and m_habitat.stop_called
        altered_episodes += altered
        if not altered:  # the same trajectory: its success and SPL differ only through d0
            assert m_habitat.path_length == pytest.approx(m_native.path_length, abs=1e-2)
            if abs(m_habitat.distance_to_goal - body.success_distance) > D0_ABS:
                assert m_habitat.success == m_native.success
            tol = D0_REL * m_native.shortest_path + D0_ABS
            assert m_habitat.spl == pytest.approx(m_native.spl, abs=tol / max(m_native.path_length, 1e-9))
    print(f"positions equal on {matched}/{total} steps; {altered_episodes} episode(s) altered by the navmesh")
    assert altered_episodes < len(dataset.episodes), "every trajectory was altered: nothing was compared"


@pytest.mark.parametrize("agent", ["procompnav", "aiuta", "pooled", "first-detection"])
def test_the_four_agents_play_through_habitat_sim(dataset, agent, tmp_path):
    from procompnav.cli import main

    out = tmp_path / agent
    rc = main(
        [
            "eval",
            "--agent",
            agent,
            "--dataset",
            str(dataset.name),
            "--scenes-dir",
            str(dataset.scenes_dir.parent.parent),
            "--episodes",
            "2",
            "--workers",
            "1",
            "--out",
            str(out),
            "--set",
            "sim.backend=habitat",
            "--set",
            f"sim.width={SIZE}",
            "--set",
            f"sim.height={SIZE}",
        ]
    )
    assert rc == 0
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text(encoding="utf-8").splitlines()]
    assert len(records) == 2
    for record in records:
        assert record["error"] in (None, ""), record["error"]
        assert record["termination"] != "error" and record["steps"] > 0
        assert len(record["trajectory"]) == record["steps"] + 1  # the start, then one pose a step
        assert math.isfinite(record["distance_to_goal"])
    # the ground-truth detector saw instances through habitat-sim's semantic sensor
    assert any(record["pool_size"] > 0 for record in records)


def test_the_shared_pool_stage_resumes_through_checkpoint_and_restore(dataset, sims, tmp_path):
    # procompnav saves its episode state where the pool stage ends (the simulator's part is
    # checkpoint()); pooled restores it and must write the record it writes from the start
    from procompnav.agents.episode import run_episode
    from procompnav.agents.models import build_models
    from procompnav.agents.prefix_cache import PrefixCache
    from procompnav.config import load_config

    _, habitat = sims
    fast = [f"sim.width={SIZE}", f"sim.height={SIZE}", "sim.backend=habitat", "agent.trigger_step=100"]

    def cfg(agent):
        return load_config(None, [*fast, f"agent.name={agent}"])

    def stable(record):
        d = record.to_dict()
        d.pop("timings")
        return d

    models = build_models(cfg("procompnav"))
    cache = PrefixCache(tmp_path / "prefixes")
    resumed = 0
    for episode in dataset.episodes[:2]:
        solo = run_episode(cfg("pooled"), episode, habitat, models, seed=3)
        run_episode(cfg("procompnav"), episode, habitat, models, seed=3, prefix_cache=cache)
        shared = run_episode(cfg("pooled"), episode, habitat, models, seed=3, prefix_cache=cache)
        assert shared.error is None, shared.error
        assert stable(shared) == stable(solo)
        resumed += "prefix_shared" in shared.timings
    assert resumed >= 1, "no episode reached the pool stage's end; lower agent.trigger_step"
