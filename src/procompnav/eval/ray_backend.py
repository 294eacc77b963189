"""Run evaluation episodes on Ray actors (a local instance or a cluster); the driver writes records.

Each actor is one worker process: it builds the models and a simulator once (on its first
episode) and runs episodes sent to it. Records come back to the driver, which appends them to
``episodes.jsonl`` exactly as the local back-end does, so resume semantics are the same.

Multi-node: start a head with ``ray start --head``, join machines with
``ray start --address=HEAD:6379``, then evaluate with ``--backend ray --ray-address HEAD:6379``
(or ``auto`` on a cluster node). ``procompnav`` must be installed on every node.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from typing import Any

from procompnav.errors import EvaluationError, require_package
from procompnav.eval.worker import WORKER_ENV, WorkerSpec

__all__ = ["run_ray"]

logger = logging.getLogger(__name__)


class _EpisodeWorker:
    """Actor body: one worker's state (models, simulator) lives for the actor's lifetime."""

    def __init__(self, spec: WorkerSpec) -> None:
        from procompnav.eval.worker import init_worker

        init_worker(spec)

    def run(self, episode: Any, seed: int) -> dict[str, Any]:
        from procompnav.eval.worker import run_task

        return run_task(episode, seed)


def run_ray(
    spec: WorkerSpec,
    tasks: list[tuple[Any, int]],
    workers: int,
    address: str | None = None,
    gpus_per_worker: float = 0.0,
) -> Iterator[dict[str, Any]]:
    """Yield one record per task, in completion order, from ``workers`` Ray actors.

    Args:
        spec: what every worker builds its state from.
        tasks: (episode, per-episode seed) pairs.
        workers: number of actors.
        address: Ray cluster address; ``None`` starts (or reuses) a local instance.
        gpus_per_worker: GPUs each actor reserves (fractions allowed).

    Raises:
        DependencyNotInstalled: Ray is missing (``pip install "procompnav[ray]"``).
        EvaluationError: an actor died; finished episodes are already written.
    """
    ray = require_package("ray", "ray", "the Ray evaluation back-end")
    started_here = False
    if not ray.is_initialized():  # type: ignore[attr-defined]
        kwargs: dict[str, Any] = {"runtime_env": {"env_vars": dict(WORKER_ENV)}, "log_to_driver": False}
        if address:
            kwargs["address"] = address
        else:
            kwargs["include_dashboard"] = False
        ray.init(**kwargs)  # type: ignore[attr-defined]
        started_here = True
    try:
        actor_cls = ray.remote(num_cpus=1, num_gpus=gpus_per_worker)(_EpisodeWorker)  # type: ignore[attr-defined]
        n = max(1, min(workers, len(tasks)))
        opts = {"runtime_env": {"env_vars": dict(WORKER_ENV)}}
        actors = [actor_cls.options(**opts).remote(spec) for _ in range(n)]
        queue = list(tasks)
        pending: dict[Any, Any] = {}
        for actor in actors:
            if queue:
                ep, seed = queue.pop(0)
                pending[actor.run.remote(ep, seed)] = actor
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)  # type: ignore[attr-defined]
            ref = ready[0]
            actor = pending.pop(ref)
            try:
                record = ray.get(ref)  # type: ignore[attr-defined]
            except Exception as exc:  # an actor crash; run_task itself never raises
                raise EvaluationError(
                    f"a Ray worker died ({type(exc).__name__}); finished episodes are saved; re-run to resume"
                ) from exc
            if queue:
                ep, seed = queue.pop(0)
                pending[actor.run.remote(ep, seed)] = actor
            yield record
        for actor in actors:
            ray.kill(actor)  # type: ignore[attr-defined]
    finally:
        if started_here:
            ray.shutdown()  # type: ignore[attr-defined]
