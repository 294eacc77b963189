"""Approach to a chosen candidate: its goal points, the stop distance and the stall rule (App. E, authors' code §3.10)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from procompnav.navigation.config import ExplorationConfig
from procompnav.sim.types import AgentPose

__all__ = ["APPROACH_POINTS", "ApproachTarget", "StallRule", "approach_target"]

# At most this many of a candidate's points enter the nearest-point distances.
APPROACH_POINTS = 2000


@dataclass(frozen=True)
class ApproachTarget:
    """A candidate as the approach sees it.

    Attributes:
        points: (M, 2) world x, y in metres, M <= APPROACH_POINTS (an even subsample of the input).
        key: the candidate's identity (centroid of all its points and their count), stable from one
            call to the next so that the plan and the stall counter survive.
        distance: metres from the agent to the nearest point ("paper" mode) or the centroid ("reference").
        radius: the stop radius (m) ``distance`` is compared with.
    """

    points: np.ndarray
    key: tuple[float, ...]
    distance: float
    radius: float


def approach_target(target_points: np.ndarray, pose: AgentPose, config: ExplorationConfig) -> ApproachTarget:
    """The approach's view of a candidate given by its world points (N, 3) or (N, 2).

    ``approach="paper"``: distance to the nearest point; ``"reference"``: distance to the points'
    centroid (authors' code §3.10); either against the approach's ``stop_radius``.

    Raises:
        ValueError: if ``target_points`` is not (N, 3) or (N, 2) with N > 0.
    """
    pts = np.asarray(target_points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[0] == 0 or pts.shape[1] not in (2, 3):
        raise ValueError(f"target_points must have shape (N, 3) or (N, 2) with N > 0, got {pts.shape}")
    pts = pts[:, :2]
    # the target's identity comes from all its points, so that the stall counter and the plan
    # survive from one call to the next (a fresh random sample changed the key every step)
    key = (float(pts[:, 0].mean()), float(pts[:, 1].mean()), float(pts.shape[0]))
    if pts.shape[0] > APPROACH_POINTS:  # enough for nearest-point distances; deterministic
        pts = pts[np.linspace(0, pts.shape[0] - 1, APPROACH_POINTS).astype(np.int64)]
    if config.approach.name == "reference":
        centre = pts.mean(axis=0)
        dist = math.hypot(centre[0] - pose.x, centre[1] - pose.y)
    else:
        dist = float(np.min(np.hypot(pts[:, 0] - pose.x, pts[:, 1] - pose.y)))
    return ApproachTarget(pts, key, dist, config.approach.stop_radius)


class StallRule:
    """STOP once progress has not improved by more than ``stall_epsilon`` for ``stall_steps`` calls (authors' code §3.10)."""

    def __init__(self) -> None:
        self.key: tuple[float, ...] | None = None
        self.best = math.inf
        self.stall = 0

    def retarget(self, key: tuple[float, ...]) -> bool:
        """Start afresh if ``key`` names another candidate; True if it did."""
        if key == self.key:
            return False
        self.key, self.best, self.stall = key, math.inf, 0
        return True

    def restart(self) -> None:
        """Judge progress afresh (e.g. after a detour made the path longer)."""
        self.best = math.inf

    def stalled(self, progress: float, config: ExplorationConfig) -> bool:
        """Record this call's ``progress`` (m still to go); True once the agent has stalled."""
        if progress < self.best - config.stall_epsilon:
            self.best, self.stall = progress, 0
            return False
        self.stall += 1
        return self.stall >= config.stall_steps
