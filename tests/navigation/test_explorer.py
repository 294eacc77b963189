import inspect
import math

import numpy as np
import pytest
from nav_synth import BoxSim, footprint_distance, room_boxes

from procompnav.core.embodiment import Embodiment
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.explorer import ExplorationTrace, Explorer
from procompnav.sim.types import Action

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives

# Two rooms (6 x 5 and 5 x 5) joined by a 1 m door, a low cabinet and a table-height box.
EXTRA = [
    (6.0, 0.0, 0, 6.1, 2.0, 2.5),
    (6.0, 3.0, 0, 6.1, 5.0, 2.5),
    (3.5, 3.0, 0, 4.5, 4.0, 0.8),
    (8, 1, 0, 9, 1.5, 1.0),
]
CFG = ExplorationConfig(depth_stride=2)


def two_rooms(extra=()):
    return room_boxes(11.0, 5.0, extra=EXTRA + list(extra))


def run(ex, sim, obs, steps=500):
    for _ in range(steps):
        ex.observe(obs)
        a = ex.explore()
        if a is None:
            return obs, True
        obs = sim.step(a)
    return obs, False


def coverage(ex, boxes, w=11.0, d=5.0):
    m = ex.map
    xs, ys = np.meshgrid(np.arange(0.1, w, 0.1), np.arange(0.1, d, 0.1))
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    free = footprint_distance(boxes, pts) >= 0.3
    cells = m.world_to_cell(pts[free])
    return m.explored[cells[:, 0], cells[:, 1]].mean()


def test_matches_the_contract():
    sig = inspect.signature(Explorer.__init__)
    assert list(sig.parameters)[:5] == ["self", "config", "body", "value_scorer", "rng"]
    assert list(inspect.signature(Explorer.approach).parameters)[:2] == ["self", "target_points"]
    for name in ("reset", "observe", "explore", "approach", "map_image"):
        assert callable(getattr(Explorer, name))
    assert isinstance(Explorer.trace, property)
    assert {"poses", "frontier_targets", "loop_scores", "rotations", "blacklisted", "modes"} <= set(
        ExplorationTrace.__dataclass_fields__
    )


def test_explores_two_rooms_without_collisions_then_reports_exhausted():
    boxes = two_rooms()
    sim = BoxSim(boxes)
    ex = Explorer(CFG, BODY)
    ex.reset("chair")
    obs = sim.reset(1.0, 1.0, 0.3)
    obs, exhausted = run(ex, sim, obs)
    assert exhausted
    assert sim.collisions == 0
    assert coverage(ex, boxes) >= 0.95
    tr = ex.trace
    assert tr.modes[:12] == ["rotate"] * 12 and tr.modes[-1] == "exhausted"
    assert len(tr.poses) == len(tr.modes) == len(tr.frontier_targets) == len(tr.loop_scores)
    assert tr.rotations  # line-of-sight rotations fired somewhere beyond 1 m from the start
    for p in tr.rotations:
        assert math.hypot(p[0] - 1.0, p[1] - 1.0) >= CFG.rotation_radius
    # The second room was reached through the door.
    assert max(p[0] for p in tr.poses) > 6.5


@pytest.mark.parametrize("mode", ["paper", "reference"])
def test_approach_stops_near_the_object(mode):
    boxes = two_rooms()
    sim = BoxSim(boxes)
    cfg = ExplorationConfig(depth_stride=2, approach=mode)
    ex = Explorer(cfg, BODY)
    ex.reset("table")
    obs = sim.reset(1.0, 1.0, 0.0)
    obs, _ = run(ex, sim, obs, steps=60)
    # The table-height box in the second room: its surface points.
    xs, ys = np.meshgrid(np.linspace(8, 9, 11), np.linspace(1, 1.5, 6))
    pts = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 1.0)], axis=1)
    for _ in range(300):
        ex.observe(obs)
        a = ex.approach(pts)
        if a == Action.STOP:
            break
        obs = sim.step(a)
    assert a == Action.STOP
    assert sim.collisions == 0
    if mode == "paper":
        assert footprint_distance(boxes[-1:], np.array([[sim.x, sim.y]]))[0] < cfg.approach.stop_radius
        assert ex.trace.modes[-1] == "approach"
    else:
        d = math.hypot(sim.x - 8.5, sim.y - 1.25)
        assert d < cfg.approach.stop_radius or ex.trace.modes[-1] == "stuck"


def test_approach_rejects_bad_points():
    sim = BoxSim(two_rooms())
    ex = Explorer(CFG, BODY)
    ex.reset("x")
    ex.observe(sim.reset(1.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="target_points"):
        ex.approach(np.zeros((0, 3)))


def test_stall_rule_stops_when_the_goal_is_walled_off():
    boxes = room_boxes(5.0, 5.0)
    sim = BoxSim(boxes)
    cfg = ExplorationConfig(depth_stride=2, stall_steps=20)
    ex = Explorer(cfg, BODY)
    ex.reset("x")
    obs = sim.reset(2.5, 2.5, 0.0)
    for _ in range(300):
        ex.observe(obs)
        a = ex.approach(np.array([[20.0, 2.5]]))  # outside the closed room
        if a == Action.STOP:
            break
        obs = sim.step(a)
    assert a == Action.STOP and ex.trace.modes[-1] in ("stuck", "approach")
    assert sim.collisions <= 3


def test_invisible_low_obstacle_is_learnt_from_collisions():
    # 4 cm high (below the 5 cm band) yet blocking: only collisions reveal it.
    kerb = (2.0, 0.0, 0.0, 2.3, 3.5, 0.04)
    boxes = room_boxes(6.0, 5.0, extra=[kerb])
    sim = BoxSim(boxes)
    ex = Explorer(CFG, BODY, rng=np.random.default_rng(1))
    ex.reset("x")
    obs = sim.reset(1.0, 1.0, 0.0)
    goal = np.array([[4.5, 1.0]])  # straight across the kerb
    for _ in range(300):
        ex.observe(obs)
        a = ex.approach(goal)
        if a == Action.STOP:
            break
        obs = sim.step(a)
    assert a == Action.STOP and ex.trace.modes[-1] == "approach"
    assert math.hypot(sim.x - 4.5, sim.y - 1.0) < CFG.approach.stop_radius
    assert 0 < sim.collisions <= 10
    assert "recover" in ex.trace.modes
    rr, cc = np.nonzero(ex.map.obstacle)
    pts = ex.map.cell_to_world(np.stack([rr, cc], axis=1))
    assert (footprint_distance(boxes[-1:], pts) < 0.3).any()  # the kerb is on the map now


def test_value_scorer_steers_the_frontier_choice():
    boxes = room_boxes(14.0, 3.0)  # a corridor longer than the 5 m depth range both ways
    sim = BoxSim(boxes)

    class FacingEast:
        calls = 0

        def score(self, rgb, category):
            FacingEast.calls += 1
            assert category == "sofa"
            return 1.0 if math.cos(sim.yaw) > 0.5 else 0.0

    for scorer, east in ((FacingEast(), True),):
        ex = Explorer(CFG, BODY, value_scorer=scorer)
        ex.reset("sofa")
        obs = sim.reset(7.0, 1.5, math.pi / 2)
        for _ in range(13):
            ex.observe(obs)
            a = ex.explore()
            obs = sim.step(a)
        target = next(t for t in ex.trace.frontier_targets if t is not None)
        assert (target[0] > 7.0) == east
        assert FacingEast.calls == 13
        assert ex.value_map.value.max() > 0.9


def test_loop_blacklist_redirects_exploration():
    boxes = two_rooms()
    sim = BoxSim(boxes)
    cfg = ExplorationConfig(depth_stride=2, loop_threshold=0.0, loop_count=3, blacklist_steps=1000)
    ex = Explorer(cfg, BODY)
    ex.reset("x")
    obs = sim.reset(1.0, 1.0, 0.3)
    checked = 0
    for _ in range(60):
        ex.observe(obs)
        before = len(ex.trace.blacklisted)
        a = ex.explore()
        if len(ex.trace.blacklisted) > before:
            bl = ex.trace.blacklisted[-1]
            new = ex.trace.frontier_targets[-1]
            # Right after the first blacklist the target lies in another 0.5 m cell (the other
            # frontiers are not blacklisted yet, so one of them wins).
            if new is not None and len(ex._frontier_xy) > 1 and len(ex.trace.blacklisted) == 1:
                assert (math.floor(new[0] / 0.5), math.floor(new[1] / 0.5)) != (
                    math.floor(bl[0] / 0.5),
                    math.floor(bl[1] / 0.5),
                )
                checked += 1
        obs = sim.step(a)
    assert checked == 1 and len(ex.trace.blacklisted) >= 2


def test_map_image_geometry():
    sim = BoxSim(two_rooms())
    ex = Explorer(CFG, BODY)
    ex.reset("x")
    obs = sim.reset(1.0, 1.0, 0.0)
    run(ex, sim, obs, steps=20)
    img, (x0, y0), res = ex.map_image()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert res == CFG.map_resolution
    col = int((ex.pose.x - x0) / res)
    row = int((ex.pose.y - y0) / res)
    assert tuple(img[row, col]) == (230, 0, 0)  # the agent
    assert (img == 0).all(axis=2).any()  # some obstacle pixels


def test_reset_clears_everything():
    sim = BoxSim(two_rooms())
    ex = Explorer(CFG, BODY)
    ex.reset("x")
    obs = sim.reset(1.0, 1.0, 0.0)
    run(ex, sim, obs, steps=30)
    ex.reset("y")
    assert ex.map is None and ex.trace.poses == [] and ex.category == "y"
    with pytest.raises(RuntimeError):
        ex.explore()


def test_collision_marks_the_cell_ahead_and_is_not_retried():
    sim = BoxSim(room_boxes(6.0, 5.0))
    ex = Explorer(CFG, BODY, rng=np.random.default_rng(0))
    ex.reset("x")
    obs = sim.reset(3.0, 2.5, 0.0)
    ex.observe(obs)
    assert ex._forward_clear(ex.pose, 0.0)
    # The same frame again, but reported as a blocked forward move.
    from dataclasses import replace

    ex.observe(replace(obs, collided=True), last_action=Action.MOVE_FORWARD)
    ahead = ex.map.world_to_cell(np.array([3.0 + BODY.agent_radius + CFG.map_resolution, 2.5]))
    assert ex.map.obstacle[ahead[0], ahead[1]]
    assert not ex._forward_clear(ex.pose, 0.0)
    assert ex._forward_clear(ex.pose, math.pi)  # backing off the other way is fine
    assert [ex.explore() for _ in range(CFG.recovery_turns)] and ex.trace.modes[-CFG.recovery_turns :] == [
        "recover"
    ] * CFG.recovery_turns


def test_approach_keeps_its_plan_for_candidates_with_many_points():
    # more points than approach() uses: the target's identity (and with it the plan and the stall
    # counter) must not change from one call to the next, so replanning follows replan_period
    sim = BoxSim(room_boxes(8.0, 5.0))
    cfg = ExplorationConfig(depth_stride=2, replan_period=4)
    ex = Explorer(cfg, BODY, rng=np.random.default_rng(0))
    ex.reset("x")
    obs = sim.reset(1.0, 2.5, 0.0)
    rng = np.random.default_rng(1)
    cloud = np.column_stack([6.0 + rng.uniform(0, 0.5, 2500), 2.2 + rng.uniform(0, 0.6, 2500)])
    plans = []
    original = ex._plan_approach

    def counting(pts):
        plans.append(len(pts))
        return original(pts)

    ex._plan_approach = counting
    for _ in range(12):
        ex.observe(obs)
        a = ex.approach(cloud)
        if a == Action.STOP:
            break
        obs = sim.step(a)
    assert 1 <= len(plans) <= 12 // cfg.replan_period + 2


def test_frontiers_read_late_are_those_of_the_observed_frame():
    from procompnav.navigation.frontiers import extract_frontiers

    sim = BoxSim(two_rooms(), width=64, height=64)
    obs = sim.reset(2.0, 2.5, 0.0)
    ex = Explorer(CFG, BODY, rng=np.random.default_rng(0))
    ex.reset("cabinet")
    for action in (Action.TURN_LEFT, Action.TURN_LEFT, Action.MOVE_FORWARD):
        ex.observe(obs)
        obs = sim.step(action)
    ex.observe(obs)
    r0, r1, c0, c1 = ex.map.crop(2)
    res = CFG.map_resolution
    want = extract_frontiers(
        ex.map.explored[r0:r1, c0:c1].copy(),
        ~ex.map.inflated[r0:r1, c0:c1],
        CFG.frontier_min_area / res**2,
        CFG.frontier_min_length / res,
    )
    # the map changes before anything reads the frontiers: they stay those of the last frame
    ex.map.add_obstacles(np.arange(r0, r1), np.full(r1 - r0, (c0 + c1) // 2))
    ex.map.explored[r0:r1, c0:c1] = True
    got = ex._frontiers
    assert got is not None and len(got) == len(want) > 0
    for a, b in ((got.waypoints, want.waypoints), (got.sizes, want.sizes), (got.labels, want.labels)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ex._frontier_xy, ex.map.cell_to_world(want.waypoints + np.array([r0, c0])))
