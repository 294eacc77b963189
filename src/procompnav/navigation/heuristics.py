"""The paper's two exploration heuristics: loop detection with frontier escape, and line-of-sight rotation (App. E)."""

from __future__ import annotations

import math

import numpy as np

from procompnav.navigation.config import ExplorationConfig

__all__ = ["FrontierBlacklist", "LoopDetector", "RotationTrigger", "openness"]


class LoopDetector:
    """EMA trajectory centre and spread, and the loopness score (paper App. E.1).

    ``c_t = α p_t + (1-α) c_{t-1}``, ``s_t = α ||p_t - c_t||² + (1-α) s_{t-1}``,
    ``loop_t = exp(-||p_t - c_t||² / (s_t + ε))``. The state starts at ``c_0 = p_0``, ``s_0 = 0``.
    The explorer calls :meth:`update` only on steps after a ``move_forward`` (authors' code §3.6), so
    turning in place (rotations) does not shrink the spread.

    The counter implements "loop ≥ threshold for ``loop_count`` consecutive steps while moving toward
    a frontier": :meth:`count_step` is called on every frontier-following step and returns True
    when the target's cell must be blacklisted. With ``loop_count_rule="reference"`` a step also
    counts only if the target's cell is unchanged and loop did not decrease, and after a blacklist
    no new one is raised until loop drops below the threshold (authors' code §3.7).
    """

    def __init__(self, config: ExplorationConfig) -> None:
        self.config = config
        self.center: np.ndarray | None = None
        self.spread = 0.0
        self.loop = 0.0
        self._count = 0
        self._last_cell: tuple[int, int] | None = None
        self._last_loop = -math.inf
        self._locked = False

    def reset(self, p0: np.ndarray | None = None) -> None:
        self.center = None if p0 is None else np.asarray(p0, dtype=np.float64).copy()
        self.spread = 0.0
        self.loop = 0.0
        self._count = 0
        self._last_cell = None
        self._last_loop = -math.inf
        self._locked = False

    def update(self, p: np.ndarray) -> float:
        """Fold position ``p`` (2,) into the EMA and return ``loop_t``."""
        a = self.config.loop_alpha
        p = np.asarray(p, dtype=np.float64)
        if self.center is None:
            self.center = p.copy()
        self.center = a * p + (1.0 - a) * self.center
        d2 = float(np.sum((p - self.center) ** 2))
        self.spread = a * d2 + (1.0 - a) * self.spread
        self.loop = math.exp(-d2 / (self.spread + self.config.loop_epsilon))
        return self.loop

    def count_step(self, target_cell: tuple[int, int] | None) -> bool:
        """Count one frontier-following step; True when the target's cell should be blacklisted."""
        cfg = self.config
        if self.loop < cfg.loop_threshold:
            self._count = 0
            self._locked = False
            self._last_cell, self._last_loop = target_cell, self.loop
            return False
        if cfg.loop_count_rule == "reference":
            if self._locked:
                return False
            if target_cell == self._last_cell and self.loop >= self._last_loop:
                self._count += 1
            else:
                self._count = 1
        else:
            self._count += 1
        self._last_cell, self._last_loop = target_cell, self.loop
        if self._count >= cfg.loop_count:
            self._count = 0
            self._locked = cfg.loop_count_rule == "reference"
            return True
        return False


class FrontierBlacklist:
    """Grid cells (``loop_cell`` metres) whose frontiers get a large negative score.

    Temporary by default (``blacklist_steps``; paper App. E.1 "temporarily"); permanent for the
    episode with ``blacklist_permanent`` (authors' code §3.7).
    """

    def __init__(self, config: ExplorationConfig) -> None:
        self.config = config
        self._until: dict[tuple[int, int], float] = {}

    def reset(self) -> None:
        self._until.clear()

    def cell_of(self, xy: np.ndarray) -> tuple[int, int]:
        """The blacklist cell of a world point (2,)."""
        c = self.config.loop_cell
        return (int(math.floor(float(xy[0]) / c)), int(math.floor(float(xy[1]) / c)))

    def add(self, xy: np.ndarray, step: int, duration: int | None = None) -> None:
        """Blacklist the cell of ``xy`` from ``step`` on."""
        dur = self.config.blacklist_steps if duration is None else duration
        until = math.inf if self.config.blacklist_permanent else step + dur
        cell = self.cell_of(xy)
        self._until[cell] = max(self._until.get(cell, -math.inf), until)

    def mask(self, xy: np.ndarray, step: int) -> np.ndarray:
        """(K,) bool: which of the world points (K, 2) lie in a currently blacklisted cell."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.array([self._until.get(self.cell_of(p), -math.inf) > step for p in xy], dtype=bool)


def openness(
    occupied: np.ndarray,
    agent_cell: tuple[int, int],
    resolution: float,
    bins: int = 360,
    max_range: float = 0.0,
) -> float:
    """Fraction of angular bins whose line of sight is free on the occupancy grid (paper App. E.2).

    Every occupied cell ``(r, c)`` gets the angle ``atan2(y_i - y_0, x_i - x_0)`` of its centre
    from the agent's cell centre (rows are y, columns x); a bin is occluded if any occupied cell
    within ``max_range`` metres falls in it (0 = no range limit, the authors' code §3.8).
    ``openness = 1 - |occluded bins| / bins``.

    Args:
        occupied: (H, W) bool occupancy grid.
        agent_cell: (row, col) of the agent.
        resolution: metres per cell.
        bins: number of uniformly spaced bins over 360°.
        max_range: range limit in metres (0 = unlimited).
    """
    r0, c0 = agent_cell
    if max_range > 0:
        k = int(math.ceil(max_range / resolution))
        ra, rb = max(r0 - k, 0), min(r0 + k + 1, occupied.shape[0])
        ca, cb = max(c0 - k, 0), min(c0 + k + 1, occupied.shape[1])
        window = occupied[ra:rb, ca:cb]
        # = np.nonzero(window), which is several times slower for 2-D arrays
        rr, cc = np.divmod(np.flatnonzero(window), max(window.shape[1], 1))
        rr, cc = rr + ra, cc + ca
    else:
        rr, cc = np.divmod(np.flatnonzero(occupied), max(occupied.shape[1], 1))
    dy = (rr - r0).astype(np.float64)
    dx = (cc - c0).astype(np.float64)
    keep = (dx != 0) | (dy != 0)
    if max_range > 0:
        keep &= (dx**2 + dy**2) * resolution**2 <= max_range**2
    theta = np.arctan2(dy[keep], dx[keep])
    idx = np.floor((theta + math.pi) / (2.0 * math.pi) * bins).astype(np.int64) % bins
    occluded = np.unique(idx).size
    return 1.0 - occluded / bins


class RotationTrigger:
    """When to spin 360° in place (paper App. E.2; authors' code §3.8).

    Trigger if openness ≥ ``rotation_openness`` (``>`` with ``rotation_strict``) and the agent is at
    least ``rotation_radius`` from the previous rotation point (``rotation_radius_rule="any"``:
    from every previous one). The episode start counts as a rotation point.
    """

    def __init__(self, config: ExplorationConfig) -> None:
        self.config = config
        self.points: list[tuple[float, float]] = []

    def reset(self, start_xy: tuple[float, float] | None = None) -> None:
        self.points = [] if start_xy is None else [(float(start_xy[0]), float(start_xy[1]))]

    def far_enough(self, xy: tuple[float, float]) -> bool:
        """Whether ``xy`` is at least ``rotation_radius`` from the previous rotation point(s)."""
        if not self.points:
            return True
        pts = self.points if self.config.rotation_radius_rule == "any" else self.points[-1:]
        return all(math.hypot(xy[0] - p[0], xy[1] - p[1]) >= self.config.rotation_radius for p in pts)

    def should_rotate(self, xy: tuple[float, float], open_fraction: float) -> bool:
        """Decide, and record ``xy`` as a rotation point when True."""
        cfg = self.config
        ok = (
            open_fraction > cfg.rotation_openness
            if cfg.rotation_strict
            else open_fraction >= cfg.rotation_openness
        )
        if ok and self.far_enough(xy):
            self.points.append((float(xy[0]), float(xy[1])))
            return True
        return False
