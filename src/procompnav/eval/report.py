"""Build a report (tables, plots, per-episode maps) from run directories' records, never re-running.

Output directory layout::

    tables.md                       all tables, Markdown
    table1_user_burden.{csv,tex}    paper Table 1 layout (SR, RL, NQ per split and strategy)
    table2_main.{csv,tex}           paper Table 2 layout (SR, SPL per split and method)
    table3_ablation.{csv,tex}       paper Table 3 / App. G-H layout (SR, SPL, NQ, RL, steps)
    table4_textnav.{csv,tex}        paper Table 4 layout (SR, SPL per method), when TextNav records exist
    table_cost.{csv,tex}            paper App. I layout: per-episode seconds by component
    paired.{md,csv,tex}             each run against the reference on the same episodes: ΔSR,
                                    ΔSPL and SPL run / ref with house-level paired intervals,
                                    McNemar (episode-level) and house-level sign-flip p
                                    (paired.md also holds paired_metrics; eval/paired.py)
    paired_metrics.{csv,tex}        the same pairs, one row per metric: SR, SPL, NQ, RL, steps,
                                    target in pool, false / pool, trigger step (both means and
                                    the paired difference with intervals), target chosen | in final pool
    table_worlds.{csv,tex}          runs over several ProcHouse worlds (dataset seeds): each world,
                                    the pooled estimate and the spread between worlds (eval/world_tables.py)
    table_worlds_paired.{csv,tex}   the same for the paired differences (also in paired.md)
    table_pool_quality.{csv,tex}    the pool at the comparison trigger (eval/pool_tables.py)
    table_target_stage.{csv,tex}    where the target was at that trigger (records with target_stage)
    termination_steps.png           paper Fig. 4: termination-step histogram + cumulative successes
    sr_vs_rl.png                    SR against RL per method and split
    target_stages.png               table_target_stage as stacked bars, one per run
    maps/<label>/<episode>.png      top-down map with trajectory, candidates, goal and dialogue
    index.html                      all of it as one browsable page (eval.html_report), offline
"""

from __future__ import annotations

import dataclasses
import logging
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from procompnav.errors import ConfigError, EvaluationError, ProCompNavError
from procompnav.eval.config import EvalConfig
from procompnav.eval.html_report import INDEX_FILE, write_html_report
from procompnav.eval.metrics import aggregate, houses_of
from procompnav.eval.paired import paired_report
from procompnav.eval.plots import plot_sr_vs_rl, plot_target_stages, plot_termination_histogram
from procompnav.eval.pool_tables import (
    has_pool_quality,
    has_target_stage,
    table_pool_quality,
    table_target_stage,
)
from procompnav.eval.records import RECORDS_FILE, read_records, record_key
from procompnav.eval.rundir import (
    CONFIG_FILE,
    RUN_FILE,
    check_run_records,
    identity_diff,
    prepare_out_dir,
    read_run_meta,
)
from procompnav.eval.tables import (
    Intervals,
    Run,
    Table,
    coin_runs,
    is_textnav,
    table_ablation,
    table_cost,
    table_main,
    table_textnav,
    table_user_burden,
)
from procompnav.eval.untrusted import inside, markdown_text, warn_outside
from procompnav.eval.world_tables import has_worlds, table_worlds, table_worlds_paired
from procompnav.eval.worlds import world_of_spec

__all__ = ["load_runs", "render_tables", "run_eval_config", "write_report"]

logger = logging.getLogger(__name__)


def load_runs(run_dirs: Sequence[str | Path], labels: Sequence[str] | None = None) -> list[Run]:
    """Read run directories into labelled runs; dirs sharing a label must be shards of one run.

    A label is taken from ``labels`` (one per dir), else from the run's ``run.json`` (set by
    ``procompnav eval`` from the agent, preset and overrides), else the directory name. Dirs with
    one label are merged only when their ``run.json`` identities (agent, seed, dataset, config,
    user) are equal, i.e. when they are ``--shard`` parts (or copies) of one run, or when they
    differ only in the dataset and hold disjoint splits (one method's runs on Val Seen and Val
    Unseen, one row of Table 2) or other ProcHouse worlds with no episode in common (one method
    on ``prochouse:SPLIT?seed=S`` for several S: ``Run.worlds`` keeps each episode's world);
    an episode in two of them counts once, as in :func:`~procompnav.eval.records.read_records`.

    Raises:
        EvaluationError: a directory has no ``episodes.jsonl``, or holds records of several runs
            (:func:`~procompnav.eval.rundir.check_run_records`); ``labels`` has the wrong length;
            two different runs share a label (the message names the differing fields).
    """
    if labels is not None and len(labels) != len(run_dirs):
        raise EvaluationError(f"--labels needs one label per run dir ({len(run_dirs)}), got {len(labels)}")
    runs: dict[str, Run] = {}
    identities: dict[str, dict[str, Any]] = {}
    for i, d in enumerate(run_dirs):
        path = Path(d)
        if not (path / RECORDS_FILE).exists():
            raise EvaluationError(f"{path} is not a run directory (no {RECORDS_FILE})")
        if not inside(path, path / RECORDS_FILE):
            raise EvaluationError(
                f"{path / RECORDS_FILE} is a link to {(path / RECORDS_FILE).resolve()}, outside the run "
                "directory; a report reads only files inside it: copy the file into the run directory"
            )
        meta = _run_meta(path)
        identity = meta.get("identity", {})
        records = read_records(path)
        check_run_records(path, records, meta)  # one run per dir: records of another are refused
        agent = str(identity.get("agent") or (records[0].get("agent") if records else "") or "")
        label = labels[i] if labels is not None else str(meta.get("label") or path.name)
        if label in runs:
            run = runs[label]
            diffs = identity_diff(identities[label], identity)
            if diffs and _other_episodes_only(identities[label], identity, run, records):
                diffs = []  # one method on another split or world: one row
            if diffs:
                shown = "; ".join(diffs[:3]) + ("; ..." if len(diffs) > 3 else "")
                raise EvaluationError(
                    f"{run.dirs[0]} and {path} are different runs ({shown}) but share the label "
                    f"{label!r}; a report merges only the --shard parts of one run. Give each run "
                    "its own label: --labels NAME1 NAME2 ... (one per RUN_DIR)"
                )
            keys = {(r.get("split"), record_key(r)) for r in run.records}
            run.records += [r for r in records if (r.get("split"), record_key(r)) not in keys]
            run.dirs.append(str(path))
        else:
            runs[label] = run = Run(label=label, agent=agent, records=list(records), dirs=[str(path)])
            identities[label] = identity
        world = world_of_spec(identity.get("dataset"))
        if world is not None:
            run.worlds.update({str(r["episode_id"]): world for r in records if "episode_id" in r})
    return list(runs.values())


def _run_meta(run_dir: Path) -> dict[str, Any]:
    """The run's ``run.json``, unless it is a link out of the run dir (then ``{}``, with a warning)."""
    if (run_dir / RUN_FILE).exists() and not inside(run_dir, run_dir / RUN_FILE):
        warn_outside(run_dir, run_dir / RUN_FILE)
        return {}
    return read_run_meta(run_dir)


# identity fields that name the episodes rather than the method: one label may span splits
_DATASET_FIELDS = ("dataset", "episodes_dir")


def _other_episodes_only(
    first: dict[str, Any], other: dict[str, Any], run: Run, records: Sequence[Any]
) -> bool:
    """Whether a run dir is the same method as ``run`` on other splits or on other worlds.

    Other splits: Table 2's Val Seen | Val Unseen. Other worlds: a matrix over world seeds; the
    dir's ProcHouse world holds none of ``run``'s episodes of the splits they share.
    """
    same_method = not identity_diff(
        {k: v for k, v in first.items() if k not in _DATASET_FIELDS},
        {k: v for k, v in other.items() if k not in _DATASET_FIELDS},
    )
    splits_now = {r.get("split") for r in records}
    shared = {r.get("split") for r in run.records} & splits_now
    if not (same_method and splits_now):
        return False
    if not shared:
        return True
    world = world_of_spec(other.get("dataset"))
    before = [r for r in run.records if r.get("split") in shared]
    worlds_before = {run.worlds.get(str(r.get("episode_id"))) for r in before}
    ids_before = {(r.get("split"), r.get("episode_id")) for r in before}
    return (
        world is not None
        and None not in worlds_before
        and world not in worlds_before
        and not any((r.get("split"), r.get("episode_id")) in ids_before for r in records)
    )


def _saved_config(run: Run) -> tuple[Path | None, dict[str, Any]]:
    """The run's saved ``config.yaml`` (the first of its dirs that has one) and its content."""
    from procompnav.cfg import load_yaml

    for d in run.dirs:
        path = Path(d) / CONFIG_FILE
        if path.exists() and not inside(d, path):
            warn_outside(d, path)
            continue
        if path.exists():
            try:
                data = load_yaml(path)
            except ProCompNavError as exc:  # unreadable: the report falls back to defaults
                logger.warning("%s: cannot read it (%s); using default settings for this run", path, exc)
                return path, {}
            return path, data if isinstance(data, dict) else {}
    return None, {}


def _house_config(run: Run) -> Any:
    """The run's ProcHouse house config (from its ``config.yaml``), to regenerate its houses."""
    from procompnav.cfg import from_dict
    from procompnav.sim.prochouse.config import HouseConfig

    path, data = _saved_config(run)
    if path is None:
        return None
    try:
        return from_dict(HouseConfig, (data.get("sim") or {}).get("house", {}))
    except ProCompNavError as exc:  # an older config: fall back to the defaults
        logger.info("%s: cannot read sim.house (%s); using defaults", path, exc)
    return None


def run_eval_config(run: Run) -> EvalConfig:
    """The ``eval`` section the run was made with (its ``config.yaml``), else the defaults.

    Only the fields this version knows are read, so a config written by another version still
    gives its ``maps_limit`` and ``step_bin``; an invalid value falls back to the defaults.
    """
    from procompnav.cfg import from_dict

    path, data = _saved_config(run)
    section = data.get("eval") or {}
    if not isinstance(section, dict):
        section = {}
    known = {f.name for f in dataclasses.fields(EvalConfig)}
    try:
        return from_dict(EvalConfig, {k: v for k, v in section.items() if k in known})
    except ProCompNavError as exc:
        logger.warning("%s: invalid eval section (%s); using the default eval settings", path, exc)
        return EvalConfig()


def render_tables(runs: Sequence[Run], ci: Intervals | None = None) -> dict[str, Table]:
    """The report's tables by file stem (CoIN tables from CoIN records; Table 4 if any TextNav).

    SR, SPL, NQ and RL cells carry bootstrap intervals made with ``ci`` (default :class:`Intervals`).
    """
    ci = ci or Intervals()
    coin = coin_runs(runs)
    tables: dict[str, Table] = {}
    if coin:
        tables["table1_user_burden"] = table_user_burden(coin, ci)
        tables["table2_main"] = table_main(coin, ci)
        tables["table3_ablation"] = table_ablation(coin, ci)
    if any(is_textnav(r) for run in runs for r in run.records):
        tables["table4_textnav"] = table_textnav(runs, ci)
    tables["table_cost"] = table_cost(runs)
    if has_pool_quality(runs):
        tables["table_pool_quality"] = table_pool_quality(runs, ci)
    if has_target_stage(runs):
        tables["table_target_stage"] = table_target_stage(runs)
    if has_worlds(runs):
        tables["table_worlds"] = table_worlds(runs, ci)
    return tables


def _house_count(run: Run) -> str:
    """``20 houses`` (distinct ``scene_id``), or a note that records without one resample episodes."""
    houses = houses_of(run.records)
    if houses is None:
        return "houses unknown (records without scene_id: intervals resample episodes)"
    count = len(set(houses))
    return f"{count} house" if count == 1 else f"{count} houses"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "run"


def write_report(
    run_dirs: Sequence[str | Path],
    out_dir: str | Path,
    labels: Sequence[str] | None = None,
    maps: int | None = None,
    step_bin: int | None = None,
    scenes_dir: str | Path | None = None,
    baseline: str | None = None,
    intervals: Intervals | None = None,
    runs: Sequence[Run] | None = None,
) -> dict[str, Path]:
    """Write tables (Markdown, CSV, LaTeX), plots and up to ``maps`` per-episode maps per run.

    Args:
        run_dirs: run directories written by :func:`procompnav.eval.runner.evaluate`.
        out_dir: where the report goes (created).
        labels: one display label per run dir (default: from each run's ``run.json``).
        maps: per-episode maps to draw per run (0: none); ``None``: each run's own
            ``eval.maps_limit`` from its saved ``config.yaml`` (default 20).
        step_bin: termination histogram bin width in steps; ``None``: ``eval.step_bin`` of the
            first run's saved config (default 100, paper Fig. 4). The histogram is shared, so
            runs saved with different values get the first one's, with a warning.
        scenes_dir: where ProcHouse scene files are (map backgrounds); by default houses are
            regenerated from their scene id with each run's ``sim.house`` config.
        baseline: label of the reference run of ``paired.*`` (default: the first run).
        intervals: bootstrap settings of every interval (default :class:`Intervals`: 95 %,
            2000 resamples, seed 0).
        runs: already labelled runs to report instead of reading ``run_dirs`` (e.g. the cells
            of a benchmark matrix merged by :func:`procompnav.eval.benchmark.run_matrix`).

    Returns:
        Written files by name.

    Raises:
        ConfigError: ``maps < 0`` or ``step_bin < 1``.
        EvaluationError: see :func:`load_runs`; ``baseline`` is not a run label.
        OutputError: ``out_dir`` is empty, a file or cannot be written.
    """
    if maps is not None and maps < 0:
        raise ConfigError(f"maps={maps} must be >= 0 (0: no per-episode maps)")
    if step_bin is not None and step_bin < 1:
        raise ConfigError(f"step_bin={step_bin} must be >= 1 step")
    runs = list(runs) if runs is not None else load_runs(run_dirs, labels)
    saved = {run.label: run_eval_config(run) for run in runs}
    if step_bin is None:
        bins = {saved[run.label].step_bin for run in runs}
        step_bin = saved[runs[0].label].step_bin if runs else EvalConfig().step_bin
        if len(bins) > 1:
            logger.warning(
                "the runs were saved with different eval.step_bin %s; using %d (pass step_bin to choose)",
                sorted(bins),
                step_bin,
            )
    out = prepare_out_dir(out_dir)  # a file, '' or a read-only place: one error, nothing written
    files: dict[str, Path] = {}
    ci = intervals or Intervals()
    tables = render_tables(runs, ci)
    md = ["# ProCompNav evaluation report", "", f"Cells: {ci.describe()}.", ""]
    for run in runs:
        m = aggregate(run.records)
        md.append(
            f"- **{markdown_text(run.label)}** ({markdown_text(run.agent)}): {m['episodes']} episodes in "
            f"{_house_count(run)}, {m['errors']} errored, distractor SR {100 * m['distractor_sr']:.1f}, from "
            f"{markdown_text(', '.join(run.dirs))}"
        )
    md.append("")
    for stem, table in tables.items():
        md += [table.to_markdown()]
        for ext, text in (("csv", table.to_csv()), ("tex", table.to_latex())):
            path = out / f"{stem}.{ext}"
            path.write_text(text, encoding="utf-8")
            files[f"{stem}.{ext}"] = path
    if len(runs) > 1:
        text, paired, per_metric = paired_report(runs, baseline, ci)
        if has_worlds(runs):
            worlds = table_worlds_paired(runs, baseline, ci)
            text += "\n" + worlds.to_markdown()
            for ext, body in (("csv", worlds.to_csv()), ("tex", worlds.to_latex())):
                files[f"table_worlds_paired.{ext}"] = out / f"table_worlds_paired.{ext}"
                files[f"table_worlds_paired.{ext}"].write_text(body, encoding="utf-8")
        md += [text]
        for ext, body in (("md", text), ("csv", paired.to_csv()), ("tex", paired.to_latex())):
            files[f"paired.{ext}"] = out / f"paired.{ext}"
            files[f"paired.{ext}"].write_text(body, encoding="utf-8")
        for ext, body in (("csv", per_metric.to_csv()), ("tex", per_metric.to_latex())):
            files[f"paired_metrics.{ext}"] = out / f"paired_metrics.{ext}"
            files[f"paired_metrics.{ext}"].write_text(body, encoding="utf-8")
    files["tables.md"] = out / "tables.md"
    files["tables.md"].write_text("\n".join(md), encoding="utf-8")
    files["termination_steps.png"] = plot_termination_histogram(runs, out / "termination_steps.png", step_bin)
    files["sr_vs_rl.png"] = plot_sr_vs_rl(runs, out / "sr_vs_rl.png")
    if has_target_stage(runs):
        files["target_stages.png"] = plot_target_stages(runs, out / "target_stages.png")
    limits = {run.label: saved[run.label].maps_limit if maps is None else maps for run in runs}
    if any(limits.values()):
        from procompnav.eval.viz import draw_episode_map, episode_background

        backgrounds: dict[tuple[str, str], Any] = {}
        for run in runs:
            if limits[run.label] <= 0:
                continue
            folder = out / "maps" / _slug(run.label)
            folder.mkdir(parents=True, exist_ok=True)
            house_cfg = _house_config(run)
            for rec in run.records[: limits[run.label]]:
                key = (repr(house_cfg), str(rec.get("scene_id", "")))
                if key not in backgrounds:
                    backgrounds[key] = episode_background(rec, house_cfg, scenes_dir)
                bg = backgrounds[key]
                name = f"maps/{_slug(run.label)}/{_slug(str(rec['episode_id']))}.png"
                files[name] = draw_episode_map(rec, out / name, bg)
    files[INDEX_FILE] = write_html_report(out, runs, tables, files)
    return files
