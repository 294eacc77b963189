"""A new agent: build a pool, then go to the nearest candidate without asking anything.

Run it with ``procompnav eval --agent examples.plugins.agent:NearestCandidateAgent ...``. The
class is imported in each worker process and built as ``NearestCandidateAgent(cfg)``; the shared
step loop (observe, detect, grow the pool) is :class:`procompnav.agents.base.Agent`'s, the
strategy is :meth:`decide`, called once per step until the agent commits to a candidate.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from procompnav.agents.base import Agent, EpisodeState
from procompnav.sim.types import Action


class NearestCandidateAgent(Agent):
    """Explores until ``agent.n_min`` candidates (or ``agent.trigger_step``), then takes the nearest."""

    name = "nearest-candidate"

    def decide(self, state: EpisodeState, changed: Sequence[int]) -> Action:
        ready = len(state.pool) >= self.n_min(state) or state.step >= self.trigger_step(state)
        if len(state.pool) and (ready or self.exhausted(state)):
            here = state.obs.pose.xy
            nearest = min(
                state.pool.ids,
                key=lambda cid: float(
                    np.min(np.linalg.norm(state.pool.get(cid).points[:, :2] - here, axis=1))
                ),
            )
            return self.go_to(state, nearest, "nearest_candidate")
        if self.exhausted(state):
            return self.stop(state, "stopped_no_candidates")
        return self.explore(state)
