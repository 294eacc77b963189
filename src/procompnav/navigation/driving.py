"""Driving along a planned path: steering, the forward-step clearance check, swerving and collision marks."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from procompnav.core.embodiment import Embodiment
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.maps import GridMap
from procompnav.navigation.planner import action_towards, wrap_angle
from procompnav.sim.types import Action, AgentPose

__all__ = [
    "CollisionMemory",
    "Steering",
    "collision_cells",
    "forward_clear",
    "next_queued",
    "path_blocked",
    "remaining_path",
    "steer",
    "trim_path",
]

# Heading offsets (in turn steps) tried when the step ahead is blocked: nearest first, left first.
_SWERVE_TURNS = (1, -1, 2, -2, 3, -3)
# Points sampled along one forward step for the clearance check.
_FORWARD_SAMPLES = 5
# Bearings (rad) of the collision marks either side of the heading: a blocked corner is covered too.
_BUMP_ARC = (-0.35, 0.0, 0.35)


@dataclass(frozen=True)
class Steering:
    """One steering decision.

    Attributes:
        action: the action to take now.
        avoiding: True when swerving around a blocked step (mode "avoid"), False when following the path.
        queued: (action, mode) pairs to run next, before anything already queued.
    """

    action: Action
    avoiding: bool = False
    queued: tuple[tuple[Action, str], ...] = ()


def trim_path(path: np.ndarray | None, pose: AgentPose) -> np.ndarray | None:
    """The path (N, 2) in metres from its point nearest the agent on; unchanged if shorter than 2 points."""
    if path is None or len(path) < 2:
        return path
    d = np.hypot(path[:, 0] - pose.x, path[:, 1] - pose.y)
    return path[int(np.argmin(d)) :]


def path_blocked(grid: GridMap, path: np.ndarray | None) -> bool:
    """Whether a path (N, 2) in metres crosses an inflated obstacle cell of the map (True for no path)."""
    if path is None:
        return True
    cells = grid.world_to_cell(path)
    ok = grid.in_bounds(cells)
    return bool(grid.inflated[cells[ok, 0], cells[ok, 1]].any())


def remaining_path(path: np.ndarray, pose: AgentPose) -> float:
    """Length (m) of a path (N, 2) plus the distance from the agent to its first point."""
    seg = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
    return seg + math.hypot(path[0][0] - pose.x, path[0][1] - pose.y)


def collision_cells(grid: GridMap, body: Embodiment, pose: AgentPose) -> np.ndarray:
    """Cells (3, 2) (row, col) just ahead of a blocked forward move, on a short arc around the heading."""
    ahead = body.agent_radius + grid.resolution
    pts = [
        (pose.x + ahead * math.cos(pose.yaw + da), pose.y + ahead * math.sin(pose.yaw + da))
        for da in _BUMP_ARC
    ]
    return grid.world_to_cell(np.asarray(pts))


def forward_clear(
    grid: GridMap,
    config: ExplorationConfig,
    body: Embodiment,
    blocked_moves: Sequence[tuple[float, float, float]],
    pose: AgentPose,
    heading: float,
) -> bool:
    """Whether a forward step along ``heading`` (rad) keeps its clearance on the agent's own map.

    The step keeps ``agent_radius + clearance_margin`` from mapped obstacles, or at least the
    clearance the agent has now (so it can leave a tight spot). A forward move that already
    collided from (about) this pose and heading, one of ``blocked_moves`` (x, y, yaw), is never
    retried, even after its collision marks were cleared.
    """
    half = math.radians(body.turn_angle) / 2.0
    for bx, by, byaw in blocked_moves:
        if (
            math.hypot(bx - pose.x, by - pose.y) < 0.5 * body.forward_step
            and abs(wrap_angle(byaw - heading)) < half
        ):
            return False
    t = np.arange(1, _FORWARD_SAMPLES + 1) / float(_FORWARD_SAMPLES) * body.forward_step
    pts = np.stack([pose.x + t * math.cos(heading), pose.y + t * math.sin(heading)], axis=1)
    need = body.agent_radius + config.clearance_margin
    c0 = float(grid.clearance(np.array([[pose.x, pose.y]]))[0])
    return bool(np.all(grid.clearance(pts) >= min(need, c0) - 1e-3))


def next_queued(
    queue: list[tuple[Action, str]], config: ExplorationConfig, clear: Callable[[float], bool], yaw: float
) -> tuple[Action, str] | None:
    """Pop the next queued (action, mode) from ``queue`` (in place); a forward step that became blocked is dropped.

    Args:
        queue: pending (action, mode) pairs, next first.
        config: ``safe_forward`` turns the check on.
        clear: whether a forward step along a heading (rad) is clear (:func:`forward_clear`).
        yaw: the agent's heading (rad).
    """
    while queue:
        action, mode = queue.pop(0)
        if action == Action.MOVE_FORWARD and config.safe_forward and not clear(yaw):
            continue
        return action, mode
    return None


class CollisionMemory:
    """What blocked forward moves taught the agent: obstacle cells the camera missed, and moves not to retry."""

    def __init__(self) -> None:
        self.bumps: list[np.ndarray] = []  # cells (K, 2) marked by collisions (not seen by the camera)
        self.blocked_moves: list[tuple[float, float, float]] = []  # (x, y, yaw) of failed forwards

    def mark(self, grid: GridMap, body: Embodiment, pose: AgentPose) -> None:
        """A forward move from ``pose`` was blocked: mark the cells just ahead as obstacles."""
        cells = collision_cells(grid, body, pose)
        new = ~grid.obstacle[cells[:, 0], cells[:, 1]]
        self.bumps.append(cells[new])
        self.blocked_moves.append((pose.x, pose.y, pose.yaw))
        grid.add_obstacles(cells[:, 0], cells[:, 1])

    def forget(self, grid: GridMap) -> None:
        """Remove the collision marks from the map (they can wall the agent in); blocked moves stay."""
        bumps = np.concatenate(self.bumps)
        self.bumps = []
        grid.remove_obstacles(bumps[:, 0], bumps[:, 1])


def steer(
    pose: AgentPose,
    path: np.ndarray,
    config: ExplorationConfig,
    body: Embodiment,
    clear: Callable[[float], bool],
) -> Steering:
    """Follow ``path`` (N, 2) in metres; swerve to the free heading nearest the path if the step ahead is blocked.

    Args:
        pose: the agent's pose.
        path: the (trimmed) path to follow.
        config: look-ahead and ``safe_forward``.
        body: the turn angle.
        clear: whether a forward step along a heading (rad) is clear (:func:`forward_clear`).

    Returns:
        The path-following action, or, when a forward step is blocked, the first turn towards the
        best clear heading within three turns with the rest of the turns and one forward step
        queued (a plain turn towards the path when no heading is clear).
    """
    action = action_towards(pose, path, config.lookahead, body.turn_angle)
    if action != Action.MOVE_FORWARD or not config.safe_forward or clear(pose.yaw):
        return Steering(action)
    d = np.hypot(path[:, 0] - pose.x, path[:, 1] - pose.y)
    far = np.nonzero(d >= config.lookahead)[0]
    goal = path[far[0]] if far.size else path[-1]
    desired = math.atan2(goal[1] - pose.y, goal[0] - pose.x)
    turn = math.radians(body.turn_angle)
    best: tuple[float, int] | None = None
    for k in _SWERVE_TURNS:
        h = pose.yaw + k * turn
        if clear(h):
            cand = (abs(wrap_angle(h - desired)), k)
            best = cand if best is None or cand < best else best
    if best is None:
        side = Action.TURN_LEFT if wrap_angle(desired - pose.yaw) >= 0 else Action.TURN_RIGHT
        return Steering(side, avoiding=True)
    k = best[1]
    side = Action.TURN_LEFT if k > 0 else Action.TURN_RIGHT
    return Steering(
        side, avoiding=True, queued=((side, "avoid"),) * (abs(k) - 1) + ((Action.MOVE_FORWARD, "avoid"),)
    )
