"""Pool quality table: what the comparison pool held when comparing started (records' ground truth).

Reads ``extra.pool_quality`` of each record (written by ``agents.episode.pool_quality``): the
candidates counted at the first trigger and their ground-truth instances. Per run:

* trigger step: mean step of the first trigger, over episodes that compared;
* target in pool: share of those episodes whose counted pool held a candidate of the target;
* pool, false / pool: mean counted candidates, and those on no instance of the category;
* precision: candidates on an instance of the category / candidates (pooled over episodes);
* recall: distinct instances in the pool / instances of the category seen by the trigger;
* target chosen | in pool: share of the target-in-pool episodes whose selected candidate is the
  target (the comparison stage's own accuracy); SR | in pool likewise for success.

Every number but the count of compared episodes comes with its 95 % interval, resampling houses
(``scene_id``; :class:`~procompnav.eval.tables.Intervals`): means over the episodes that qualify,
and precision and recall as pooled ratios (a drawn house brings its candidates and instances).

``table_target_stage`` says where the target was at the first trigger when it was not in the pool
(``pool_quality.target_stage``, records since it was added): rejected by the category check,
waiting for evidence, in view but on no candidate, or not yet seen; each a share of the episodes
that compared, so a row sums to 100 %.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from procompnav.agents.record import TARGET_STAGES
from procompnav.core.stats import Interval
from procompnav.eval.metrics import houses_of
from procompnav.eval.tables import Column, Intervals, Run, Table, split_title

__all__ = [
    "STAGE_TITLES",
    "has_pool_quality",
    "has_target_stage",
    "pool_quality_intervals",
    "pool_quality_summary",
    "table_pool_quality",
    "table_target_stage",
    "target_stage_summary",
]


def has_pool_quality(runs: Sequence[Run]) -> bool:
    """Whether any record carries ``extra.pool_quality`` (older records do not)."""
    return any(_quality(r) is not None for run in runs for r in run.records)


def _quality(record: dict[str, Any]) -> dict[str, Any] | None:
    q = (record.get("extra") or {}).get("pool_quality")
    return q if isinstance(q, dict) else None


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values) if values else math.nan


def _ratio(num: float, den: float) -> float:
    return num / den if den else math.nan


def pool_quality_summary(records: Sequence[dict[str, Any]]) -> dict[str, float]:
    """The table's numbers for one set of records (NaN where no episode qualifies)."""
    qs = [(r, q) for r in records if (q := _quality(r)) is not None]
    compared = [(r, q) for r, q in qs if q.get("trigger_step") is not None]
    in_pool = [(r, q) for r, q in compared if q.get("target_in_pool")]
    pool = sum(int(q["pool"]) for _, q in compared)
    real = sum(int(q["real"]) for _, q in compared)
    seen = sum(int(q.get("seen_at_trigger") or 0) for _, q in compared)
    return {
        "episodes": float(len(qs)),
        "compared": float(len(compared)),
        "trigger_step": _mean([float(q["trigger_step"]) for _, q in compared]),
        "target_in_pool": _ratio(len(in_pool), len(compared)),
        "pool": _mean([float(q["pool"]) for _, q in compared]),
        "false_per_pool": _mean([float(q["pool"]) - float(q["real"]) for _, q in compared]),
        "precision": _ratio(real, pool),
        "recall": _ratio(sum(int(q["instances"]) for _, q in compared), seen),
        "chosen_given_in_pool": _mean([float(bool(q.get("selected_is_target"))) for _, q in in_pool]),
        "sr_given_in_pool": _mean([float(bool(r.get("success"))) for r, _ in in_pool]),
    }


# (record, its pool_quality) of one episode
_Quality = tuple[dict[str, Any], dict[str, Any]]


def pool_quality_intervals(
    records: Sequence[dict[str, Any]], ci: Intervals | None = None
) -> dict[str, Interval]:
    """:func:`pool_quality_summary`'s numbers (but the counts) with their intervals over houses.

    Each is an :class:`~procompnav.core.stats.Interval` whose ``n`` is the episodes it rests on
    (compared, or target in pool) and ``clusters`` their houses; precision and recall are ratios
    of sums, resampled with their houses.
    """
    ci = ci or Intervals()
    recs = sorted(records, key=lambda r: (str(r.get("split", "")), str(r.get("episode_id", ""))))
    compared = [(r, q) for r in recs if (q := _quality(r)) is not None and q.get("trigger_step") is not None]
    in_pool = [(r, q) for r, q in compared if q.get("target_in_pool")]

    def mean(rows: list[_Quality], value: Any, den: Any = None) -> Interval:
        houses = houses_of([r for r, _ in rows])
        nums = [float(value(r, q)) for r, q in rows]
        return ci.mean(nums, houses, None if den is None else [float(den(r, q)) for r, q in rows])

    prior = [(r, q) for r, q in compared if "target_compared" in q]
    return {
        "trigger_step": mean(compared, lambda r, q: q["trigger_step"]),
        "target_in_pool": mean(compared, lambda r, q: bool(q.get("target_in_pool"))),
        "pool": mean(compared, lambda r, q: q["pool"]),
        "false_per_pool": mean(compared, lambda r, q: float(q["pool"]) - float(q["real"])),
        "precision": mean(compared, lambda r, q: q["real"], lambda r, q: q["pool"]),
        "recall": mean(compared, lambda r, q: q["instances"], lambda r, q: q.get("seen_at_trigger") or 0),
        "target_compared": mean(prior, lambda r, q: bool(q["target_compared"])),
        "false_per_compared": mean(
            [(r, q) for r, q in compared if "compared" in q],
            lambda r, q: float(q["compared"]) - float(q["compared_real"]),
        ),
        "chosen_given_in_pool": mean(in_pool, lambda r, q: bool(q.get("selected_is_target"))),
        "sr_given_in_pool": mean(in_pool, lambda r, q: bool(r.get("success"))),
    }


def table_pool_quality(runs: Sequence[Run], ci: Intervals | None = None) -> Table:
    """One row per run: the pool at the first trigger against ground truth (module docstring).

    Cells but "Compared" are intervals over houses (``ci``, default :class:`Intervals`).
    """
    cols = [
        Column("", "Compared", "compared", "int"),
        Column("", "Trigger step", "trigger_step", "num", n_key="compared_n"),
        Column("", "Target in pool (compared)", "target_in_pool", "pct", "up", n_key="compared_n"),
        Column("", "Pool", "pool", "num2", n_key="compared_n"),
        Column("", "False / pool", "false_per_pool", "num2", "down", n_key="compared_n"),
        Column("", "Precision", "precision", "pct", "up", n_key="compared_n"),
        Column("", "Recall", "recall", "pct", "up", n_key="compared_n"),
        Column("", "Target chosen | in pool", "chosen_given_in_pool", "pct", "up", n_key="in_pool_n"),
        Column("", "SR | in pool", "sr_given_in_pool", "pct", "up", n_key="in_pool_n"),
    ]
    rows = []
    for run in runs:
        s = pool_quality_summary(run.records)
        ivs = pool_quality_intervals(run.records, ci)
        rows.append((run.label, [ivs[c.key] if c.n_key else s[c.key] for c in cols]))
    return Table(f"Pool quality at the comparison trigger ({_splits(runs)})", "Method", cols, rows)


def _splits(runs: Sequence[Run]) -> str:
    """The splits of the runs' records, for a table title."""
    splits = sorted({str(r.get("split", "")) for run in runs for r in run.records})
    return ", ".join(split_title(s) for s in splits) or "no episodes"


#: each TARGET_STAGES entry as a column or legend title
STAGE_TITLES = {
    "in_pool": "In pool",
    "rejected": "Rejected by the check",
    "pending": "Waiting for evidence",
    "seen_not_detected": "Seen, no candidate",
    "not_seen": "Not seen yet",
}


def has_target_stage(runs: Sequence[Run]) -> bool:
    """Whether any record says where its target was at the trigger (``pool_quality.target_stage``)."""
    return any((_quality(r) or {}).get("target_stage") is not None for run in runs for r in run.records)


def target_stage_summary(records: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Share of the compared episodes in each of ``TARGET_STAGES`` (NaN when none tells)."""
    stages = [
        str(q["target_stage"])
        for r in records
        if (q := _quality(r)) is not None and q.get("trigger_step") is not None and q.get("target_stage")
    ]
    out = {stage: _ratio(stages.count(stage), len(stages)) for stage in TARGET_STAGES}
    out["episodes"] = float(len(stages))
    return out


def table_target_stage(runs: Sequence[Run]) -> Table:
    """One row per run: where the target was at the first trigger (module docstring)."""
    cols = [Column("", "Compared", "episodes", "int")]
    cols += [
        Column("", STAGE_TITLES[stage], stage, "pct", "up" if stage == "in_pool" else "down")
        for stage in TARGET_STAGES
    ]
    rows = []
    for run in runs:
        s = target_stage_summary(run.records)
        rows.append((run.label, [s[c.key] for c in cols]))
    return Table(f"Where the target was at the comparison trigger ({_splits(runs)})", "Method", cols, rows)
