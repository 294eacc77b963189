"""Exploration traces for studying comparison triggers (development tool; not used by any agent).

Runs ProCompNav episodes with the comparison stage switched off (N_min and the trigger step out of
reach) and writes, per step, what a trigger rule may read from the agent's own map and pool
(explored area, frontier length, counted candidates with and without ``pool.verification``,
distance to the farthest candidate) next to the ground truth a rule must not read (whether the
target is in the pool, instances seen, house floor area, rooms entered). A trigger rule can then
be fit or replayed offline on the traces (``scripts/fit_in_pool.py`` fits the early trigger's
estimate): the exploration before the first trigger does not depend on the trigger.

Example:
    PYTHONPATH=src python scripts/trigger_traces.py --dataset 'prochouse:val_seen?n=60&seed=7' \
        --episodes 60 --out /tmp/traces_clean [--preset realistic_detector]
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from procompnav.agents.episode import run_episode
from procompnav.config import load_config
from procompnav.eval.runner import evaluate


class TraceObserver:
    """Collects one row per step (read-only on the state)."""

    def __init__(self) -> None:
        self.rows: list[list[Any]] = []
        self.rooms_entered: set[int] = set()
        self.house_m2 = 0.0
        self.rooms = 0

    def on_step(self, state: Any, action: Any, detections: Any) -> None:
        scene = getattr(state.simulator, "scene_graph", None)
        pose = state.obs.pose
        if scene is not None:
            if not self.house_m2:
                self.house_m2 = sum(
                    (r.bounds[2] - r.bounds[0]) * (r.bounds[3] - r.bounds[1]) for r in scene.rooms
                )
                self.rooms = len(scene.rooms)
            for r in scene.rooms:
                if r.bounds[0] <= pose.x <= r.bounds[2] and r.bounds[1] <= pose.y <= r.bounds[3]:
                    self.rooms_entered.add(r.id)
        cover = state.explorer.coverage()
        pool = state.pool
        target = int(state.episode.goal.object_id)
        mature = list(pool.mature_ids(state.step))
        vet = state.vetting
        accepted = mature if vet is None else vet.accepted(mature)
        alive = pool.ids if vet is None else vet.not_rejected(pool.ids)

        def inst(ids: list[int]) -> list[int]:
            return [int(getattr(pool.get(i), "instance_id", 0) or 0) for i in ids]

        def far(ids: list[int]) -> float:
            d = [math.hypot(pool.get(i).centroid[0] - pose.x, pool.get(i).centroid[1] - pose.y) for i in ids]
            return round(max(d), 2) if d else 0.0

        seen = state.on_observation
        self.rows.append(
            [
                state.step,
                round(cover.explored_m2, 2),
                round(cover.frontier_m, 2),
                int(cover.frontiers),
                len(pool.ids),
                inst(list(pool.ids)),
                inst(mature),
                inst(accepted),
                inst(list(alive)),
                far(list(pool.ids)),
                far(list(alive)),
                0 if seen is None else seen.seen_by(None),
                int(target in (seen.first_step if seen is not None else {})),
                len(self.rooms_entered),
                int(state.exhausted_count),
            ]
        )
        del action, detections, target


COLUMNS = [
    "step",
    "explored_m2",
    "frontier_m",
    "frontiers",
    "pool",
    "pool_inst",
    "mature_inst",
    "accepted_inst",
    "alive_inst",
    "far_all_m",
    "far_alive_m",
    "seen",
    "target_seen",
    "rooms_entered",
    "exhausted_count",
]


def traced_episode(cfg: Any, episode: Any, simulator: Any, models: Any, **kwargs: Any) -> Any:
    """``run_episode`` with a :class:`TraceObserver`; the trace goes to ``record.extra['trace']``."""
    obs = TraceObserver()
    kwargs.pop("observer", None)
    record = run_episode(cfg, episode, simulator, models, observer=obs, **kwargs)
    record.extra["trace"] = {"columns": COLUMNS, "rows": obs.rows}
    record.extra["house_m2"] = round(obs.house_m2, 2)
    record.extra["rooms"] = obs.rooms
    return record


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--preset", default=None)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    overrides = [
        "agent.n_min=100",
        "agent.trigger_step=100000",
        "agent.trigger_on_exhausted=false",
        "pool.verification=verified",
    ]
    cfg = load_config(a.preset, overrides)
    evaluate(
        cfg,
        a.dataset,
        "procompnav",
        a.out,
        episodes=a.episodes,
        workers=1,
        seed=0,
        episode_fn=traced_episode,
        progress=False,
    )


if __name__ == "__main__":
    main()
