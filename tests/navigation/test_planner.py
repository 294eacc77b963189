import math

import numpy as np

from procompnav.core.embodiment import Embodiment
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.maps import GridMap
from procompnav.navigation.planner import action_towards, approach_goal, plan_from
from procompnav.sim.types import Action, AgentPose

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives


def walled_map(gap=True):
    """A 6 m x 4 m explored area at 0.05 m with a wall at x = 3 m, optionally with a 1 m gap."""
    cfg = ExplorationConfig()
    m = GridMap(cfg, (3.0, 2.0), BODY.agent_radius)
    rr, cc = np.mgrid[0 : m.size, 0 : m.size]
    xy = m.cell_to_world(np.stack([rr, cc], axis=-1))
    inside = (xy[..., 0] > 0) & (xy[..., 0] < 6) & (xy[..., 1] > 0) & (xy[..., 1] < 4)
    m.explored[inside] = True
    m.bbox = (
        int(rr[inside].min()),
        int(rr[inside].max()) + 1,
        int(cc[inside].min()),
        int(cc[inside].max()) + 1,
    )
    border = inside & ~((xy[..., 0] > 0.05) & (xy[..., 0] < 5.95) & (xy[..., 1] > 0.05) & (xy[..., 1] < 3.95))
    wall = inside & (np.abs(xy[..., 0] - 3.0) < 0.05)
    if gap:
        wall &= ~((xy[..., 1] > 2.5) & (xy[..., 1] < 3.5))
    r, c = np.nonzero(border | wall)
    m.add_obstacles(r, c)
    return m


def test_path_goes_through_the_gap_and_stays_navigable():
    m = walled_map()
    plan = plan_from(m, (1.0, 1.0), downsample=2)
    path = plan.path_to(np.array([5.0, 1.0]))
    assert path is not None
    # Crosses the wall inside the gap.
    i = np.argmin(np.abs(path[:, 0] - 3.0))
    assert 2.5 < path[i, 1] < 3.5
    cells = m.world_to_cell(path)
    assert not m.inflated[cells[:, 0], cells[:, 1]].any()
    d = plan.distances(np.array([[5.0, 1.0]]))[0]
    length = np.hypot(*np.diff(path, axis=0).T).sum()
    assert abs(d - length) < 0.2
    # Lower bound: via the gap's edge at (3, 2.5 + clearance); upper bound: not absurdly long.
    lb = math.hypot(2.0, 1.5 + 0.2) * 2
    assert lb - 0.1 < d < lb + 1.0


def test_enclosed_goal_is_unreachable_without_the_gap():
    m = walled_map(gap=False)
    plan = plan_from(m, (1.0, 1.0), downsample=2)
    assert np.isinf(plan.distances(np.array([[5.0, 1.0]]))[0])
    assert plan.path_to(np.array([5.0, 1.0])) is None


def test_unknown_cells_optimistic_or_not():
    cfg = ExplorationConfig()
    m = GridMap(cfg, (0.0, 0.0), BODY.agent_radius)
    m.mark_explored_disk((0.0, 0.0), 0.5)
    m.mark_explored_disk((3.0, 0.0), 0.5)
    opt = plan_from(m, (0.0, 0.0), unknown_traversable=True)
    pes = plan_from(m, (0.0, 0.0), unknown_traversable=False)
    assert np.isfinite(opt.distances(np.array([[3.0, 0.0]]))[0])
    assert np.isinf(pes.distances(np.array([[3.0, 0.0]]))[0])


def test_clearance_keeps_paths_off_walls():
    m = walled_map()
    plain = plan_from(m, (1.0, 3.0), downsample=2).path_to(np.array([5.0, 3.0]))
    kept = plan_from(m, (1.0, 3.0), downsample=2, clearance=0.2, clearance_penalty=2.0).path_to(
        np.array([5.0, 3.0])
    )
    i, j = np.argmin(np.abs(plain[:, 0] - 3.0)), np.argmin(np.abs(kept[:, 0] - 3.0))
    # Through the middle of the 1 m gap, at least as well centred as the plain shortest path.
    assert abs(kept[j, 1] - 3.0) <= abs(plain[i, 1] - 3.0) + 1e-9
    assert abs(kept[j, 1] - 3.0) < 0.2


def test_blocked_start_snaps_to_a_free_block():
    m = walled_map()
    plan = plan_from(m, (3.0, 1.0), downsample=2)  # inside the wall's inflation
    assert plan.start is not None
    assert np.isfinite(plan.distances(np.array([[1.0, 1.0]]))[0])


def test_action_towards_turns_then_moves():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert action_towards(AgentPose(0, 0, 0.0), path, 0.5, 30) == Action.MOVE_FORWARD
    assert action_towards(AgentPose(0, 0, math.radians(14)), path, 0.5, 30) == Action.MOVE_FORWARD
    assert action_towards(AgentPose(0, 0, math.radians(20)), path, 0.5, 30) == Action.TURN_RIGHT
    assert action_towards(AgentPose(0, 0, math.radians(-90)), path, 0.5, 30) == Action.TURN_LEFT
    assert action_towards(AgentPose(0, 0, math.radians(179)), path, 0.5, 30) in (
        Action.TURN_LEFT,
        Action.TURN_RIGHT,
    )


def test_approach_goal_paper_vs_reference():
    m = walled_map()
    plan = plan_from(m, (1.0, 1.0), downsample=2)
    obj = np.array([[4.5, 0.6], [5.5, 0.6], [4.5, 1.4], [5.5, 1.4]])  # a table beyond the wall
    paper = approach_goal(plan, obj, ExplorationConfig())
    ref = approach_goal(plan, obj, ExplorationConfig(approach="reference"))
    d_paper = np.hypot(*(obj - paper).T).min()
    assert d_paper <= 0.8 - 0.1 + 1e-9
    # The shortest-path choice is on the near side of the object (towards the gap at y 2.5-3.5).
    assert paper[1] > 1.4
    # The reference goal is the reachable block closest to the centroid (5.0, 1.0).
    assert np.hypot(*(ref - np.array([5.0, 1.0]))) < 0.1
    assert approach_goal(plan_from(walled_map(gap=False), (1.0, 1.0)), obj, ExplorationConfig()) is not None
