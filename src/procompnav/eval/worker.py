"""What one evaluation worker does: build models and a simulator once, then run episodes to records.

Shared by the local process pool and the Ray back-end. A worker never raises for an episode: any
exception in the agent, a model or the simulator becomes an error record with its traceback, so
the run continues and the failure is visible in ``episodes.jsonl``. A worker that cannot be set up
(a missing extra, weights not downloaded, a ``module:Class`` that does not import) raises
:class:`~procompnav.errors.WorkerSetupFailed` instead: every episode would fail alike, so the run
stops with that message and records nothing for the episodes it did not run.
"""

from __future__ import annotations

import hashlib
import logging
import os
import platform
import resource
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from procompnav.errors import DatasetError, ProCompNavError, WorkerSetupFailed

__all__ = [
    "WORKER_ENV",
    "WorkerSpec",
    "check_plugins",
    "close_worker",
    "episode_seed",
    "error_record",
    "init_pool_worker",
    "init_worker",
    "run_task",
]

logger = logging.getLogger(__name__)

# One thread per worker for llvmpipe (Mesa's CPU rasteriser) and OpenMP/BLAS: K workers on K cores
# beat K workers fighting over K x threads (renderer-study).
WORKER_ENV = {
    "LP_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}


def episode_seed(seed: int, episode_id: str) -> int:
    """The per-episode seed, a pure function of (run seed, episode id).

    Independent of worker count and scheduling order, so 1 and K workers give identical records.

    Example:
        >>> episode_seed(0, "ep-1") == episode_seed(0, "ep-1")
        True
    """
    import numpy as np

    digest = hashlib.blake2b(str(episode_id).encode("utf-8"), digest_size=8).digest()
    words = [int.from_bytes(digest[:4], "little"), int.from_bytes(digest[4:], "little")]
    return int(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, *words]).generate_state(1)[0] & 0x7FFFFFFF)


@dataclass
class WorkerSpec:
    """Everything a worker needs to build its state; must be picklable (it crosses processes).

    Attributes:
        cfg: the run's :class:`procompnav.config.Config`.
        dataset: a dataset spec string (``"prochouse:val_seen"``, a directory) reloaded in the
            worker, or a picklable dataset object with ``make_simulator``.
        agent: the agent name written into every record.
        episodes_dir: passed to ``load_dataset``.
        scenes_dir: passed to ``load_dataset`` as its cache directory.
        user: a user override for ``run_episode`` (a picklable User), or ``None``.
        episode_fn: replaces ``agents.episode.run_episode`` (tests, custom agents).
        models_fn: replaces ``agents.models.build_models``.
        rrd_dir: where Rerun recordings go (``eval.write_rrd``); ``None``: none.
        rrd_episodes: ids of the episodes to record into ``rrd_dir``; their ``episode_fn`` gets
            ``observer`` and ``progress`` keyword arguments.
        prefix_cache: directory of shared pool-stage prefixes (``agents.prefix_cache``), passed
            to ``run_episode`` as a ``PrefixCache``; ``None``: none.
    """

    cfg: Any
    dataset: Any
    agent: str
    episodes_dir: str | None = None
    scenes_dir: str | None = None
    user: Any = None
    episode_fn: Callable[..., Any] | None = None
    models_fn: Callable[..., Any] | None = None
    rrd_dir: str | None = None
    rrd_episodes: frozenset[str] = frozenset()
    prefix_cache: str | None = None


class _State:
    spec: WorkerSpec | None = None
    ready: bool = False
    models: Any = None
    simulator: Any = None
    error: str | None = None


_STATE = _State()


def init_worker(spec: WorkerSpec) -> None:
    """Remember the spec; models and simulator are built lazily by the first episode.

    Lazy, because a failing set-up must become error records, not a broken pool (a failing
    pool initializer makes ``concurrent.futures`` abandon every task).
    """
    close_worker()
    _STATE.spec = spec
    _STATE.ready = False
    _STATE.error = None


def init_pool_worker(
    spec: WorkerSpec, parent_pid: int, poll_s: float = 1.0, log_level: int | None = None
) -> None:
    """:func:`init_worker` for a pool process, which also exits as soon as its parent is gone.

    ``log_level`` (the parent's, e.g. INFO under ``procompnav -v``) makes the worker's own log
    lines reach the terminal, each marked with the worker's pid.

    A parent killed with ``kill -9`` runs no clean-up: without this, its workers (a few hundred
    MB each) would be re-parented to PID 1 and sit idle. A daemon thread compares
    ``os.getppid()`` with ``parent_pid`` every ``poll_s`` seconds and ends the process when it
    changes; the multiprocessing resource tracker then sees its last client go and exits too.
    """
    _watch_parent(parent_pid, poll_s)
    if log_level is not None:
        import logging

        logging.basicConfig(
            level=log_level, format="%(levelname)s %(name)s [worker %(process)d]: %(message)s"
        )
    init_worker(spec)


def _watch_parent(parent_pid: int, poll_s: float) -> None:
    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(poll_s)
        os._exit(1)  # no clean-up to run: the parent that would read our results is dead

    threading.Thread(target=watch, name="procompnav-parent-watch", daemon=True).start()


def close_worker() -> None:
    """Release the simulator (its GL context) and the models of this process."""
    sim = _STATE.simulator
    if sim is not None and hasattr(sim, "close"):
        try:
            sim.close()
        except Exception:  # closing is best effort; the process may be exiting anyway
            pass
    _STATE.simulator = None
    _STATE.models = None
    _STATE.ready = False


def load_dataset_from_spec(
    spec: Any, episodes_dir: str | None, scenes_dir: str | None, cfg: Any = None
) -> Any:
    """Resolve a dataset spec string through ``procompnav.sim.datasets``; pass objects through.

    ``scenes_dir`` is the dataset cache root (generated ProcHouse splits and their scenes);
    ``cfg`` (the run config) decides how a missing ProcHouse split is generated.
    """
    if not isinstance(spec, str):
        return spec
    from procompnav.sim.datasets import load_dataset

    sim_cfg = getattr(cfg, "sim", None)
    return load_dataset(spec, episodes_dir=episodes_dir, cache_dir=scenes_dir, config=sim_cfg)


def dataset_episodes(dataset: Any) -> list[Any]:
    """The episodes of a dataset object (its ``episodes`` attribute, or by iterating it)."""
    eps = getattr(dataset, "episodes", None)
    if eps is None:
        eps = list(dataset)
    return list(eps() if callable(eps) else eps)


def make_simulator(dataset: Any, cfg: Any) -> Any:
    """The dataset's simulator for this run's simulator config."""
    from procompnav.errors import EvaluationError

    fn = getattr(dataset, "make_simulator", None)
    if fn is None:
        raise EvaluationError(f"dataset {getattr(dataset, 'name', dataset)!r} has no make_simulator(config)")
    return fn(cfg.sim)


def check_plugins(cfg: Any) -> None:
    """Import every plug-in the config names as ``package.module:Name`` here, before anything runs.

    The agent (``agent.name``), the user (``user.kind``) and each model seam (``models.<seam>``):
    one that does not import stops the command with its one-line error (exit 2) before a run
    directory, a record or a picture is written. Built-in names are not imported here (a missing
    extra behind one is reported where the part is built).

    Raises:
        PluginImportError: a module that does not import, or has no such attribute.
        DependencyNotInstalled: see :func:`procompnav.plugins.load`.
    """
    from procompnav import plugins
    from procompnav.backends.config import SEAMS

    named = [("agent", cfg.agent.name), ("user", cfg.user.kind)]
    named += [(f"models.{seam}", cfg.models.implementation(seam)) for seam in SEAMS]
    for table, value in named:
        if plugins.is_path(value):
            plugins.load(table, value)


def _setup(spec: WorkerSpec) -> None:
    _STATE.ready = True
    _STATE.error = None
    try:
        dataset = load_dataset_from_spec(spec.dataset, spec.episodes_dir, spec.scenes_dir, spec.cfg)
        if spec.models_fn is not None:
            _STATE.models = spec.models_fn(spec.cfg)
        else:
            from procompnav.agents.models import build_models

            _STATE.models = build_models(spec.cfg)
        _STATE.simulator = make_simulator(dataset, spec.cfg)
    except Exception as exc:  # every episode would fail alike: run_task stops the run instead
        _STATE.error = f"{type(exc).__name__}: {exc}"
        if not isinstance(exc, ProCompNavError):  # not a typed, actionable error: keep where it was
            _STATE.error += f"\n{traceback.format_exc()}"


def max_rss_mb() -> float:
    """Peak resident memory of this process in MiB (``ru_maxrss`` is KiB on Linux, bytes on macOS)."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1024.0 * 1024.0) if sys.platform == "darwin" else rss / 1024.0


def _cpu_seconds() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return float(ru.ru_utime + ru.ru_stime)


def error_record(episode: Any, agent: str, seed: int, message: str) -> dict[str, Any]:
    """A record for an episode that crashed outside the agent's own error handling."""
    from procompnav.agents.record import RECORD_VERSION

    return {
        "episode_id": str(episode.episode_id),
        "scene_id": str(episode.scene_id),
        "agent": agent,
        "split": str(getattr(episode, "split", "")),
        "object_category": str(getattr(episode, "object_category", "")),
        "success": False,
        "spl": 0.0,
        "distance_to_goal": None,
        "distractor_success": False,
        "steps": 0,
        "nq": 0,
        "rl": 0,
        "dialogue": [],
        "pool_size": 0,
        "rounds": [],
        "termination": "error",
        "error": message,
        "timings": {},
        "trajectory": [],
        "candidates": [],
        "selected_candidate": None,
        "target_id": getattr(getattr(episode, "goal", None), "object_id", None),
        "seed": seed,
        "extra": {},
        "record_version": RECORD_VERSION,
    }


def episode_info(episode: Any) -> dict[str, Any]:
    """What reports need from the episode itself (start, goal, view points, distractors, limit)."""
    goal = episode.goal
    return {
        "start_position": list(episode.start_position),
        "start_yaw": float(episode.start_yaw),
        "goal_position": list(goal.position),
        "view_points": [list(p) for p in goal.view_points],
        "distractors": [list(p) for p in goal.distractors],
        "distractor_ids": list(goal.distractor_ids),
        "max_steps": int(episode.max_steps),
        "benchmark": str(getattr(episode, "benchmark", "")),
        "instruction_input": str(getattr(episode, "instruction_input", "")),
    }


def _to_dict(record: Any) -> dict[str, Any]:
    if isinstance(record, dict):
        return dict(record)
    return dict(record.to_dict())


def _recorder(spec: WorkerSpec, episode: Any) -> Any:
    """The Rerun recorder of ``episode`` when ``eval.write_rrd`` selected it, else ``None``."""
    if spec.rrd_dir is None or str(episode.episode_id) not in spec.rrd_episodes:
        return None
    from pathlib import Path

    from procompnav.eval.recording import EpisodeRecorder, recording_name

    try:
        recorder = EpisodeRecorder(Path(spec.rrd_dir) / recording_name(str(episode.episode_id)))
        recorder.start(episode)
    except Exception as exc:  # a recording must never fail its episode (the extra was checked)
        logger.warning("episode %s: no recording (%s: %s)", episode.episode_id, type(exc).__name__, exc)
        return None
    return recorder


def _finish_recording(recorder: Any, record: dict[str, Any], episode: Any) -> None:
    """Close ``recorder`` with the episode's record; a failure loses the recording, never the record."""
    try:
        recorder.finish({**record, "episode_info": episode_info(episode)})
    except Exception as exc:
        logger.warning(
            "episode %s: recording not finished (%s: %s)", episode.episode_id, type(exc).__name__, exc
        )


def run_task(episode: Any, seed: int) -> dict[str, Any]:
    """Run one episode in this worker (setting the worker up on first use) and return its record.

    The record is the agent's ``EpisodeRecord.to_dict()`` plus ``episode_info`` and ``runtime``
    (pid, host, wall seconds, peak RSS) — ``runtime`` and ``timings`` are the only fields that vary
    between identical runs.

    Raises:
        WorkerSetupFailed: this worker could not build its dataset, models or simulator.
        DatasetError: the episode's scene files cannot be read (nothing is recorded for it).
    """
    spec = _STATE.spec
    assert spec is not None, "init_worker must be called before run_task"
    if not _STATE.ready:
        _setup(spec)
    if _STATE.error is not None:
        raise WorkerSetupFailed(
            f"worker setup failed ({platform.node()}, pid {os.getpid()}): {_STATE.error}\n"
            "Episodes recorded before are kept; fix this and re-run the same command to resume."
        )
    start = time.perf_counter()
    cpu0 = _cpu_seconds()
    try:
        fn: Callable[..., Any]
        if spec.episode_fn is not None:
            fn = spec.episode_fn
        else:
            from procompnav.agents.episode import run_episode as fn
        kwargs: dict[str, Any] = {"seed": seed}
        if spec.user is not None:
            kwargs["user"] = spec.user
        recorder = _recorder(spec, episode)
        if recorder is not None:
            kwargs.update(observer=recorder, progress=recorder.on_event)
        elif spec.prefix_cache is not None and spec.episode_fn is None:
            from procompnav.agents.prefix_cache import PrefixCache

            kwargs["prefix_cache"] = PrefixCache(spec.prefix_cache)
        record = _to_dict(fn(spec.cfg, episode, _STATE.simulator, _STATE.models, **kwargs))
        if recorder is not None:
            _finish_recording(recorder, record, episode)
    except DatasetError:  # an unreadable scene file is the dataset's fault: stop the run (exit 2)
        raise
    except Exception as exc:
        msg = f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"
        record = error_record(episode, spec.agent, seed, msg)
    # The runner's identity for resume, whatever the agent wrote.
    record["episode_id"] = str(episode.episode_id)
    record["agent"] = spec.agent
    record["seed"] = seed
    if not record.get("split"):
        record["split"] = str(getattr(episode, "split", ""))
    record["episode_info"] = episode_info(episode)
    record["runtime"] = {
        "pid": os.getpid(),
        "host": platform.node(),
        "wall_s": time.perf_counter() - start,
        # CPU seconds of this episode in this process: throughput estimates that survive busy machines
        "cpu_s": _cpu_seconds() - cpu0,
        "max_rss_mb": max_rss_mb(),
    }
    return record
