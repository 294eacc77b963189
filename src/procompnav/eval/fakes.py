"""Test doubles for the evaluation harness: a tiny dataset and a deterministic episode function.

They live in the package (not in ``tests/``) so that spawned worker processes and Ray actors can
import them. They exercise the harness only; they say nothing about any agent's performance.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from procompnav.errors import DependencyNotInstalled
from procompnav.sim.types import Episode, Goal

__all__ = ["FakeDataset", "FakeSimulator", "failing_build_models", "fake_build_models", "fake_run_episode"]

SPLITS = ("val_seen", "val_seen_synonyms", "val_unseen")


class FakeSimulator:
    """Stands in for a simulator; counts the episodes it was used for."""

    def __init__(self) -> None:
        self.episodes_run = 0

    def close(self) -> None:
        """Nothing to release."""


@dataclass
class FakeDataset:
    """``n`` episodes spread over the CoIN splits; ids in ``fail_ids`` make the episode raise.

    Attributes:
        n: number of episodes.
        fail_ids: episode ids whose episode function raises ``RuntimeError``.
        sleep_s: seconds each episode takes (to kill a run mid-way in tests).
        max_steps: the step limit of every episode.
        name: the dataset name.
    """

    n: int = 6
    fail_ids: tuple[str, ...] = ()
    sleep_s: float = 0.0
    max_steps: int = 500
    name: str = "fake:coin"

    @property
    def episodes(self) -> list[Episode]:
        """The episodes, deterministic in ``n``."""
        out = []
        for i in range(self.n):
            goal = Goal(
                object_id=100 + i,
                position=(2.0 + i % 3, 1.0, 0.5),
                view_points=((1.5 + i % 3, 1.0), (2.0 + i % 3, 1.5)),
                distractors=((4.0, 3.0, 0.5),),
                distractor_ids=(200 + i,),
            )
            out.append(
                Episode(
                    episode_id=f"ep{i:03d}",
                    scene_id=f"scene{i % 2}",
                    object_category="cabinet",
                    goal=goal,
                    start_position=(0.5, 0.5),
                    start_yaw=0.0,
                    split=SPLITS[i % 3],
                    max_steps=self.max_steps,
                    info={"fail": f"ep{i:03d}" in self.fail_ids, "sleep_s": self.sleep_s},
                )
            )
        return out

    def make_simulator(self, config: Any = None) -> FakeSimulator:
        """A fresh fake simulator."""
        return FakeSimulator()


def fake_build_models(cfg: Any) -> dict[str, Any]:
    """No models are needed by :func:`fake_run_episode`."""
    return {}


def failing_build_models(cfg: Any) -> dict[str, Any]:
    """Fails as a missing optional package would (a worker that cannot be set up)."""
    raise DependencyNotInstalled(
        'fake model needs the optional package "nothing"; pip install "procompnav[x]"'
    )


def fake_run_episode(
    cfg: Any,
    episode: Episode,
    simulator: Any,
    models: Any,
    *,
    user: Any = None,
    seed: int = 0,
    progress: Any = None,
) -> dict[str, Any]:
    """A record whose content is a pure function of (episode, seed), shaped like ``EpisodeRecord``.

    Raises:
        RuntimeError: for episodes whose ``info["fail"]`` is set (to test error recording).
    """
    if episode.info.get("fail"):
        raise RuntimeError(f"injected failure in {episode.episode_id}")
    rng = np.random.default_rng(seed)
    simulator.episodes_run += 1
    if episode.info.get("sleep_s"):
        time.sleep(float(episode.info["sleep_s"]))  # type: ignore[arg-type]
    steps = int(rng.integers(20, episode.max_steps + 1))
    success = bool(rng.random() < 0.5)
    nq = int(rng.integers(0, 4))
    n_traj = 8
    ang = np.linspace(0.0, math.pi, n_traj)
    trajectory = [(0.5 + float(np.cos(a)), 0.5 + float(np.sin(a)), float(a)) for a in ang]
    candidates = [
        {"id": k, "position": [1.0 + k, 2.0, 0.5], "description": f"a cabinet {k}", "is_target": k == 0}
        for k in range(3)
    ]
    dialogue = [
        {
            "step": 10 * (q + 1),
            "question": f"Is the cabinet {q}?",
            "answer": "Yes",
            "tokens": 2,
            "kind": "yes_no",
            "value": True,
            "error": None,
        }
        for q in range(nq)
    ]
    if progress is not None:
        for line in dialogue:
            progress("dialogue", line)
    return {
        "episode_id": episode.episode_id,
        "scene_id": episode.scene_id,
        "agent": "fake",
        "split": episode.split,
        "object_category": episode.object_category,
        "success": success,
        "spl": float(rng.random()) if success else 0.0,
        "distance_to_goal": float(rng.random() * 5),
        "distractor_success": (not success) and bool(rng.random() < 0.3),
        "steps": steps,
        "nq": nq,
        "rl": 2 * nq,
        "dialogue": dialogue,
        "pool_size": 3,
        "rounds": [],
        "termination": "max_steps" if steps >= episode.max_steps else "target_found",
        "error": None,
        "timings": {"total": float(rng.random())},
        "trajectory": trajectory,
        "candidates": candidates,
        "selected_candidate": 0 if success else 1,
        "target_id": 0,
        "seed": seed,
        "extra": {},
    }
