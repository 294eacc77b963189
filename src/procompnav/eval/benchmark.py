"""Run a matrix of agents x splits x presets, one resumable run directory per cell, and report it.

Layout of ``out``::

    runs/<preset>/<split>/<agent>/   one ``procompnav eval`` run directory per cell
    runs/<preset>/world-<S>/<split>/<agent>/
                                     the same with ``worlds``: one cell per world seed S
    report/                          :func:`procompnav.eval.report.write_report` of every cell

Each cell is :func:`procompnav.eval.runner.evaluate` with the same episodes, workers and seed, so
re-running the same matrix resumes every cell (finished episodes are skipped) and a grown
``episodes`` runs only the new ones while it stays within the split (a generated split of
another size, ``?n=N`` above 100, is another dataset, which a cell refuses to resume). Every preset (and the overrides on top of it) is resolved
before anything runs, so a misspelt or not yet shipped preset fails at once. In the report,
one row is one (agent, preset) with its splits as columns (label ``agent (preset)``), and the
paired table compares every row with the first cell's label or ``baseline``.

With ``worlds`` (world seeds, :mod:`procompnav.eval.worlds`) every cell is run once per world on
``prochouse:SPLIT?n=N&seed=S``; a row pools its worlds, and the report's worlds table gives each
world, the pooled estimate and the spread between worlds.
"""

from __future__ import annotations

import logging
import re
import shutil
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from procompnav import plugins
from procompnav.agents.prefix_cache import declared_prefix
from procompnav.errors import ConfigError, EvaluationError
from procompnav.eval.rundir import prepare_out_dir
from procompnav.eval.runner import Summary
from procompnav.eval.tables import Intervals, Run

__all__ = ["MatrixCell", "MatrixResult", "check_matrix", "dataset_spec", "matrix_cells", "run_matrix"]

logger = logging.getLogger(__name__)

# the size of a generated ProcHouse split when its spec names none (sim.datasets.load_dataset)
DEFAULT_SPLIT_SIZE = 100


def dataset_spec(split: str, episodes: int | None) -> str:
    """The dataset spec of a matrix split.

    A bare ProcHouse split name (``val_seen``) becomes ``prochouse:val_seen``, and
    ``prochouse:val_seen?n=N`` when more than the default 100 episodes are asked for; anything
    with a ``:`` or an existing directory is used as it is.

    Example:
        >>> dataset_spec("val_seen", 20), dataset_spec("val_unseen", 300), dataset_spec("coin:val_seen", 5)
        ('prochouse:val_seen', 'prochouse:val_unseen?n=300', 'coin:val_seen')
    """
    if ":" in split or Path(split).is_dir():
        return split
    if episodes and episodes > DEFAULT_SPLIT_SIZE:
        return f"prochouse:{split}?n={episodes}"
    return f"prochouse:{split}"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "x"


@dataclass(frozen=True)
class MatrixCell:
    """One cell of the matrix: an agent on one split under one preset (in one world, if given)."""

    agent: str
    split: str
    preset: str
    world: int | None = None  # the ProcHouse generator seed of the split; None: the split as given

    @property
    def label(self) -> str:
        """The cell's row in the report: ``agent (preset)``."""
        return f"{self.agent} ({self.preset})"

    def run_dir(self, out: str | Path) -> Path:
        """The cell's run directory under the matrix's ``out``."""
        if self.world is not None:
            return (
                Path(out)
                / "runs"
                / _slug(self.preset)
                / f"world-{self.world}"
                / _slug(self.split)
                / _slug(self.agent)
            )
        return Path(out) / "runs" / _slug(self.preset) / _slug(self.split) / _slug(self.agent)


@dataclass
class MatrixResult:
    """What a matrix run produced.

    Attributes:
        summaries: each cell's :class:`~procompnav.eval.runner.Summary`, in run order.
        report: the report's files by name (empty when the report was not written).
        report_dir: where the report is.
    """

    summaries: list[tuple[MatrixCell, Summary]] = field(default_factory=list)
    report: dict[str, Path] = field(default_factory=dict)
    report_dir: Path | None = None

    @property
    def errors(self) -> int:
        """Errored episodes over all cells."""
        return sum(s.errors for _, s in self.summaries)


def _unique(kind: str, items: Sequence[str]) -> list[str]:
    if not items:
        raise ConfigError(f"benchmark needs at least one {kind}")
    dupes = sorted({x for x in items if list(items).count(x) > 1})
    if dupes:
        raise ConfigError(f"benchmark: {kind} {dupes} given more than once")
    return list(items)


def matrix_cells(
    agents: Sequence[str],
    splits: Sequence[str],
    presets: Sequence[str],
    worlds: Sequence[int] | None = None,
) -> list[MatrixCell]:
    """Every (agent, split, preset[, world]): presets outermost, then worlds, splits, agents.

    Raises:
        ConfigError: an empty list or a repeated entry; ``worlds`` with a split that is a dataset
            spec rather than a ProcHouse split name.
        UnknownPlugin: an agent that is neither a name of ``plugins.AGENTS`` nor ``module:Class``.
    """
    agents, splits, presets = _unique("agent", agents), _unique("split", splits), _unique("preset", presets)
    for agent in agents:
        plugins.check("agent", agent)
    if worlds is None:
        return [MatrixCell(a, s, p) for p in presets for s in splits for a in agents]
    from procompnav.eval.worlds import world_spec

    seeds = _unique("world", [str(w) for w in worlds])
    for s in splits:
        world_spec(s, None, 0)  # a bare split name, or a ConfigError now
    return [MatrixCell(a, s, p, int(w)) for p in presets for w in seeds for s in splits for a in agents]


def check_matrix(
    presets: Sequence[str], overrides: Sequence[str] = (), agents: Sequence[str] = ()
) -> dict[str, Any]:
    """Resolve every preset with the overrides (and with each of ``agents``) before anything runs.

    Returns:
        The resolved :class:`procompnav.config.Config` of each preset.

    Raises:
        ConfigError: a preset that does not exist (the message lists the shipped ones), or an
            override that does not apply to a preset.
    """
    from procompnav.config import available_presets, load_config

    configs: dict[str, Any] = {}
    for preset in presets:
        # "a+b" merges presets left to right, as in `eval --preset a+b`; each part must exist
        parts = [preset] if Path(preset).exists() else preset.split("+")
        for part in parts:
            if Path(part).suffix not in (".yaml", ".yml") and part not in available_presets():
                raise ConfigError(
                    f"benchmark: preset {part!r} does not exist (not shipped in this version); "
                    f"shipped presets: {available_presets()}, or give a YAML file path"
                )
        try:
            configs[preset] = load_config(preset, list(overrides))
        except ConfigError as exc:
            raise ConfigError(f"benchmark: preset {preset!r}: {exc}") from exc
        for agent in agents:  # each agent loads with the preset before any cell runs
            try:
                load_config(preset, [*overrides, f"agent.name={agent}"])
            except ConfigError as exc:
                raise ConfigError(f"benchmark: preset {preset!r} with agent {agent!r}: {exc}") from exc
    return configs


def _sharing_agents(agents: Sequence[str]) -> set[str]:
    """The agents of the matrix that share a prefix with another of its agents.

    The prefix is the ``Agent.prefix`` the agent's class declares itself, as
    :meth:`PrefixCache.shares` requires.
    """
    prefixes: dict[str, str] = {}
    for name in agents:
        try:
            prefix = declared_prefix(plugins.load("agent", name))
        except Exception:  # noqa: BLE001 - an agent that does not load fails in its own cell
            continue
        if prefix is not None:
            prefixes[name] = str(prefix)
    counts = Counter(prefixes.values())
    return {name for name, prefix in prefixes.items() if counts[prefix] > 1}


def _check_generated(spec: Any) -> None:
    """Refuse a ProcHouse spec whose ``?n=`` is more than a generated split holds (before any cell runs).

    Raises:
        ConfigError: see :func:`procompnav.sim.datasets.check_generated_size`.
    """
    if not isinstance(spec, str) or not spec.startswith("prochouse:"):
        return
    from urllib.parse import parse_qs

    from procompnav.sim.datasets import check_generated_size

    n = parse_qs(spec.partition("?")[2]).get("n", [""])[-1]
    if n.isdigit():
        check_generated_size(int(n))


def _prefix_dir(out: Path, cell: MatrixCell) -> Path:
    """Where the cells of one preset and split (and world) keep their shared prefixes."""
    if cell.world is not None:
        return out / "prefix-cache" / _slug(cell.preset) / f"world-{cell.world}" / _slug(cell.split)
    return out / "prefix-cache" / _slug(cell.preset) / _slug(cell.split)


def _merge_rows(cells: Sequence[MatrixCell], out: Path) -> list[Run]:
    """One report row per (agent, preset): its cells' records, one split each."""
    from procompnav.eval.report import load_runs

    rows: dict[str, Run] = {}
    held: dict[tuple[str, str, int | None], MatrixCell] = {}
    for cell in cells:
        (run,) = load_runs([cell.run_dir(out)], labels=[cell.label])
        row = rows.setdefault(cell.label, Run(cell.label, cell.agent, [], []))
        for split in run.splits():
            if (cell.label, split, cell.world) in held:
                raise EvaluationError(
                    f"benchmark: cells {held[(cell.label, split, cell.world)].split!r} and {cell.split!r} of "
                    f"{cell.label!r} both hold {split} episodes; give each split once"
                )
            held[(cell.label, split, cell.world)] = cell
        row.records += run.records
        row.dirs += run.dirs
        row.worlds.update(run.worlds)
        if cell.world is not None:  # the cell's world, whatever its dataset is called
            row.worlds.update({str(r["episode_id"]): cell.world for r in run.records})
    return list(rows.values())


def _cell_dataset(dataset_fn: Callable[..., Any], cell: MatrixCell, episodes: int | None) -> Any:
    """The cell's dataset: ``dataset_fn(split, episodes)``, or the split in the cell's world."""
    if cell.world is None:
        return dataset_fn(cell.split, episodes)
    if dataset_fn is dataset_spec:
        from procompnav.eval.worlds import world_spec

        return world_spec(cell.split, episodes, cell.world)
    return dataset_fn(cell.split, episodes, cell.world)


def run_matrix(
    agents: Sequence[str],
    splits: Sequence[str],
    presets: Sequence[str],
    out: str | Path,
    *,
    episodes: int | None = None,
    workers: int | None = None,
    seed: int = 0,
    overrides: Sequence[str] = (),
    user: str | None = None,
    backend: str | None = None,
    episodes_dir: str | Path | None = None,
    scenes_dir: str | Path | None = None,
    ray_address: str | None = None,
    force: bool = False,
    retry_errors: bool = False,
    progress: bool | None = None,
    report: bool = True,
    baseline: str | None = None,
    maps: int = 0,
    intervals: Intervals | None = None,
    dataset_fn: Callable[[str, int | None], Any] = dataset_spec,
    share_prefix: bool = True,
    worlds: Sequence[int] | None = None,
    **evaluate_kw: Any,
) -> MatrixResult:
    """Evaluate every cell of agents x splits x presets into ``out/runs/...`` and report them.

    Args:
        agents: agent names (``procompnav``, ``aiuta``, ``pooled``, ``first-detection``).
        splits: ProcHouse split names (``val_seen``) or dataset specs (see :func:`dataset_spec`).
        presets: shipped preset names or YAML paths.
        out: the matrix directory.
        episodes: first N episodes of each split (``None``: all).
        workers: parallel workers of each cell (cells run one after another); ``None``: each
            cell's config (``eval.workers``, which ``overrides`` may set).
        seed: run seed of every cell (each episode's seed derives from it and its id).
        overrides: ``--set`` overrides applied on top of every preset.
        user: user kind (``oracle``, ``vlm``); ``None``: the config's.
        backend: ``local`` or ``ray``; ``None``: each cell's config (``eval.backend``).
        episodes_dir: episode files of ``coin:``/``textnav:`` specs.
        scenes_dir: scene cache directory.
        ray_address: Ray cluster address.
        force: continue cells whose run dir holds another config.
        retry_errors: re-run errored episodes.
        progress: progress bars (``None``: the config's).
        report: write ``out/report`` after the cells.
        baseline: reference label of the paired table (default the first cell's ``agent (preset)``).
        maps: per-episode maps per row in the report.
        intervals: bootstrap settings of the report.
        dataset_fn: ``(split, episodes) -> dataset spec or object`` (tests pass fakes).
        worlds: world seeds (:func:`procompnav.eval.worlds.parse_worlds`): each cell runs on
            ``prochouse:SPLIT?n=N&seed=S`` for every seed (``splits`` must be split names);
            ``dataset_fn`` is then called as ``dataset_fn(split, episodes, world)``. ``None``:
            the splits as given.
        share_prefix: when two agents of the matrix share the pool stage (procompnav and pooled),
            the second plays each episode on from the state the first saved where that stage
            ended (``agents.prefix_cache``, under ``out/prefix-cache/PRESET/SPLIT``, removed once
            the preset and split are done): the same records, and pooled then costs about a fifth of
            procompnav instead of as much.
        **evaluate_kw: passed to :func:`procompnav.eval.runner.evaluate` (``episode_fn``, ...).

    Returns:
        The cells' summaries and the report's files.

    Raises:
        ConfigError: bad matrix (see :func:`matrix_cells`, :func:`check_matrix`), before any
            cell runs. Whatever :func:`~procompnav.eval.runner.evaluate` raises for a cell stops
            the matrix; the cells done so far are kept and resume.
    """
    from procompnav.eval.report import write_report
    from procompnav.eval.runner import evaluate

    cells = matrix_cells(agents, splits, presets, worlds)
    configs = check_matrix(presets, overrides, agents)
    firsts = {(c.split, c.world): c for c in cells}.values()  # one cell per split and world
    for cell in firsts:  # a split this matrix generates must fit, before any cell runs
        _check_generated(_cell_dataset(dataset_fn, cell, episodes))
    out = prepare_out_dir(out)
    result = MatrixResult()
    sharing = _sharing_agents(agents) if share_prefix else set()
    for i, cell in enumerate(cells, start=1):
        run_dir = cell.run_dir(out)
        logger.info("benchmark cell %d/%d: %s on %s -> %s", i, len(cells), cell.label, cell.split, run_dir)
        prefix_dir = _prefix_dir(out, cell) if cell.agent in sharing else None
        summary = evaluate(
            configs[cell.preset],
            _cell_dataset(dataset_fn, cell, episodes),
            cell.agent,
            run_dir,
            episodes=episodes,
            workers=workers,
            seed=seed,
            user=user,
            backend=backend,
            episodes_dir=episodes_dir,
            scenes_dir=scenes_dir,
            ray_address=ray_address,
            force=force,
            retry_errors=retry_errors,
            label=cell.label,
            progress=progress,
            progress_label=f"cell {i}/{len(cells)} {cell.label} {cell.split}",
            prefix_cache=prefix_dir,
            **evaluate_kw,
        )
        result.summaries.append((cell, summary))
        later = cells[i:]
        if prefix_dir is not None and not any(
            c.agent in sharing and (c.preset, c.split, c.world) == (cell.preset, cell.split, cell.world)
            for c in later
        ):
            shutil.rmtree(prefix_dir, ignore_errors=True)  # every agent sharing it has played
    if report:
        result.report_dir = out / "report"
        result.report = write_report(
            [],
            result.report_dir,
            maps=maps,
            scenes_dir=scenes_dir,
            baseline=baseline,
            intervals=intervals,
            runs=_merge_rows(cells, out),
        )
    return result
