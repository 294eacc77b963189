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
import socket
from collections.abc import Iterator
from typing import Any

from procompnav.errors import EvaluationError, WorkerSetupFailed, require_package
from procompnav.eval.worker import WORKER_ENV, WorkerSpec

__all__ = ["actors_that_fit", "check_reachable", "run_ray"]

logger = logging.getLogger(__name__)


class _EpisodeWorker:
    """Actor body: one worker's state (models, simulator) lives for the actor's lifetime."""

    def __init__(self, spec: WorkerSpec) -> None:
        from procompnav.eval.worker import init_worker

        init_worker(spec)

    def run(self, episode: Any, seed: int) -> dict[str, Any]:
        from procompnav.eval.worker import run_task

        return run_task(episode, seed)


def check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast when a ``host:port`` Ray address does not accept connections.

    ``ray.init`` would otherwise retry for minutes, printing only its own warnings. ``auto`` and
    addresses without a port are left to Ray.

    Raises:
        EvaluationError: nothing listens at the address.
    """
    target = address.removeprefix("ray://")
    host, _, port = target.rpartition(":")
    if address == "auto" or not host or not port.isdigit():
        return
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise EvaluationError(
            f"cannot reach the Ray cluster at {address!r} ({exc}); start its head with "
            "'ray start --head' and pass the address it prints (HEAD_IP:6379), or leave "
            "--ray-address out to start a local Ray instance"
        ) from exc


def actors_that_fit(wanted: int, resources: dict[str, float], gpus_per_worker: float) -> int:
    """How many one-CPU actors (each with ``gpus_per_worker`` GPUs) the cluster can hold at once.

    Ray queues an actor that does not fit, and its first episode would wait forever; so the run
    uses fewer actors (with a warning), or stops when not even one fits.

    Raises:
        EvaluationError: the cluster has fewer GPUs than one worker asks for, or no CPU.
    """
    cpus = float(resources.get("CPU", 0.0))
    gpus = float(resources.get("GPU", 0.0))
    if gpus_per_worker > 0 and gpus < gpus_per_worker:
        raise EvaluationError(
            f"--gpus-per-worker {gpus_per_worker:g} asks for more GPUs than the Ray cluster has "
            f"({gpus:g}); use 0 (the default) on machines without a GPU"
        )
    if cpus < 1:
        raise EvaluationError(f"the Ray cluster has no free CPU for a worker (resources: {resources})")
    fit = int(cpus)
    if gpus_per_worker > 0:
        fit = min(fit, int(gpus / gpus_per_worker + 1e-9))
    if wanted > fit:
        logger.warning(
            "the Ray cluster holds %d worker(s) at once (CPU %g, GPU %g, %g GPU per worker), not %d: using %d",
            fit,
            cpus,
            gpus,
            gpus_per_worker,
            wanted,
            fit,
        )
    return min(wanted, fit)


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
        EvaluationError: the address is unreachable, the cluster cannot hold one worker, or an
            actor died; finished episodes are already written.
        WorkerSetupFailed: an actor could not build its models or simulator.
    """
    ray = require_package("ray", "ray", "the Ray evaluation back-end")
    started_here = False
    if not ray.is_initialized():  # type: ignore[attr-defined]
        kwargs: dict[str, Any] = {"runtime_env": {"env_vars": dict(WORKER_ENV)}, "log_to_driver": False}
        if address:
            check_reachable(address)
            kwargs["address"] = address
        else:
            kwargs["include_dashboard"] = False
        ray.init(**kwargs)  # type: ignore[attr-defined]
        started_here = True
    try:
        actor_cls = ray.remote(num_cpus=1, num_gpus=gpus_per_worker)(_EpisodeWorker)  # type: ignore[attr-defined]
        n = actors_that_fit(
            max(1, min(workers, len(tasks))),
            ray.cluster_resources(),  # type: ignore[attr-defined]
            gpus_per_worker,
        )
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
            except Exception as exc:
                cause = getattr(exc, "cause", exc)  # ray.exceptions.RayTaskError wraps the task's error
                if isinstance(cause, WorkerSetupFailed):
                    raise WorkerSetupFailed(str(cause)) from exc
                # otherwise an actor crash: run_task turns episode errors into records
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
