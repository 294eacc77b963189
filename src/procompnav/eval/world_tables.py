"""Runs over several ProcHouse worlds: each world, the pooled estimate and the spread between worlds.

A world is the generator seed of a ProcHouse dataset (:mod:`procompnav.eval.worlds`);
``Run.worlds`` says which world each episode came from (``load_runs`` reads it from each run
dir's dataset, ``benchmark --worlds`` from its cells). When some run holds episodes of two or
more worlds the report adds:

* :func:`table_worlds`: per run and split, SR and SPL in each world, pooled over all worlds, and
  the spread (max - min of the worlds' values);
* :func:`table_worlds_paired`: per run against the reference on the same episodes, ΔSR, ΔSPL and
  SPL run / ref in each world and pooled, and the spread of ΔSR and ΔSPL.

Every interval resamples houses. The pooled one resamples the houses of all worlds together: two
worlds share no house, and each house is an independent draw of the one generator, so a pooled
interval is the one of a larger world. A row "all" pools the splits when there are several (a
house in two splits of one world is one cluster).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from procompnav.eval.paired import MatchedSplit, PairedComparison, compare_pairs, matched_splits
from procompnav.eval.tables import Column, Intervals, Run, Table, split_title

__all__ = ["has_worlds", "table_worlds", "table_worlds_paired", "world_seeds"]

ALL_SPLITS = "all"


def _worlds_of(run: Run) -> list[int]:
    return sorted({w for r in run.records if (w := run.worlds.get(str(r.get("episode_id")))) is not None})


def world_seeds(runs: Sequence[Run]) -> list[int]:
    """Every world some run's records come from, in ascending order."""
    return sorted({w for run in runs for w in _worlds_of(run)})


def has_worlds(runs: Sequence[Run]) -> bool:
    """Whether some run holds episodes of two or more worlds."""
    return any(len(_worlds_of(run)) > 1 for run in runs)


def _in_world(run: Run, world: int | None) -> Run:
    """The run's episodes of one world (``None``: all of them)."""
    if world is None:
        return run
    records = [r for r in run.records if run.worlds.get(str(r.get("episode_id"))) == world]
    return Run(run.label, run.agent, records, run.dirs, run.worlds)


def _in_split(run: Run, split: str) -> list[dict[str, Any]]:
    return run.records if split == ALL_SPLITS else run.subset(split)


def _split_rows(runs: Sequence[Run]) -> list[str]:
    splits: list[str] = []
    for run in runs:
        splits += [s for s in run.splits() if s not in splits]
    return [*splits, ALL_SPLITS] if len(splits) > 1 else splits


def _spread(values: Sequence[float]) -> float:
    finite = [v for v in values if v == v]  # NaN: a world without episodes of that row
    return max(finite) - min(finite) if len(finite) > 1 else float("nan")


def table_worlds(runs: Sequence[Run], ci: Intervals | None = None) -> Table:
    """One row per run and split: SR and SPL per world, pooled, and their spread (module docstring)."""
    ci = ci or Intervals()
    seeds = world_seeds(runs)
    cols = [Column("", "Split", "split", "text")]
    for w in seeds:
        cols += [
            Column(f"World {w}", "SR", f"w{w}_sr", "pct", "up", n_key=f"w{w}_n"),
            Column(f"World {w}", "SPL", f"w{w}_spl", "pct", "up", n_key=f"w{w}_n"),
        ]
    cols += [
        Column("Pooled", "SR", "sr", "pct", "up", n_key="n"),
        Column("Pooled", "SPL", "spl", "pct", "up", n_key="n"),
        Column("Spread (max - min)", "SR", "sr_spread", "pct"),
        Column("Spread (max - min)", "SPL", "spl_spread", "pct"),
    ]
    rows = []
    for run in runs:
        for split in _split_rows([run]):
            per_world = [ci.of(_in_split(_in_world(run, w), split)) for w in seeds]
            pooled = ci.of(_in_split(run, split))
            values: list[Any] = [split_title(split) if split != ALL_SPLITS else "All"]
            for m in per_world:
                values += [m["sr"], m["spl"]]
            values += [pooled["sr"], pooled["spl"]]
            values += [_spread([m[k].estimate for m in per_world]) for k in ("sr", "spl")]
            rows.append((run.label, values))
    return Table("Each world, pooled, and the spread between worlds", "Method", cols, rows)


def _all_splits(matches: Sequence[MatchedSplit]) -> list[MatchedSplit]:
    """One match per run over all its splits (the pairs of every split), for the "all" rows."""
    by_run: dict[str, MatchedSplit] = {}
    for m in matches:
        if m.run.label in by_run:
            by_run[m.run.label].pairs.extend(m.pairs)
        else:
            by_run[m.run.label] = MatchedSplit(m.run, m.ref, ALL_SPLITS, list(m.pairs))
    return list(by_run.values())


def _comparisons(
    runs: Sequence[Run], baseline: str | None, ci: Intervals
) -> dict[tuple[str, str], PairedComparison]:
    matches, _ = matched_splits(runs, baseline)
    if len({m.split for m in matches}) > 1:
        matches = [*matches, *_all_splits(matches)]
    return {(m.run.label, m.split): compare_pairs(m, ci) for m in matches}


def table_worlds_paired(
    runs: Sequence[Run], baseline: str | None = None, ci: Intervals | None = None
) -> Table:
    """One row per run and split against the reference: ΔSR, ΔSPL, SPL ratio per world and pooled.

    Raises:
        EvaluationError: ``baseline`` is not one of the runs' labels.
    """
    ci = ci or Intervals()
    seeds = world_seeds(runs)
    per_world = {w: _comparisons([_in_world(r, w) for r in runs], baseline, ci) for w in seeds}
    pooled = _comparisons(runs, baseline, ci)
    cols = [Column("", "Reference", "reference", "text"), Column("", "Split", "split", "text")]
    for w in seeds:
        cols += [
            Column(f"World {w}", "ΔSR", f"w{w}_sr_diff", "dpct", n_key=f"w{w}_n"),
            Column(f"World {w}", "ΔSPL", f"w{w}_spl_diff", "dpct", n_key=f"w{w}_n"),
            Column(f"World {w}", "SPL run / ref", f"w{w}_spl_ratio", "ratio", n_key=f"w{w}_n"),
        ]
    cols += [
        Column("Pooled", "ΔSR", "sr_diff", "dpct", n_key="n"),
        Column("Pooled", "ΔSPL", "spl_diff", "dpct", n_key="n"),
        Column("Pooled", "SPL run / ref", "spl_ratio", "ratio", n_key="n"),
        Column("Spread (max - min)", "ΔSR", "sr_diff_spread", "pct"),
        Column("Spread (max - min)", "ΔSPL", "spl_diff_spread", "pct"),
    ]
    rows = []
    for (label, split), both in pooled.items():
        worlds = [per_world[w].get((label, split)) for w in seeds]
        values: list[Any] = [both.reference, split_title(split) if split != ALL_SPLITS else "All"]
        for c in worlds:
            values += [None, None, None] if c is None else [c.sr_diff, c.spl_diff, c.spl_ratio]
        values += [both.sr_diff, both.spl_diff, both.spl_ratio]
        for key in ("sr_diff", "spl_diff"):
            values.append(_spread([getattr(c, key).estimate for c in worlds if c is not None]))
        rows.append((label, values))
    return Table("Paired against the reference: each world, pooled, and the spread", "Run", cols, rows)
