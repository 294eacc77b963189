"""Mapping, planning and exploration on the embedded ProcHouse world against its ground-truth navigable grid."""

import math

import numpy as np
import pytest

from procompnav.navigation.config import ExplorationConfig, PaperApproach
from procompnav.navigation.explorer import Explorer
from procompnav.navigation.maps import GridMap
from procompnav.sim.types import Action, Episode, Goal

prochouse = pytest.importorskip("procompnav.sim.prochouse.simulator")
from procompnav.core.embodiment import Embodiment  # noqa: E402
from procompnav.sim.prochouse.config import HouseConfig, ProcHouseConfig  # noqa: E402

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives


def make_sim(hfov=79.0, pitch=0.0, size=128):
    # The reference's effective 79° FOV (authors' code §3.11) separates planning from the blind zone
    # of the paper's 30° camera; benchmarks/bench_navigation.py reports both.
    cfg = ProcHouseConfig(hfov_deg=hfov, camera_pitch_deg=pitch, width=size, height=size, house=HouseConfig())
    try:
        return prochouse.ProcHouseSimulator(cfg)
    except Exception as exc:  # pragma: no cover - no EGL
        pytest.skip(f"ProcHouse renderer unavailable: {exc}")


def episode(scene, start, yaw=0.0, goal=(1.0, 1.0)):
    g = Goal(0, (goal[0], goal[1], 0.0), ((float(goal[0]), float(goal[1])),))
    return Episode("nav", scene, "x", g, (float(start[0]), float(start[1])), yaw, max_steps=500)


def load(sim, seed):
    scene = f"prochouse-s{seed}"
    try:
        sim.reset(episode(scene, (1.0, 1.0)))
    except Exception:
        pass  # (1, 1) may not be navigable; the grid is loaded anyway
    return scene, sim.navgrid


def random_free(grid, rng, n):
    rr, cc = np.nonzero(grid.main)
    i = rng.integers(len(rr), size=n)
    return grid.cell_center(rr[i], cc[i])


def test_sweep_free_space_is_inside_the_navgrid():
    sim = make_sim()
    rng = np.random.default_rng(0)
    precisions = {"explored": [], "seen": []}
    for seed in (1, 2, 3):
        scene, grid = load(sim, seed)
        start = random_free(grid, rng, 1)[0]
        obs = sim.reset(episode(scene, start))
        cfg = ExplorationConfig(depth_stride=2)
        m = GridMap(cfg, tuple(start), BODY.agent_radius)
        for _ in range(12):
            m.update(obs.depth, obs.intrinsics, obs.camera_to_world)
            obs = sim.step(Action.TURN_LEFT)
        for name, mask in (("explored", m.explored & ~m.inflated), ("seen", m.seen & ~m.inflated)):
            rr, cc = np.nonzero(mask)
            xy = m.cell_to_world(np.stack([rr, cc], axis=1))
            gr, gc = grid.cell_of(xy)
            precisions[name].append(grid.navigable[gr, gc].mean())
            assert rr.size > 400  # at least 1 m² of free space
    # Cells we call free that the navgrid blocks: low furniture inside the camera's blind zone
    # (closer than ~1.3 m, below the lowest ray; counted as explored by the fog of war but not
    # "seen") and 1-cell rounding at box edges. Measured on six houses: explored 0.94-0.99,
    # seen 0.96-0.99; the floors leave a few points of slack, a leak or a mirrored map scores < 0.7.
    assert min(precisions["explored"]) >= 0.90, precisions
    assert min(precisions["seen"]) >= 0.94, precisions


@pytest.mark.slow
@pytest.mark.parametrize(
    ("hfov", "pitch"),
    [
        (79.0, 0.0),  # the FOV of the authors' runs (authors' code §3.11), level camera
        # the paper's 30° FOV with the camera pitched 30° down, which sees the floor ahead
        (30.0, -30.0),
    ],
)
def test_planner_reaches_random_goals_in_houses_without_collisions(hfov, pitch):
    # Issue 5's criterion: goals reached without any collision in >= 95 % of random pairs, for a
    # camera that sees the floor it drives on. The paper's level 30° camera cannot see furniture
    # lower than its lowest ray closer than ~1-5 m; benchmarks/bench_navigation.py reports that
    # case (and why) separately.
    sim = make_sim(hfov, pitch, size=256)  # the simulator's default image, as the benchmark
    rng = np.random.default_rng(0)
    successes, clean = 0, 0
    n = 20
    for k in range(n):
        scene, grid = load(sim, 1 + k // 2)
        while True:
            a, b = random_free(grid, rng, 2)
            d0 = grid.lookup(grid.distance_field(b[None]), a[None])[0]
            if 3.0 < d0 < 15.0:
                break
        obs = sim.reset(episode(scene, a, float(rng.uniform(-math.pi, math.pi)), goal=b))
        ex = Explorer(ExplorationConfig(approach=PaperApproach(stop_radius=0.5)), BODY)
        ex.reset("x")
        collisions = 0
        for _ in range(500):
            ex.observe(obs)
            act = ex.approach(np.array([b]))
            obs = sim.step(act)
            collisions += obs.collided
            if act == Action.STOP or sim.episode_over:
                break
        m = sim.measure()
        successes += m.success
        clean += m.success and collisions == 0
    # On 100 pairs (the benchmark): 99 % reached / 96 % clean at 79°, 98 % / 95 % pitched.
    assert successes >= 19, successes
    assert clean >= 19, clean


@pytest.mark.slow
def test_exploration_covers_most_of_a_house():
    sim = make_sim(hfov=30.0)
    scene, grid = load(sim, 2)
    rng = np.random.default_rng(1)
    start = random_free(grid, rng, 1)[0]
    obs = sim.reset(episode(scene, start))
    ex = Explorer(ExplorationConfig(), BODY)
    ex.reset("x")
    for _ in range(499):
        ex.observe(obs)
        a = ex.explore()
        if a is None:
            break
        obs = sim.step(a)
    rr, cc = np.nonzero(grid.main)
    xy = grid.cell_center(rr, cc)
    cells = ex.map.world_to_cell(xy)
    cov = ex.map.explored[cells[:, 0], cells[:, 1]].mean()
    assert cov >= 0.6, cov
