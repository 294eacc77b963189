"""Run an agent over a dataset's episodes, in parallel, resumably, into a run directory.

Run directory layout (``out_dir``)::

    episodes.jsonl   one JSON record per finished episode (see :mod:`procompnav.eval.records`)
    summary.json     SR, SPL, NQ, RL, distractor SR, counts, config, versions, wall time
    config.yaml      the full resolved config of the run
    run.json         what identifies the run (config minus execution fields, dataset, agent, seed)
    maps/            per-episode pictures, with ``eval.write_maps``
    recordings/      Rerun recordings ``<episode>.rrd`` of the first episodes, with ``eval.write_rrd``

Re-running the same call resumes: episodes whose (episode_id, agent, seed) is recorded are
skipped. Every record carries the run id of the run that wrote it (``run_id``, the digest of
``run.json``'s identity). A run dir whose ``run.json`` differs, or that holds records of another
run id (also without ``run.json``), refuses to resume; ``force=True`` moves that run's records,
summary, config and maps into ``replaced-<UTC time>/`` inside it and starts afresh (docs/runs.md).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from procompnav.agents.prefix_cache import usable_prefix_dir
from procompnav.agents.record import jsonable
from procompnav.cfg import override
from procompnav.errors import ConfigError, WorkerCrashed
from procompnav.eval.metrics import Metrics, RunningMetrics, aggregate, user_answers
from procompnav.eval.records import RecordStore, record_key
from procompnav.eval.rundir import (
    RUN_ID_FIELD,
    SUMMARY_FILE,
    check_out_dir,
    check_run_dir,
    output_error,
    prepare_out_dir,
    run_id,
    run_identity,
    versions,
    write_atomic,
)
from procompnav.eval.worker import (
    WORKER_ENV,
    WorkerSpec,
    check_plugins,
    close_worker,
    dataset_episodes,
    episode_seed,
    init_pool_worker,
    init_worker,
    load_dataset_from_spec,
    run_task,
)

__all__ = ["Summary", "evaluate", "parse_shard", "select_episodes"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Summary:
    """The aggregate result of a run (also written as ``summary.json``); rates are fractions."""

    sr: float
    spl: float
    nq: float
    rl: float
    distractor_sr: float
    episodes: int
    errors: int
    run_dir: str
    data: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether every episode ran without an error."""
        return self.errors == 0

    @property
    def no_answers(self) -> bool:
        """Whether the user was asked questions and answered none: the results measure a broken user."""
        return int(self.data.get("user_questions", 0)) > 0 and int(self.data.get("user_answered", 0)) == 0

    def to_dict(self) -> dict[str, Any]:
        """The full ``summary.json`` content."""
        return dict(self.data)


def parse_shard(shard: str | tuple[int, int] | None) -> tuple[int, int] | None:
    """``"I/N"`` (0 <= I < N) or ``(I, N)`` -> ``(I, N)``.

    Raises:
        ConfigError: malformed or out of range.
    """
    if shard is None:
        return None
    if isinstance(shard, str):
        try:
            i_s, n_s = shard.split("/")
            shard = (int(i_s), int(n_s))
        except ValueError:
            raise ConfigError(f"--shard {shard!r} must look like I/N, e.g. 0/4 (I counts from 0)") from None
    i, n = shard
    if n < 1 or not 0 <= i < n:
        raise ConfigError(f"shard {i}/{n} is out of range; need N >= 1 and 0 <= I < N")
    return (i, n)


def select_episodes(
    episodes: Sequence[Any], limit: int | Sequence[str] | None, shard: tuple[int, int] | None
) -> list[Any]:
    """Apply ``--episodes`` (first N, or a list of ids) then ``--shard I/N`` (every N-th from I).

    Raises:
        ConfigError: an id that is not in the dataset, or a negative count.
    """
    eps = list(episodes)
    if isinstance(limit, int) and not isinstance(limit, bool):
        if limit < 0:
            raise ConfigError(f"--episodes {limit} must be >= 0")
        eps = eps[:limit] if limit else eps
    elif limit is not None and not isinstance(limit, bool):
        by_id = {str(e.episode_id): e for e in eps}
        missing = [i for i in limit if str(i) not in by_id]
        if missing:
            raise ConfigError(f"episode ids not in the dataset: {missing[:5]}")
        eps = [by_id[str(i)] for i in limit]
    if shard is not None:
        i, n = shard
        eps = eps[i::n]
    return eps


@contextlib.contextmanager
def worker_environment() -> Iterator[None]:
    """Set the single-thread variables while workers spawn (children inherit the environment)."""
    saved = {k: os.environ.get(k) for k in WORKER_ENV}
    os.environ.update(WORKER_ENV)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _run_local(spec: WorkerSpec, tasks: list[tuple[Any, int]], workers: int) -> Iterator[dict[str, Any]]:
    if workers == 1 or len(tasks) <= 1:
        init_worker(spec)
        try:
            for episode, seed in tasks:
                yield run_task(episode, seed)
        finally:
            close_worker()
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    # "spawn": every worker starts clean and creates its own GL context after it starts; a
    # forked GL/EGL state is undefined behaviour (renderer-study).
    ctx = mp.get_context("spawn")
    with worker_environment():
        pool = ProcessPoolExecutor(
            max_workers=min(workers, len(tasks)),
            mp_context=ctx,
            # each worker exits when this process dies, even by kill -9 (no orphans)
            initializer=init_pool_worker,
            initargs=(spec, os.getpid(), 1.0, logging.getLogger("procompnav").getEffectiveLevel()),
        )
        try:
            futures = [pool.submit(run_task, ep, seed) for ep, seed in tasks]
            for fut in as_completed(futures):
                yield fut.result()
        except BrokenProcessPool as exc:
            raise WorkerCrashed(
                "a worker process died (crash or out of memory); finished episodes are saved in "
                "episodes.jsonl; re-run the same command to resume"
            ) from exc
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def evaluate(
    cfg: Any,
    dataset_spec: Any,
    agent: str | None,
    out_dir: str | Path,
    episodes: int | Sequence[str] | None = None,
    workers: int | None = None,
    seed: int = 0,
    user: Any = None,
    backend: str | None = None,
    episodes_dir: str | Path | None = None,
    scenes_dir: str | Path | None = None,
    ray_address: str | None = None,
    *,
    force: bool = False,
    shard: str | tuple[int, int] | None = None,
    retry_errors: bool = False,
    label: str | None = None,
    progress: bool | None = None,
    progress_label: str | None = None,
    episode_fn: Callable[..., Any] | None = None,
    models_fn: Callable[..., Any] | None = None,
    on_start: Callable[[dict[str, Any]], None] | None = None,
    prefix_cache: str | Path | None = None,
) -> Summary:
    """Evaluate ``agent`` on a dataset's episodes and write/resume the run directory ``out_dir``.

    Args:
        cfg: the run's :class:`procompnav.config.Config`.
        dataset_spec: ``"prochouse:val_seen"``, ``"coin:val_unseen"``, ``"textnav:val"``, a
            directory of episode files, or a dataset object (``.episodes``, ``.make_simulator``).
        agent: a name of ``plugins.AGENTS`` or ``"package.module:Class"`` (``agent.name``;
            ``None``: ``cfg.agent.name``).
        out_dir: the run directory.
        episodes: the first N episodes, or a list of episode ids (``None``/0: all).
        workers: parallel workers (processes, or Ray actors with ``backend="ray"``) (``eval.workers``;
            ``None``: ``cfg.eval.workers``).
        seed: run seed; each episode's seed derives from (seed, episode_id).
        user: a user kind name (``"oracle"``, ``"vlm"``), or a User object passed to the agent.
        backend: ``"local"`` or ``"ray"`` (``eval.backend``; ``None``: ``cfg.eval.backend``).
        episodes_dir: episode files for ``coin:``/``textnav:`` datasets.
        scenes_dir: scene cache directory (``load_dataset``'s ``cache_dir``).
        ray_address: a Ray cluster address (``None``: a local Ray instance).
        force: in a run dir holding another run (other agent, seed, config), move that run's
            files into ``out_dir/replaced-<UTC time>/`` and start this one fresh.
        shard: ``"I/N"``: run only every N-th selected episode starting at I (0-based).
        retry_errors: drop errored records of the selection and run those episodes again.
        label: the run's name in reports (default: the agent name).
        progress: show a progress bar (default ``cfg.eval.progress``).
        progress_label: the text in front of the bar (``benchmark``: which cell runs); ``None``: none.
        episode_fn: replaces ``run_episode`` (must be importable by worker processes).
        models_fn: replaces ``build_models``.
        on_start: called once before the first episode runs with ``agent``, ``dataset``,
            ``selected`` (episodes in the selection), ``done`` (already recorded), ``to_run``,
            ``workers`` (those that will start), ``backend`` and ``out`` (the CLI's header line).
        prefix_cache: a directory where agents sharing the pool stage (procompnav and pooled)
            leave and find the episode state at its end (``agents.prefix_cache``): the second of
            them plays only its own decision. The records are the same without it. It must be
            yours and writable by nobody else; one that cannot be used (a file, read-only) costs
            one warning and no sharing.

    Returns:
        The :class:`Summary` of the selected episodes (also in ``out_dir/summary.json``).

    Raises:
        UntrustedCache: ``prefix_cache`` is another user's or others can write it (nothing runs).
        ConfigError: bad arguments; a plug-in (``module:Name`` agent, user or model) that does not
        import (nothing is written). OutputError: ``out_dir`` is empty, a file or unwritable, or
        the disk filled up (records of finished episodes are kept). EvaluationError: config
        mismatch or records of another run on resume, a locked run dir, a worker process that died. WorkerSetupFailed: a worker could not build its models or
        simulator (nothing is recorded for the episodes not run). DatasetError: the dataset
        cannot be loaded.
    """
    started = time.perf_counter()
    # the arguments that name config fields go into cfg here, once; from here on cfg is read
    if backend is not None and backend not in ("local", "ray"):
        raise ConfigError(f"backend={backend!r} is not allowed; choose one of ['local', 'ray']")
    given = {"eval.workers": workers, "eval.backend": backend, "agent.name": agent}
    if isinstance(user, str):
        given["user.kind"] = user
    cfg = override(cfg, {path: value for path, value in given.items() if value is not None})
    workers, backend, agent = int(cfg.eval.workers), str(cfg.eval.backend), str(cfg.agent.name)
    shard_t = parse_shard(shard)
    check_plugins(cfg)  # a plug-in that does not import stops the run before anything is written
    check_out_dir(out_dir)  # before the dataset loads (a split may take minutes to generate)
    dataset = load_dataset_from_spec(
        dataset_spec,
        None if episodes_dir is None else str(episodes_dir),
        None if scenes_dir is None else str(scenes_dir),
        cfg,
    )
    ds_name = dataset_spec if isinstance(dataset_spec, str) else str(getattr(dataset, "name", "dataset"))
    # the config of the simulator that plays: sim.habitat exactly when habitat-sim does
    plays = getattr(dataset, "plays", None)  # a Dataset; another object with episodes plays as it is
    if callable(plays):
        cfg = replace(cfg, sim=cfg.sim.for_simulator(plays(cfg.sim)))
    all_episodes = dataset_episodes(dataset)
    selected = select_episodes(all_episodes, episodes, shard_t)
    _warn_about_sizes(episodes, len(all_episodes), ds_name, workers, backend)
    out = prepare_out_dir(out_dir)
    identity = run_identity(cfg, ds_name, agent, seed, user, episodes_dir)

    seeds = {str(e.episode_id): episode_seed(seed, str(e.episode_id)) for e in selected}
    wanted = {(str(e.episode_id), agent, seeds[str(e.episode_id)]) for e in selected}
    spec = WorkerSpec(
        cfg=cfg,
        # Workers reload a spec string themselves; a dataset object travels pickled.
        dataset=dataset_spec if isinstance(dataset_spec, str) else dataset,
        agent=agent,
        episodes_dir=None if episodes_dir is None else str(episodes_dir),
        scenes_dir=None if scenes_dir is None else str(scenes_dir),
        user=None if isinstance(user, str) else user,
        episode_fn=episode_fn,
        models_fn=models_fn,
        prefix_cache=usable_prefix_dir(prefix_cache),  # UntrustedCache: before anything runs
        **_recording_spec(cfg, out, selected),
    )
    show = cfg.eval.progress if progress is None else progress
    # the store's lock first: a concurrent run must not rewrite run.json before it fails
    with RecordStore(out, fsync=cfg.eval.fsync) as store:
        replaced = check_run_dir(out, identity, cfg, label or agent, force, store.records())
        if replaced is not None:  # --force on another run: its records go with its summary
            store.move_aside(replaced)
        if retry_errors:
            bad = [record_key(r) for r in store if r.get("error") and record_key(r) in wanted]
            if bad:
                logger.info("re-running %d errored episodes", store.remove(bad))
        done = store.keys() & wanted
        tasks = [
            (e, seeds[str(e.episode_id)])
            for e in selected
            if (str(e.episode_id), agent, seeds[str(e.episode_id)]) not in done
        ]
        if done:
            logger.info("%s: resuming, %d of %d episodes already recorded", out, len(done), len(selected))
        if on_start is not None:
            on_start(
                {
                    "agent": agent,
                    "dataset": ds_name,
                    "selected": len(selected),
                    "done": len(done),
                    "to_run": len(tasks),
                    "workers": min(int(workers), max(len(tasks), 1)),
                    "backend": backend,
                    "out": str(out),
                }
            )
        records_iter: Iterator[dict[str, Any]]
        if not tasks:
            records_iter = iter(())
        elif backend == "ray":
            from procompnav.eval.ray_backend import run_ray

            records_iter = run_ray(spec, tasks, workers, ray_address, cfg.eval.gpus_per_worker)
        else:
            records_iter = _run_local(spec, tasks, workers)
        on_record = _map_writer(out, cfg) if cfg.eval.write_maps else None
        _consume(
            records_iter,
            store,
            wanted,
            len(selected),
            len(done),
            show,
            on_record,
            run_id(identity),
            progress_label,
        )
        records = [r for r in store if record_key(r) in wanted]
    return _write_summary(
        out, records, cfg, ds_name, agent, seed, shard_t, label, time.perf_counter() - started
    )


def _warn_about_sizes(
    episodes: int | Sequence[str] | None, available: int, dataset: str, workers: int, backend: str
) -> None:
    """Say when ``--episodes`` asks for more than the dataset has, or ``--workers`` exceeds the cores."""
    if isinstance(episodes, int) and not isinstance(episodes, bool) and episodes > available:
        hint = ""
        if dataset.startswith("prochouse:"):
            name, _, query = dataset.partition("?")
            kept = [p for p in query.split("&") if p and not p.startswith("n=")]  # &seed= stays
            hint = f"; a bigger ProcHouse split: --dataset '{name}?{'&'.join([f'n={episodes}', *kept])}'"
        logger.warning(
            "--episodes %d: %s has only %d episodes; running %d%s",
            episodes,
            dataset,
            available,
            available,
            hint,
        )
    cores = os.cpu_count() or 1
    if backend == "local" and workers > cores:
        logger.warning(
            "--workers %d on %d CPU cores: workers will share cores, each episode runs slower and the "
            "run is no faster (use --workers %d)",
            workers,
            cores,
            cores,
        )


def _consume(
    records: Iterator[dict[str, Any]],
    store: RecordStore,
    wanted: set[tuple[str, str, int]],
    total: int,
    initial: int,
    show: bool,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    run: str | None = None,
    label: str | None = None,
) -> Metrics:
    """Write records as they arrive, each marked with the ``run`` id, and keep the progress bar current.

    Returns:
        The running metrics of this run's records in the store (equal to :func:`aggregate` of them).
    """
    from tqdm.auto import tqdm

    # O(1) per episode: re-aggregating every record so far made a run quadratic in its episodes
    running = RunningMetrics(r for r in store if record_key(r) in wanted)
    from tqdm.contrib.logging import logging_redirect_tqdm

    bar_cm = tqdm(total=total, initial=initial, disable=not show, unit="ep", dynamic_ncols=True, desc=label)
    # warnings (an episode's error, a map that failed) print above the bar, not through it
    with bar_cm as bar, logging_redirect_tqdm() if show else contextlib.nullcontext():
        for rec in records:
            if run is not None:
                rec[RUN_ID_FIELD] = run
            if store.append(rec):
                stored = store.last  # what the summary reads later (NaN already None, ...)
                assert stored is not None
                running.add(stored)
                if on_record is not None:
                    on_record(rec)
            if rec.get("error"):
                logger.warning("episode %s failed: %s", rec["episode_id"], str(rec["error"]).splitlines()[0])
            if show:
                m = running.metrics()
                postfix = {
                    "SR": f"{100 * m['sr']:.1f}",
                    "NQ": "–" if m["nq"] != m["nq"] else f"{m['nq']:.2f}",  # NaN: no episode asked
                    "RL": f"{m['rl']:.1f}",
                    "err": str(m["errors"]),
                }
                if m["user_failures"]:
                    postfix["user_failed"] = str(m["user_failures"])
                bar.set_postfix(postfix)
            bar.update(1)
    return running.metrics()


def _recording_spec(cfg: Any, out: Path, selected: Sequence[Any]) -> dict[str, Any]:
    """``eval.write_rrd``: the folder and the episodes (the first ``rrd_limit``) to record.

    Raises:
        DependencyNotInstalled: ``rerun-sdk`` is missing (before any episode runs).
    """
    if not cfg.eval.write_rrd or cfg.eval.rrd_limit <= 0:
        return {}
    from procompnav.eval.recording import require_rerun

    require_rerun()
    ids = frozenset(str(e.episode_id) for e in selected[: cfg.eval.rrd_limit])
    return {"rrd_dir": str(out / "recordings"), "rrd_episodes": ids}


def _map_writer(out: Path, cfg: Any) -> Callable[[dict[str, Any]], None]:
    """``eval.write_maps``: draw each finished episode's map into ``out/maps/`` (never fails the run)."""
    from procompnav.eval.viz import draw_episode_map, episode_background

    folder = out / "maps"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise output_error(folder, exc) from None
    house = getattr(cfg.sim, "house", None)

    def write(rec: dict[str, Any]) -> None:
        name = "".join(c if c.isalnum() or c in "._-" else "_" for c in str(rec["episode_id"]))
        path = folder / f"{name}.png"
        try:
            draw_episode_map(rec, path, episode_background(rec, house))
        except Exception as exc:  # a picture must never stop an evaluation
            logger.warning("map for %s failed: %s", rec.get("episode_id"), exc)
            with contextlib.suppress(OSError):
                path.unlink(missing_ok=True)  # no half-written picture

    return write


def _write_summary(
    out: Path,
    records: list[dict[str, Any]],
    cfg: Any,
    dataset: str,
    agent: str,
    seed: int,
    shard: tuple[int, int] | None,
    label: str | None,
    wall: float,
) -> Summary:
    m = aggregate(records)
    terminations: dict[str, int] = {}
    for r in records:
        terminations[str(r.get("termination", ""))] = terminations.get(str(r.get("termination", "")), 0) + 1
    comp: dict[str, float] = {}
    for r in records:
        for k, v in (r.get("timings") or {}).items():
            comp[k] = comp.get(k, 0.0) + float(v or 0.0)
    asked, answered = user_answers(records)
    data = {
        **m,
        # questions put to the user and how many it answered: none answered, nothing is measured
        "user_questions": asked,
        "user_answered": answered,
        # per-episode seconds by component, the paper's App. I cost breakdown
        "timings_mean": {k: v / len(records) for k, v in sorted(comp.items())} if records else {},
        "episode_seconds_total": sum(float((r.get("runtime") or {}).get("wall_s") or 0.0) for r in records),
        "peak_rss_mb": max(
            [float((r.get("runtime") or {}).get("max_rss_mb") or 0.0) for r in records] or [0.0]
        ),
        "errored_episodes": sorted(str(r["episode_id"]) for r in records if r.get("error")),
        "terminations": dict(sorted(terminations.items())),
        "dataset": dataset,
        "agent": agent,
        "label": label or agent,
        "seed": seed,
        "shard": None if shard is None else f"{shard[0]}/{shard[1]}",
        "wall_time_s": wall,
        "config": cfg.to_dict(),
        "versions": versions(),
    }
    write_atomic(out / SUMMARY_FILE, json.dumps(jsonable(data), indent=2, sort_keys=True))
    return Summary(
        sr=m["sr"],
        spl=m["spl"],
        nq=m["nq"],
        rl=m["rl"],
        distractor_sr=m["distractor_sr"],
        episodes=int(m["episodes"]),
        errors=int(m["errors"]),
        run_dir=str(out),
        data=data,
    )
