"""Every per-episode metric of two runs over the same episodes: both means and their paired difference.

The companion of :mod:`procompnav.eval.paired` (whose table tests SR and SPL): one row per run,
split and metric, over the episodes both runs recorded (matched as there), with each run's mean,
the paired difference run - reference, each with a percentile bootstrap interval, and the
sign-flip p-value of the difference (:func:`procompnav.core.stats.paired_summary`).

Metrics (per episode; ``None`` = not recorded, which leaves the pair out, never counts as 0):

* SR, SPL: ``success``, ``spl`` (as in the paired table);
* NQ, RL, steps: ``nq``, ``rl``, ``steps`` over *all* shared episodes (an episode without a
  question has NQ 0: a paired difference needs a value on both sides, so this NQ is the paper's
  NQ times the share of episodes with interaction);
* target in pool: ``extra.pool_quality.target_in_pool`` at the first comparison trigger, over
  every episode (one that never compared counts as not in pool);
* false / pool, trigger step: candidates on no instance of the category, and the trigger step,
  over the episodes where both runs compared;
* target chosen | in final pool: among the episodes whose final ``candidates`` list holds a candidate of
  the target, the share whose selected candidate is one. Each run's own such episodes, so it is
  not paired and has no difference. (The pool quality table's "target chosen | in pool" counts
  the pool at the trigger instead; candidates added later can make the two differ.)

Records without ``extra.pool_quality`` (older ones, or agents without a pool) give ``-`` for the
pool metrics.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from procompnav.core.stats import Interval, bootstrap_mean, paired_summary
from procompnav.eval.paired import SIGN_FLIP_RESAMPLES, matched_splits
from procompnav.eval.tables import Cell, Column, Intervals, Run, Table

__all__ = ["METRICS", "PairedMetric", "chosen_in_final_pool", "paired_metrics", "table_paired_metrics"]

Value = Callable[[dict[str, Any]], float | None]


def _quality(record: dict[str, Any]) -> dict[str, Any] | None:
    q = (record.get("extra") or {}).get("pool_quality")
    return q if isinstance(q, dict) else None


def _field(key: str) -> Value:
    def value(record: dict[str, Any]) -> float | None:
        v = record.get(key)
        return None if v is None or isinstance(v, str) else float(v)

    return value


def _target_in_pool(record: dict[str, Any]) -> float | None:
    q = _quality(record)
    return None if q is None else float(bool(q.get("target_in_pool")))


def _compared(record: dict[str, Any], key: Callable[[dict[str, Any]], float]) -> float | None:
    q = _quality(record)
    return None if q is None or q.get("trigger_step") is None else key(q)


def _false_per_pool(record: dict[str, Any]) -> float | None:
    return _compared(record, lambda q: float(q["pool"]) - float(q["real"]))


def _trigger_step(record: dict[str, Any]) -> float | None:
    return _compared(record, lambda q: float(q["trigger_step"]))


@dataclass(frozen=True)
class _Metric:
    name: str  # row name
    value: Value  # per-episode value, None when not recorded or undefined
    kind: str  # Column kind of the means ("pct": a rate)
    diff_kind: str  # Column kind of the difference


# the paired metrics, in table order
METRICS: tuple[_Metric, ...] = (
    _Metric("SR", lambda r: float(bool(r.get("success"))), "pct", "dpct"),
    _Metric("SPL", lambda r: float(r.get("spl") or 0.0), "pct", "dpct"),
    _Metric("NQ (all episodes)", _field("nq"), "num2", "dnum2"),
    _Metric("RL", _field("rl"), "num", "dnum"),
    _Metric("Steps", _field("steps"), "num", "dnum"),
    _Metric("Target in pool", _target_in_pool, "pct", "dpct"),
    _Metric("False / pool (both compared)", _false_per_pool, "num2", "dnum2"),
    _Metric("Trigger step (both compared)", _trigger_step, "num", "dnum"),
)
CHOSEN_NAME = "Target chosen | in final pool (not paired)"


def chosen_in_final_pool(record: dict[str, Any]) -> float | None:
    """1.0/0.0: the selected candidate is the target's, for an episode whose final pool holds it.

    Returns:
        None when the final candidates hold no candidate of the target, or when the record does
        not say which candidates are the target's (no ``candidates`` or no ``is_target``).

    Example:
        >>> rec = {"selected_candidate": 2, "candidates": [{"id": 1, "is_target": True},
        ...                                                 {"id": 2, "is_target": False}]}
        >>> chosen_in_final_pool(rec), chosen_in_final_pool({"candidates": []})
        (0.0, None)
    """
    cands = record.get("candidates")
    if not isinstance(cands, list) or any("is_target" not in c for c in cands):
        return None
    targets = {c.get("id") for c in cands if c.get("is_target")}
    if not targets:
        return None
    return float(record.get("selected_candidate") in targets)


@dataclass(frozen=True)
class PairedMetric:
    """One metric of a run and the reference on one split's shared episodes.

    Attributes:
        label: the compared run.
        reference: the reference run.
        split: the split.
        metric: the metric's row name (module docstring).
        kind: how its means print (a :class:`~procompnav.eval.tables.Column` kind).
        diff_kind: how its difference prints.
        run: the run's mean with its interval (``n``: the episodes it rests on).
        ref: the reference's mean with its interval.
        diff: run - reference over the complete pairs, None when the metric is not paired.
        p: sign-flip p-value of ``diff`` (NaN when not paired).
    """

    label: str
    reference: str
    split: str
    metric: str
    kind: str
    diff_kind: str
    run: Interval
    ref: Interval
    diff: Interval | None
    p: float


def paired_metrics(
    runs: Sequence[Run], baseline: str | None = None, ci: Intervals | None = None
) -> tuple[list[PairedMetric], list[str]]:
    """Every metric of :data:`METRICS` (and "target chosen | in final pool") of every run against the reference.

    Args:
        runs: labelled runs (:func:`procompnav.eval.report.load_runs`).
        baseline: the reference run's label (default: the first run).
        ci: interval settings (default :class:`~procompnav.eval.tables.Intervals`); every
            interval uses its seed.

    Returns:
        (rows, notes): the rows per run, split and metric, and the notes of
        :func:`procompnav.eval.paired.matched_splits`.

    Raises:
        EvaluationError: ``baseline`` is not one of the runs' labels.
    """
    ci = ci or Intervals()
    matches, notes = matched_splits(runs, baseline)

    def own(records: list[dict[str, Any]]) -> Interval:
        values = [v for r in records if (v := chosen_in_final_pool(r)) is not None]
        return bootstrap_mean(values, resamples=ci.resamples, level=ci.level, seed=ci.seed)

    rows: list[PairedMetric] = []
    for m in matches:
        names = {"label": m.run.label, "reference": m.ref.label, "split": m.split}
        for metric in METRICS:
            s = paired_summary(
                [metric.value(mine) for mine, _ in m.pairs],
                [metric.value(theirs) for _, theirs in m.pairs],
                resamples=ci.resamples,
                level=ci.level,
                seed=ci.seed,
                sign_flip_resamples=SIGN_FLIP_RESAMPLES,
            )
            rows.append(
                PairedMetric(
                    **names,
                    metric=metric.name,
                    kind=metric.kind,
                    diff_kind=metric.diff_kind,
                    run=s.a,
                    ref=s.b,
                    diff=s.diff,
                    p=s.p if s.diff.n else math.nan,
                )
            )
        rows.append(
            PairedMetric(
                **names,
                metric=CHOSEN_NAME,
                kind="pct",
                diff_kind="dpct",
                run=own([mine for mine, _ in m.pairs]),
                ref=own([theirs for _, theirs in m.pairs]),
                diff=None,
                p=math.nan,
            )
        )
    return rows, notes


def table_paired_metrics(rows: Sequence[PairedMetric]) -> Table:
    """The rows of :func:`paired_metrics` as a table: one row per run, split and metric.

    Columns: reference, split, metric, the run's mean [CI] (n), the reference's, Δ [CI] (n) and
    its sign-flip p. CSV: fractions for rates, ``run_n``/``ref_n``/``n`` the sample sizes.
    """
    cols = [
        Column("", "Reference", "reference", "text"),
        Column("", "Split", "split", "text"),
        Column("", "Metric", "metric", "text"),
        Column("", "run", "run", "num", n_key="run_n"),
        Column("", "ref", "ref", "num", n_key="ref_n"),
        Column("", "Δ", "diff", "dnum", n_key="n"),
        Column("", "sign-flip p", "p", "p"),
    ]
    table_rows = [
        (
            r.label,
            [
                r.reference,
                r.split,
                r.metric,
                Cell(r.run, r.kind),
                Cell(r.ref, r.kind),
                Cell(r.diff, r.diff_kind),
                r.p,
            ],
        )
        for r in rows
    ]
    return Table("Paired metrics against the reference (same episodes)", "Run", cols, table_rows)
