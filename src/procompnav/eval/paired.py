"""Paired comparisons of runs over the same episodes: differences with house-level intervals, and tests.

Two runs are paired per split on ``episode_id``: the same episode played by two methods. For each
split that both hold, over the episodes both recorded, every interval resamples *houses*
(``scene_id``): a drawn house brings all its pairs, so the episodes of one house (its layout,
objects and distractors) count as the one piece of evidence they are (:mod:`procompnav.core.stats`,
cluster bootstrap). Records without a ``scene_id`` fall back to resampling episodes: their cells
give no house count and the table's title says "episodes resampled".

* :func:`table_paired` (``paired.{md,csv,tex}``): ΔSR and ΔSPL with their intervals, the SPL
  ratio run / reference, the exact McNemar test on the discordant pairs (``b``: the run succeeded
  where the reference failed, ``c``: the reverse) -- an *episode-level* test that takes the pairs
  as independent, kept for comparison with earlier reports -- and the house-level sign-flip test
  of each difference (the sign of each house's summed difference flipped; valid when a house's
  episodes are dependent).
* :func:`table_paired_metrics` (``paired_metrics.{csv,tex}`` and the second table of
  ``paired.md``): one row per metric (:data:`METRICS`): both means and the paired difference,
  each with its interval, and the difference's house-level sign-flip p.

A split is left out, with the reason in the notes, when the runs share no episode, when an episode
id repeats within a run (runs with different seeds under one label), or when a matched id names a
different episode (scene, category, start or goal: another dataset).

Metrics (per episode; ``None`` = not recorded, which leaves the pair out, never counts as 0):

* SR, SPL: ``success``, ``spl``;
* NQ, RL, steps: ``nq``, ``rl``, ``steps`` over *all* shared episodes (an episode without a
  question has NQ 0: a paired difference needs a value on both sides, so this NQ is the paper's
  NQ times the share of episodes with interaction);
* target in pool: ``extra.pool_quality.target_in_pool`` at the first comparison trigger, over
  every episode (one that never compared counts as not in pool);
* false / pool, trigger step: candidates on no instance of the category, and the trigger step,
  over the episodes where both runs compared;
* target chosen | in final pool: among the episodes whose final ``candidates`` list holds a
  candidate of the target, the share whose selected candidate is one. Each run's own such
  episodes, so it is not paired and has no difference. (The pool quality table's "target chosen |
  in pool" counts the pool at the trigger instead; candidates added later can make the two differ.)

Records without ``extra.pool_quality`` (older ones, or agents without a pool) give ``-`` for the
pool metrics.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from procompnav.core.stats import Interval, discordant_pairs, mcnemar_exact, paired_summary
from procompnav.errors import EvaluationError
from procompnav.eval.metrics import houses_of
from procompnav.eval.tables import Cell, Column, Intervals, Run, Table
from procompnav.eval.untrusted import markdown_text

__all__ = [
    "CHOSEN_NAME",
    "METRICS",
    "MatchedSplit",
    "PairedComparison",
    "PairedMetric",
    "chosen_in_final_pool",
    "compare_pairs",
    "matched_splits",
    "paired_comparisons",
    "paired_metrics",
    "paired_report",
    "table_paired",
    "table_paired_metrics",
]

# random sign vectors of the sign-flip test when a split has more than 16 houses (or pairs)
SIGN_FLIP_RESAMPLES = 10_000

# -- matching the episodes of two runs ---------------------------------------------------------


def _by_episode(run: Run, split: str) -> tuple[dict[str, dict[str, Any]], str]:
    out: dict[str, dict[str, Any]] = {}
    for r in run.subset(split):
        eid = str(r["episode_id"])
        if eid in out:
            return {}, (
                f"{run.label!r} holds episode {eid!r} of {split} more than once (runs with "
                "different seeds under one label?); label them apart to compare them"
            )
        out[eid] = r
    return out, ""


def _episode_identity(record: dict[str, Any]) -> tuple[Any, ...]:
    info = record.get("episode_info") or {}
    return (
        record.get("scene_id"),
        record.get("object_category"),
        repr(info.get("start_position")),
        repr(info.get("goal_position")),
        info.get("instruction_input"),
    )


# a pair of records of one episode: (the run's, the reference's)
EpisodePair = tuple[dict[str, Any], dict[str, Any]]


@dataclass(frozen=True)
class MatchedSplit:
    """The episodes of one split that a run and the reference both recorded, in episode-id order.

    Attributes:
        run: the compared run.
        ref: the reference run.
        split: the split.
        pairs: (run's record, reference's record) per shared episode, sorted by episode id.
    """

    run: Run
    ref: Run
    split: str
    pairs: list[EpisodePair]


def _shared(run: Run, ref: Run, split: str) -> tuple[list[EpisodePair], str]:
    mine, problem = _by_episode(run, split)
    theirs, problem_ref = _by_episode(ref, split)
    if problem or problem_ref:
        return [], problem or problem_ref
    shared = sorted(eid for eid in theirs if eid in mine)  # sorted: independent of record order
    if not shared:
        return [], f"{run.label!r} and {ref.label!r} share no episode of {split}"
    for eid in shared:
        if _episode_identity(mine[eid]) != _episode_identity(theirs[eid]):
            return [], (
                f"episode {eid!r} of {split} is not the same episode in {run.label!r} and "
                f"{ref.label!r} (scene, category, start or goal differ: another dataset?)"
            )
    return [(mine[e], theirs[e]) for e in shared], ""


def matched_splits(runs: Sequence[Run], baseline: str | None = None) -> tuple[list[MatchedSplit], list[str]]:
    """Every run against the reference run, per split, on the episodes both recorded.

    Args:
        runs: labelled runs (:func:`procompnav.eval.report.load_runs`).
        baseline: the reference run's label (default: the first run).

    Returns:
        (matches, notes): one match per run and split with shared episodes, and one note per
        pair of run and split that could not be compared, saying why.

    Raises:
        EvaluationError: ``baseline`` is not one of the runs' labels.
    """
    if not runs:
        return [], []
    labels = [r.label for r in runs]
    if baseline is not None and baseline not in labels:
        raise EvaluationError(f"--baseline {baseline!r} is not a run label; the labels are {labels}")
    ref = runs[labels.index(baseline)] if baseline is not None else runs[0]
    ref_splits = set(ref.splits())
    matches: list[MatchedSplit] = []
    notes: list[str] = []
    for run in runs:
        if run is ref:
            continue
        for split in run.splits():
            if split not in ref_splits:
                notes.append(f"{run.label!r}: the reference {ref.label!r} has no {split} episodes")
                continue
            pairs, why = _shared(run, ref, split)
            if pairs:
                matches.append(MatchedSplit(run, ref, split, pairs))
            else:
                notes.append(why)
    return matches, notes


# -- per-episode metrics -----------------------------------------------------------------------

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
    _Metric(
        "False / pool (both compared)",
        lambda r: _compared(r, lambda q: float(q["pool"]) - float(q["real"])),
        "num2",
        "dnum2",
    ),
    _Metric(
        "Trigger step (both compared)",
        lambda r: _compared(r, lambda q: float(q["trigger_step"])),
        "num",
        "dnum",
    ),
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
        run: the run's mean with its interval (``n``: the episodes it rests on, ``clusters``:
            their houses).
        ref: the reference's mean with its interval.
        diff: run - reference over the complete pairs, None when the metric is not paired.
        p: sign-flip p-value of ``diff``, flipping houses (NaN when not paired).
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


def _houses(match: MatchedSplit, ci: Intervals) -> list[str] | None:
    """The house of every pair (both records name the same scene), None to resample episodes."""
    return houses_of([mine for mine, _ in match.pairs]) if ci.by_house else None


def _pair(match: MatchedSplit, metric: _Metric, ci: Intervals) -> PairedMetric:
    s = paired_summary(
        [metric.value(mine) for mine, _ in match.pairs],
        [metric.value(theirs) for _, theirs in match.pairs],
        resamples=ci.resamples,
        level=ci.level,
        seed=ci.seed,
        sign_flip_resamples=SIGN_FLIP_RESAMPLES,
        clusters=_houses(match, ci),
    )
    return PairedMetric(
        label=match.run.label,
        reference=match.ref.label,
        split=match.split,
        metric=metric.name,
        kind=metric.kind,
        diff_kind=metric.diff_kind,
        run=s.a,
        ref=s.b,
        diff=s.diff,
        p=s.p if s.diff.n else math.nan,
    )


def _chosen(match: MatchedSplit, ci: Intervals) -> PairedMetric:
    def own(records: list[dict[str, Any]]) -> Interval:
        kept = [(r, v) for r in records if (v := chosen_in_final_pool(r)) is not None]
        return ci.mean([v for _, v in kept], houses_of([r for r, _ in kept]))

    return PairedMetric(
        label=match.run.label,
        reference=match.ref.label,
        split=match.split,
        metric=CHOSEN_NAME,
        kind="pct",
        diff_kind="dpct",
        run=own([mine for mine, _ in match.pairs]),
        ref=own([theirs for _, theirs in match.pairs]),
        diff=None,
        p=math.nan,
    )


def paired_metrics(
    runs: Sequence[Run], baseline: str | None = None, ci: Intervals | None = None
) -> tuple[list[PairedMetric], list[str]]:
    """Every metric of :data:`METRICS` (and "target chosen | in final pool") of every run against the reference.

    Args:
        runs: labelled runs (:func:`procompnav.eval.report.load_runs`).
        baseline: the reference run's label (default: the first run).
        ci: interval settings (default :class:`~procompnav.eval.tables.Intervals`: houses);
            every interval uses its seed.

    Returns:
        (rows, notes): the rows per run, split and metric, and the notes of :func:`matched_splits`.

    Raises:
        EvaluationError: ``baseline`` is not one of the runs' labels.
    """
    ci = ci or Intervals()
    matches, notes = matched_splits(runs, baseline)
    rows = [row for m in matches for row in [*(_pair(m, metric, ci) for metric in METRICS), _chosen(m, ci)]]
    return rows, notes


# -- the SR / SPL comparison -------------------------------------------------------------------


@dataclass(frozen=True)
class PairedComparison:
    """One run against the reference on one split's shared episodes (rates are fractions).

    Attributes:
        label: the compared run.
        reference: the reference run.
        split: the split.
        sr: SR of the run on the shared episodes; ``sr_ref`` the reference's.
        sr_diff: ``sr - sr_ref`` with its paired interval (``n``: shared episodes,
            ``clusters``: their houses; 0 where episodes were resampled).
        run_only: episodes the run succeeded in and the reference failed (McNemar's b).
        ref_only: episodes the reference succeeded in and the run failed (McNemar's c).
        mcnemar_p: exact two-sided McNemar p-value (episode-level: pairs taken as independent).
        sr_p: two-sided sign-flip p-value of ``sr_diff``, flipping houses.
        spl: SPL of the run on the shared episodes; ``spl_ref`` the reference's.
        spl_diff: ``spl - spl_ref`` with its paired interval.
        spl_ratio: ``spl / spl_ref`` with its paired interval (infinite ends where drawn houses
            hold no reference SPL).
        spl_p: two-sided sign-flip p-value of ``spl_diff``, flipping houses.
    """

    label: str
    reference: str
    split: str
    sr: float
    sr_ref: float
    sr_diff: Interval
    run_only: int
    ref_only: int
    mcnemar_p: float
    sr_p: float
    spl: float
    spl_ref: float
    spl_diff: Interval
    spl_ratio: Interval
    spl_p: float


def compare_pairs(match: MatchedSplit, ci: Intervals | None = None) -> PairedComparison:
    """The SR / SPL comparison of one matched set of pairs (its ``split`` names it in the table)."""
    ci = ci or Intervals()
    sr, spl = _pair(match, METRICS[0], ci), _pair(match, METRICS[1], ci)
    assert sr.diff is not None and spl.diff is not None  # SR and SPL are paired metrics
    won = [bool(mine.get("success")) for mine, _ in match.pairs]
    won_ref = [bool(theirs.get("success")) for _, theirs in match.pairs]
    b, c = discordant_pairs(won, won_ref)
    spl_run = [float(METRICS[1].value(mine) or 0.0) for mine, _ in match.pairs]
    spl_ref = [float(METRICS[1].value(theirs) or 0.0) for _, theirs in match.pairs]
    return PairedComparison(
        label=match.run.label,
        reference=match.ref.label,
        split=match.split,
        sr=sr.run.estimate,
        sr_ref=sr.ref.estimate,
        sr_diff=sr.diff,
        run_only=b,
        ref_only=c,
        mcnemar_p=mcnemar_exact(b, c),
        sr_p=sr.p,
        spl=spl.run.estimate,
        spl_ref=spl.ref.estimate,
        spl_diff=spl.diff,
        spl_ratio=ci.mean(spl_run, _houses(match, ci), den=spl_ref),
        spl_p=spl.p,
    )


def paired_comparisons(
    runs: Sequence[Run], baseline: str | None = None, ci: Intervals | None = None
) -> tuple[list[PairedComparison], list[str]]:
    """Every run against the reference run, per split, on the episodes both recorded.

    Args:
        runs: labelled runs (:func:`procompnav.eval.report.load_runs`).
        baseline: the reference run's label (default: the first run).
        ci: interval settings (default :class:`~procompnav.eval.tables.Intervals`: houses).

    Returns:
        (comparisons, notes): one comparison per run and split with shared episodes, and one
        note per pair of run and split that could not be compared, saying why
        (:func:`matched_splits`).

    Raises:
        EvaluationError: ``baseline`` is not one of the runs' labels.
    """
    ci = ci or Intervals()
    matches, notes = matched_splits(runs, baseline)
    return [compare_pairs(m, ci) for m in matches], notes


def _flip_unit(diffs: Sequence[Interval | None]) -> str:
    """What the sign-flip tests flipped: ``houses``, ``episodes`` or both (a column name's end)."""
    units = {"houses" if iv.clusters else "episodes" for iv in diffs if iv is not None and iv.n}
    return "/".join(sorted(units)) or "houses"


def table_paired(comparisons: Sequence[PairedComparison]) -> Table:
    """The paired comparisons as a table: one row per run and split.

    Columns: reference, split, SR of both on the shared episodes, ΔSR [CI] (n, houses), McNemar's
    discordant counts and its episode-level p, the house-level sign-flip p of ΔSR; SPL of both,
    ΔSPL [CI], SPL run / ref [CI], the sign-flip p of ΔSPL.
    """
    unit = _flip_unit([c.sr_diff for c in comparisons])
    cols = [
        Column("", "Reference", "reference", "text"),
        Column("", "Split", "split", "text"),
        Column("SR", "run", "sr", "pct"),
        Column("SR", "ref", "sr_ref", "pct"),
        Column("SR", "Δ", "sr_diff", "dpct", n_key="n"),
        Column("SR", "b", "mcnemar_b", "int"),
        Column("SR", "c", "mcnemar_c", "int"),
        Column("SR", "McNemar p (episodes)", "mcnemar_p", "p"),
        Column("SR", f"sign-flip p ({unit})", "sr_p", "p"),
        Column("SPL", "run", "spl", "pct"),
        Column("SPL", "ref", "spl_ref", "pct"),
        Column("SPL", "Δ", "spl_diff", "dpct", n_key="n"),
        Column("SPL", "run / ref", "spl_ratio", "ratio", n_key="n"),
        Column("SPL", f"sign-flip p ({unit})", "spl_p", "p"),
    ]
    rows = [
        (
            c.label,
            [
                c.reference,
                c.split,
                c.sr,
                c.sr_ref,
                c.sr_diff,
                c.run_only,
                c.ref_only,
                c.mcnemar_p,
                c.sr_p,
                c.spl,
                c.spl_ref,
                c.spl_diff,
                c.spl_ratio,
                c.spl_p,
            ],
        )
        for c in comparisons
    ]
    return Table("Paired differences against the reference (same episodes)", "Run", cols, rows)


def table_paired_metrics(rows: Sequence[PairedMetric]) -> Table:
    """The rows of :func:`paired_metrics` as a table: one row per run, split and metric.

    Columns: reference, split, metric, the run's mean [CI] (n, houses), the reference's, Δ [CI]
    and its sign-flip p. CSV: fractions for rates, ``run_n``/``ref_n``/``n`` the sample sizes and
    ``run_houses``/``ref_houses``/``houses`` their houses.
    """
    cols = [
        Column("", "Reference", "reference", "text"),
        Column("", "Split", "split", "text"),
        Column("", "Metric", "metric", "text"),
        Column("", "run", "run", "num", n_key="run_n"),
        Column("", "ref", "ref", "num", n_key="ref_n"),
        Column("", "Δ", "diff", "dnum", n_key="n"),
        Column("", f"sign-flip p ({_flip_unit([r.diff for r in rows])})", "p", "p"),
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


LEGEND = (
    "Δ = run - reference on the episodes both ran (matched on split and episode id); intervals "
    "resample houses, each drawn house bringing all its pairs (n: pairs, houses: their houses; "
    "a cell without a house count comes from records without a scene_id and resamples episodes); "
    "run / ref: the ratio of the two means. b: episodes the run succeeded in and the reference "
    "failed, c: the reverse; McNemar p: exact two-sided McNemar test of SR, an episode-level test "
    "that takes the pairs as independent; sign-flip p (houses): paired permutation test flipping "
    "each house's summed difference. A difference whose interval contains 0 is not established."
)
LEGEND_METRICS = (
    "Each row over the shared episodes where both runs recorded the metric (n); '-': not recorded "
    "(records without extra.pool_quality: older runs, agents without a pool) or no episode "
    "qualifies. NQ counts every episode (0 without a question); target in pool is at the first "
    "comparison trigger (never compared: not in pool); target chosen | in final pool is each run's "
    "own share over its episodes whose final candidates hold the target, not paired. sign-flip p: "
    "paired permutation test of Δ, flipping houses (episodes where the column says so)."
)


def paired_report(
    runs: Sequence[Run], baseline: str | None = None, ci: Intervals | None = None
) -> tuple[str, Table, Table]:
    """``paired.md`` (both tables with their legends and the notes) and the two tables.

    Raises:
        EvaluationError: ``baseline`` is not one of the runs' labels.
    """
    ci = ci or Intervals()
    comparisons, notes = paired_comparisons(runs, baseline, ci)
    paired = table_paired(comparisons)
    per_metric = table_paired_metrics(paired_metrics(runs, baseline, ci)[0])
    text = (
        paired.to_markdown()
        + "\n"
        + LEGEND
        + "\n\n"
        + per_metric.to_markdown()
        + "\n"
        + LEGEND_METRICS
        + "\n"
        + "".join(f"\n- not compared: {markdown_text(n)}" for n in notes)
    )
    return text, paired, per_metric
