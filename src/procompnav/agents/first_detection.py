"""Object navigation without disambiguation: stop at the first instance of the category (VLFM-like)."""

from __future__ import annotations

from collections.abc import Sequence

from procompnav.agents.base import Agent, EpisodeState
from procompnav.sim.types import Action

__all__ = ["FirstDetectionAgent"]


class FirstDetectionAgent(Agent):
    """Explores until the pool holds a candidate, then goes to it and stops; asks nothing.

    This is the "VLFM" row of paper Table 2: an object-navigation policy that reaches *any*
    instance of the category (paper App. E), on the same exploration and pool machinery.
    """

    name = "first-detection"

    def decide(self, state: EpisodeState, changed: Sequence[int]) -> Action:
        if len(state.pool):
            return self.go_to(state, min(state.pool.ids), "first_detection")
        if self.exhausted(state):
            return self.stop(state, "stopped_no_candidates")
        return self.explore(state)
