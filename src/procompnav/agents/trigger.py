"""The early comparison trigger (``agent.trigger = "early"``; not in the paper).

The paper starts comparing once |C| >= N_min or at the trigger step (Sec. 5.1) and names the fixed
N_min as inefficient when a house holds few instances (Sec. 6). The early trigger keeps that rule
and adds three, read from the agent's own map and pool only (never ground truth):

* **in_pool**: the estimated probability that the target is among the counted candidates
  (:func:`p_in_pool`, a logistic model of :func:`in_pool_features` fit on development traces,
  ``agent.trigger``) has reached ``min_in_pool``. The agent then passes 1 − the estimate to the
  belief policy as P(target not in the pool). Off on TextNav episodes (no belief to pass it to).
* **saturated**: more exploring is unlikely to add an instance. At least
  ``saturated_min_candidates`` candidates (not rejected by ``pool.verification``), the counted
  pool has not grown for ``stale_steps`` steps, and either the frontiers left are short
  (``max_frontier_m`` in total) or the explored area hardly grew over the last ``gain_window``
  steps (``min_area_gain_m2``) while the frontiers are not long (``large_frontier_m``).
* **budget**: the steps left are only enough to compare and drive to the farthest candidate not
  rejected by ``pool.verification`` (``budget_margin_steps`` + ``detour_factor`` x straight-line
  distance / the embodiment's ``forward_step``), so the episode never runs out without having compared.

"Counted" candidates are the ones that count towards N_min: mature (``pool.maturity_steps``) and,
with ``pool.verification``, accepted. Rooms the agent has not entered would be a further signal,
but the agent's map has no rooms.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np

from procompnav.agents.config import EarlyTriggerConfig

__all__ = ["EarlyTrigger", "in_pool_features", "p_in_pool"]


def in_pool_features(counted: int, step: int, stale_steps: int) -> list[float]:
    """What the early trigger's estimate reads, in the order of ``IN_POOL_FEATURES``.

    Args:
        counted: candidates that count towards N_min now (at least 1 for a meaningful estimate).
        step: actions taken so far.
        stale_steps: steps since the counted pool last grew.

    Example:
        >>> in_pool_features(2, 150, 20)
        [1.0, 0.6931471805599453, 1.5, 0.2]
    """
    return [1.0, math.log(max(1, counted)), step / 100.0, stale_steps / 100.0]


def p_in_pool(weights: Sequence[float], features: Sequence[float]) -> float:
    """The logistic estimate σ(w · x) of P(target among the counted candidates).

    Example:
        >>> p_in_pool([0.0, 1.0], [1.0, 0.0])
        0.5
    """
    z = float(np.dot(np.asarray(weights, dtype=np.float64), np.asarray(features, dtype=np.float64)))
    return float(1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, z)))))


class EarlyTrigger:
    """Per-episode state of the early trigger; call :meth:`reason` once per pool-stage step.

    Args:
        config: ``agent.trigger`` (the early trigger's settings).
        forward_step: metres per ``move_forward`` (the simulator's embodiment).
        in_pool_rule: whether the in_pool rule and its estimate apply (off on TextNav episodes,
            which compare with their own verifier and have no belief to pass the estimate to).
    """

    def __init__(self, config: EarlyTriggerConfig, forward_step: float, in_pool_rule: bool = True) -> None:
        self.config = config
        self.forward_step = forward_step
        self.in_pool_rule = in_pool_rule
        self._best = 0
        self._grew_at = 0
        self._areas: deque[tuple[int, float]] = deque()
        # what the rules read at the last call (for the record's trigger notes)
        self.last: dict[str, float | int] = {}
        # whether the saturation rule held at the last call (whatever rule fired first)
        self.saturated = False
        # the estimate at the last call (0.0 without the in_pool rule)
        self.p_in_pool_now = 0.0

    def reason(
        self,
        step: int,
        max_steps: int,
        counted: int,
        explored_m2: float,
        frontier_m: float,
        agent_xy: tuple[float, float],
        candidate_xy: Sequence[tuple[float, float]],
    ) -> str | None:
        """Why to start comparing at this step: "budget", "in_pool", "saturated", or ``None`` (keep exploring).

        Args:
            step: actions taken so far.
            max_steps: the episode's step limit.
            counted: candidates that count towards N_min now.
            explored_m2: explored area of the agent's map (m²).
            frontier_m: total frontier length left (m).
            agent_xy: the agent's position (m).
            candidate_xy: positions of the candidates that may enter comparison (m).
        """
        cfg = self.config
        if counted > self._best:
            self._best, self._grew_at = counted, step
        self._areas.append((step, explored_m2))
        while len(self._areas) > 1 and self._areas[1][0] <= step - cfg.gain_window:
            self._areas.popleft()
        then, area_then = self._areas[0]  # the latest area at least gain_window steps ago
        gain = explored_m2 - area_then
        self.last = {
            "explored_m2": round(float(explored_m2), 2),
            "frontier_m": round(float(frontier_m), 2),
            "stale_steps": int(step - self._grew_at),
            "area_gain_m2": round(float(gain), 2),
            "candidates": len(candidate_xy),
        }
        stalled = step - then >= cfg.gain_window and gain <= cfg.min_area_gain_m2
        self.saturated = (
            len(candidate_xy) >= cfg.saturated_min_candidates
            and step - self._grew_at >= cfg.stale_steps
            and (frontier_m <= cfg.max_frontier_m or (stalled and frontier_m <= cfg.large_frontier_m))
        )
        fire_in_pool = False
        if self.in_pool_rule:
            self.p_in_pool_now = self.p_in_pool(step, counted)
            fire_in_pool = counted >= cfg.min_candidates and self.p_in_pool_now >= cfg.min_in_pool
            self.last["p_in_pool"] = round(self.p_in_pool_now, 4)
        if self.budget_low(step, max_steps, agent_xy, candidate_xy):
            return "budget"
        if fire_in_pool:
            return "in_pool"
        return "saturated" if self.saturated else None

    def p_in_pool(self, step: int, counted: int) -> float:
        """The estimate of P(target among the ``counted`` candidates) now.

        The steps since the counted pool last grew come from the calls to :meth:`reason` so far
        (call it every step). 0.0 without the in_pool rule or without a counted candidate.
        """
        if not self.in_pool_rule or counted < 1:
            return 0.0
        stale = step - self._grew_at if counted <= self._best else 0
        feats = in_pool_features(counted, step, stale)
        return p_in_pool(self.config.in_pool_weights, feats)

    def budget_low(
        self,
        step: int,
        max_steps: int,
        agent_xy: tuple[float, float],
        candidate_xy: Sequence[tuple[float, float]],
    ) -> bool:
        """Whether the steps left only just suffice to reach the farthest of ``candidate_xy``."""
        if not candidate_xy:
            return False
        cfg = self.config
        far = max(math.hypot(x - agent_xy[0], y - agent_xy[1]) for x, y in candidate_xy)
        need = cfg.budget_margin_steps + math.ceil(cfg.detour_factor * far / self.forward_step)
        return max_steps - step <= need
