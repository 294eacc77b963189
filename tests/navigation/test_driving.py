"""Driving along a path on a hand-made map: clearance check, swerving, queued steps, collision marks."""

import math

import numpy as np

from procompnav.core.embodiment import Embodiment
from procompnav.navigation import driving
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.maps import GridMap
from procompnav.sim.types import Action, AgentPose

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives

CFG = ExplorationConfig(map_extent=10.0)


def wall_map(x0=1.0, y_range=(-1.0, 1.0)):
    """A map centred on the origin with a wall of obstacle cells along x = ``x0``."""
    m = GridMap(CFG, (0.0, 0.0), BODY.agent_radius)
    ys = np.arange(y_range[0], y_range[1], CFG.map_resolution / 2)
    cells = m.world_to_cell(np.stack([np.full_like(ys, x0), ys], axis=1))
    m.add_obstacles(cells[:, 0], cells[:, 1])
    return m


def test_forward_clear_keeps_the_clearance_and_never_retries_a_blocked_move():
    m = wall_map(x0=0.4)  # a 0.25 m step east ends 0.15 m from the wall: less than the radius
    pose = AgentPose(0.0, 0.0, 0.0)
    assert not driving.forward_clear(m, CFG, BODY, [], pose, 0.0)
    assert driving.forward_clear(m, CFG, BODY, [], pose, math.pi)
    # a failed forward from about here and this heading blocks it, whatever the map says
    blocked = [(0.05, 0.0, math.pi + 0.1)]
    assert not driving.forward_clear(m, CFG, BODY, blocked, pose, math.pi)
    assert driving.forward_clear(m, CFG, BODY, blocked, pose, math.pi / 2)  # another heading is fine
    assert driving.forward_clear(m, CFG, BODY, blocked, AgentPose(-1.0, 0.0, 0.0), math.pi)  # elsewhere too


def test_forward_clear_lets_the_agent_leave_a_tight_spot():
    m = wall_map(x0=0.15)  # closer than agent_radius already
    pose = AgentPose(0.0, 0.0, math.pi)
    assert driving.forward_clear(m, CFG, BODY, [], pose, math.pi)  # away from the wall: clearance grows
    assert not driving.forward_clear(m, CFG, BODY, [], pose, 0.0)


def test_steer_follows_the_path_when_the_step_is_clear():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    s = driving.steer(AgentPose(0.0, 0.0, 0.0), path, CFG, BODY, lambda h: True)
    assert s == driving.Steering(Action.MOVE_FORWARD)
    s = driving.steer(AgentPose(0.0, 0.0, math.pi / 2), path, CFG, BODY, lambda h: True)
    assert s.action == Action.TURN_RIGHT and not s.avoiding and s.queued == ()


def test_steer_swerves_to_the_clear_heading_nearest_the_path():
    path = np.array([[0.0, 0.0], [2.0, 0.0]])
    turn = math.radians(BODY.turn_angle)

    def clear(h):  # only two turns to the right is free
        return abs(h - (-2 * turn)) < 1e-9

    s = driving.steer(AgentPose(0.0, 0.0, 0.0), path, CFG, BODY, clear)
    assert s.avoiding and s.action == Action.TURN_RIGHT
    assert s.queued == ((Action.TURN_RIGHT, "avoid"), (Action.MOVE_FORWARD, "avoid"))
    # nothing clear: turn towards the path side, nothing queued
    path_left = np.array([[0.0, 0.0], [1.0, 0.1], [2.0, 0.2]])
    s = driving.steer(AgentPose(0.0, 0.0, 0.0), path_left, CFG, BODY, lambda h: False)
    assert s == driving.Steering(Action.TURN_LEFT, avoiding=True)


def test_steer_does_not_check_the_step_without_safe_forward():
    cfg = ExplorationConfig(safe_forward=False)
    path = np.array([[0.0, 0.0], [2.0, 0.0]])
    assert (
        driving.steer(AgentPose(0.0, 0.0, 0.0), path, cfg, BODY, lambda h: False).action
        == Action.MOVE_FORWARD
    )


def test_next_queued_drops_blocked_forward_steps_in_place():
    queue = [(Action.MOVE_FORWARD, "avoid"), (Action.TURN_LEFT, "recover"), (Action.MOVE_FORWARD, "avoid")]
    assert driving.next_queued(queue, CFG, lambda h: False, 0.0) == (Action.TURN_LEFT, "recover")
    assert queue == [(Action.MOVE_FORWARD, "avoid")]
    assert driving.next_queued(queue, CFG, lambda h: False, 0.0) is None and queue == []
    queue = [(Action.MOVE_FORWARD, "avoid")]
    assert driving.next_queued(queue, CFG, lambda h: True, 0.0) == (Action.MOVE_FORWARD, "avoid")


def test_trim_and_remaining_path():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    pose = AgentPose(1.1, 0.2, 0.0)
    trimmed = driving.trim_path(path, pose)
    np.testing.assert_array_equal(trimmed, path[1:])
    assert math.isclose(driving.remaining_path(trimmed, pose), 2.0 + math.hypot(0.1, 0.2))
    assert driving.trim_path(None, pose) is None
    one = path[:1]
    assert driving.trim_path(one, pose) is one


def test_path_blocked_by_inflated_cells():
    m = wall_map(x0=1.0)
    t = np.linspace(0.0, 2.0, 41)  # the planner's paths have a point per cell or so
    assert driving.path_blocked(m, np.stack([t, np.zeros_like(t)], axis=1))
    assert driving.path_blocked(m, np.array([[0.0, 0.0], [0.9, 0.0]]))  # within the inflation
    assert not driving.path_blocked(m, np.stack([np.zeros_like(t), t], axis=1))
    assert driving.path_blocked(m, None)


def test_collision_memory_marks_cells_ahead_and_forgets_only_its_own():
    m = wall_map(x0=-1.0)
    before = m.obstacle.copy()
    mem = driving.CollisionMemory()
    pose = AgentPose(0.0, 0.0, 0.0)
    mem.mark(m, BODY, pose)
    cells = driving.collision_cells(m, BODY, pose)
    assert cells.shape == (3, 2) and m.obstacle[cells[:, 0], cells[:, 1]].all()
    ahead = m.world_to_cell(np.array([BODY.agent_radius + CFG.map_resolution, 0.0]))
    assert m.obstacle[ahead[0], ahead[1]]
    assert mem.blocked_moves == [(0.0, 0.0, 0.0)]
    mem.forget(m)
    np.testing.assert_array_equal(m.obstacle, before)  # the camera's wall stays
    assert mem.bumps == [] and mem.blocked_moves == [(0.0, 0.0, 0.0)]
