"""Paired comparisons of runs over the same episodes: differences with intervals, and tests.

Two runs are paired per split on ``episode_id``: the same episode played by two methods. For each
split that both hold, over the episodes both recorded:

* ΔSR with a paired percentile bootstrap interval, and the exact McNemar test on the discordant
  pairs (``b``: the run succeeded where the reference failed, ``c``: the reverse);
* ΔSPL with a paired bootstrap interval, and the sign-flip permutation test.

See :mod:`procompnav.core.stats`. A split is left out, with the reason in the notes, when the
runs share no episode, when an episode id repeats within a run (runs with different seeds under
one label), or when a matched id names a different episode (scene, category, start or goal:
another dataset).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from procompnav.core.stats import (
    Interval,
    discordant_pairs,
    mcnemar_exact,
    paired_bootstrap_diff,
    sign_flip_test,
)
from procompnav.errors import EvaluationError
from procompnav.eval.tables import Column, Intervals, Run, Table

__all__ = ["MatchedSplit", "PairedComparison", "matched_splits", "paired_comparisons", "table_paired"]

# random sign vectors of the sign-flip test when a split has more than 16 pairs
SIGN_FLIP_RESAMPLES = 10_000


@dataclass(frozen=True)
class PairedComparison:
    """One run against the reference on one split's shared episodes (rates are fractions).

    Attributes:
        label: the compared run.
        reference: the reference run.
        split: the split.
        sr: SR of the run on the shared episodes; ``sr_ref`` the reference's.
        sr_diff: ``sr - sr_ref`` with its paired bootstrap interval (``n``: shared episodes).
        run_only: episodes the run succeeded in and the reference failed (McNemar's b).
        ref_only: episodes the reference succeeded in and the run failed (McNemar's c).
        mcnemar_p: exact two-sided McNemar p-value.
        spl: SPL of the run on the shared episodes; ``spl_ref`` the reference's.
        spl_diff: ``spl - spl_ref`` with its paired bootstrap interval.
        spl_p: two-sided sign-flip permutation p-value of ``spl_diff``.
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
    spl: float
    spl_ref: float
    spl_diff: Interval
    spl_p: float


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


def _compare(match: MatchedSplit, ci: Intervals) -> PairedComparison:
    won = [bool(mine.get("success")) for mine, _ in match.pairs]
    won_ref = [bool(theirs.get("success")) for _, theirs in match.pairs]
    spl = [float(mine.get("spl") or 0.0) for mine, _ in match.pairs]
    spl_ref = [float(theirs.get("spl") or 0.0) for _, theirs in match.pairs]
    b, c = discordant_pairs(won, won_ref)

    def diff(x: list[float], y: list[float]) -> Interval:
        return paired_bootstrap_diff(x, y, resamples=ci.resamples, level=ci.level, seed=ci.seed)

    n = len(match.pairs)
    return PairedComparison(
        label=match.run.label,
        reference=match.ref.label,
        split=match.split,
        sr=sum(won) / n,
        sr_ref=sum(won_ref) / n,
        sr_diff=diff([float(x) for x in won], [float(x) for x in won_ref]),
        run_only=b,
        ref_only=c,
        mcnemar_p=mcnemar_exact(b, c),
        spl=sum(spl) / n,
        spl_ref=sum(spl_ref) / n,
        spl_diff=diff(spl, spl_ref),
        spl_p=sign_flip_test(
            [x - y for x, y in zip(spl, spl_ref, strict=True)],
            resamples=SIGN_FLIP_RESAMPLES,
            seed=ci.seed,
        ),
    )


def paired_comparisons(
    runs: Sequence[Run], baseline: str | None = None, ci: Intervals | None = None
) -> tuple[list[PairedComparison], list[str]]:
    """Every run against the reference run, per split, on the episodes both recorded.

    Args:
        runs: labelled runs (:func:`procompnav.eval.report.load_runs`).
        baseline: the reference run's label (default: the first run).
        ci: interval settings (default :class:`~procompnav.eval.tables.Intervals`).

    Returns:
        (comparisons, notes): one comparison per run and split with shared episodes, and one
        note per pair of run and split that could not be compared, saying why
        (:func:`matched_splits`).

    Raises:
        EvaluationError: ``baseline`` is not one of the runs' labels.
    """
    ci = ci or Intervals()
    matches, notes = matched_splits(runs, baseline)
    return [_compare(m, ci) for m in matches], notes


def table_paired(comparisons: Sequence[PairedComparison]) -> Table:
    """The paired comparisons as a table: one row per run and split.

    Columns: reference, split, SR of both on the shared episodes, ΔSR [CI] (n), McNemar's
    discordant counts and p, SPL of both, ΔSPL [CI] (n), sign-flip p.
    """
    cols = [
        Column("", "Reference", "reference", "text"),
        Column("", "Split", "split", "text"),
        Column("SR", "run", "sr", "pct"),
        Column("SR", "ref", "sr_ref", "pct"),
        Column("SR", "Δ", "sr_diff", "dpct", n_key="n"),
        Column("SR", "b", "mcnemar_b", "int"),
        Column("SR", "c", "mcnemar_c", "int"),
        Column("SR", "McNemar p", "mcnemar_p", "p"),
        Column("SPL", "run", "spl", "pct"),
        Column("SPL", "ref", "spl_ref", "pct"),
        Column("SPL", "Δ", "spl_diff", "dpct", n_key="n"),
        Column("SPL", "sign-flip p", "spl_p", "p"),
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
                c.spl,
                c.spl_ref,
                c.spl_diff,
                c.spl_p,
            ],
        )
        for c in comparisons
    ]
    return Table("Paired differences against the reference (same episodes)", "Run", cols, rows)
