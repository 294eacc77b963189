"""Aggregate metrics over episode records (pure functions over the JSONL dicts).

Definitions follow the paper (Sec. 5.1) and the authors' averaging script (reference
implementation §6.5):

* SR  = mean of ``success`` over all episodes (an errored episode counts as a failure).
* SPL = mean of ``spl`` (Anderson et al. 2018; per-episode values come from the simulator).
* NQ  = total questions / number of episodes *with interaction* (NQ > 0) — the paper's "average
  number of questions per episode with interaction" (ref. §6.5 "NQ_new").
* RL  = total user-response tokens / number of *all* episodes (ref. §6.5 "RL_total").
* distractor SR = mean of ``distractor_success``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import Any

from procompnav.core import metrics as cm
from procompnav.core.stats import (
    DEFAULT_LEVEL,
    DEFAULT_RESAMPLES,
    Interval,
    bootstrap_mean,
    cluster_bootstrap_mean,
    cluster_bootstrap_ratio,
)
from procompnav.core.types import answer_problem

__all__ = [
    "Metrics",
    "RunningMetrics",
    "aggregate",
    "houses_of",
    "interval",
    "metric_intervals",
    "termination_histogram",
    "user_answers",
    "user_failed",
]

Metrics = dict[str, float]


def _num(value: Any, default: float = 0.0) -> float:
    if value is None or isinstance(value, str):
        return default
    return float(value)


def user_failed(record: dict[str, Any]) -> bool:
    """Whether the user failed on some question of the episode (timeout or garbage after retries).

    Such an episode is not an error (the agent goes on, with a forced choice if RCJ needed that
    answer), but a run with many of them measures a broken user server, not the method.
    An attribute the user cannot judge (``unanswerable``) is not a failure.
    """
    return any(
        answer_problem(str(e.get("kind", "")), e.get("value"), e.get("error")) is not None
        and not e.get("unanswerable")
        for e in record.get("dialogue") or ()
    )


def user_answers(records: Iterable[dict[str, Any]]) -> tuple[int, int]:
    """(questions put to the user, how many of them it answered) over ``records``.

    A reply that the attribute cannot be judged (``unanswerable``) is an answer; a timeout or a
    reply that is neither yes nor no after the retries is not (:func:`user_failed`'s rule).

    Example:
        >>> user_answers([{"dialogue": [{"kind": "yes_no", "value": None, "error": "timeout"},
        ...                             {"kind": "yes_no", "value": True, "error": None}]}])
        (2, 1)
    """
    asked = answered = 0
    for record in records:
        for e in record.get("dialogue") or ():
            asked += 1
            failed = answer_problem(str(e.get("kind", "")), e.get("value"), e.get("error")) is not None
            answered += not failed or bool(e.get("unanswerable"))
    return asked, answered


def aggregate(records: Iterable[dict[str, Any]]) -> Metrics:
    """SR, SPL, NQ, RL, distractor SR and counts of a set of records (via :mod:`procompnav.core.metrics`).

    Returns:
        ``{"sr", "spl", "nq", "nq_all", "rl", "distractor_sr", "steps", "episodes", "errors",
        "user_failures"}`` (episodes with a failed user answer, :func:`user_failed`);
        rates are fractions in [0, 1]; a mean over nothing is NaN (e.g. NQ when no episode asked
        a question), never a silent 0.

    Example:
        >>> m = aggregate([{"success": True, "spl": 0.5, "nq": 2, "rl": 4},
        ...                {"success": False, "spl": 0.0, "nq": 0, "rl": 0}])
        >>> m["sr"], m["spl"], m["nq"], m["rl"]
        (0.5, 0.25, 2.0, 2.0)
    """
    recs = list(records)
    n = len(recs)
    nq = [int(_num(r.get("nq"))) for r in recs]
    return {
        "sr": cm.success_rate(bool(r.get("success")) for r in recs),
        "spl": cm.mean_spl(_num(r.get("spl")) for r in recs),
        "nq": cm.mean_nq(nq),
        "nq_all": (sum(nq) / n) if n else math.nan,
        "rl": cm.mean_rl([int(_num(r.get("rl"))) for r in recs]),
        "distractor_sr": cm.distractor_success_rate(bool(r.get("distractor_success")) for r in recs),
        # fsum: exactly rounded, so RunningMetrics (exact running sums) reproduces it bit for bit
        "steps": (math.fsum(_num(r.get("steps")) for r in recs) / n) if n else math.nan,
        "episodes": n,
        "errors": sum(1 for r in recs if r.get("error")),
        "user_failures": sum(1 for r in recs if user_failed(r)),
    }


class _ExactSum:
    """A running sum of floats equal to ``math.fsum`` of them: exact for finite values."""

    def __init__(self) -> None:
        self.exact = Fraction(0)
        self.special: float | None = None  # sum of NaN/inf values; they decide fsum's result

    def add(self, value: float) -> None:
        if math.isfinite(value):
            self.exact += Fraction(value)
        else:
            self.special = value if self.special is None else self.special + value

    def __float__(self) -> float:
        # float(Fraction) is correctly rounded, as math.fsum is: the same float
        return float(self.exact) if self.special is None else self.special


class RunningMetrics:
    """:func:`aggregate` kept up to date one record at a time, in O(1) per record.

    Sums are exact (integers, and fractions for the float fields), so
    :meth:`metrics` equals ``aggregate`` of the same records bit for bit, in any order; a run's
    progress bar reads it after every episode without re-aggregating every record so far.

    Example:
        >>> running = RunningMetrics([{"success": True, "spl": 0.5, "nq": 2, "rl": 4}])
        >>> running.add({"success": False, "spl": 0.0, "nq": 0, "rl": 0})
        >>> running.metrics() == aggregate([{"success": True, "spl": 0.5, "nq": 2, "rl": 4},
        ...                                 {"success": False, "spl": 0.0, "nq": 0, "rl": 0}])
        True
    """

    def __init__(self, records: Iterable[dict[str, Any]] = ()) -> None:
        self.episodes = 0
        self.successes = 0
        self.spl_sum = _ExactSum()
        self.nq_sum = 0
        # the paper's NQ averages over episodes with interaction only (core.metrics.mean_nq)
        self.interacted = 0
        self.interacted_nq_sum = 0
        self.rl_sum = 0
        self.distractor_successes = 0
        self.steps_sum = _ExactSum()
        self.errors = 0
        self.user_failures = 0
        for r in records:
            self.add(r)

    def add(self, record: dict[str, Any]) -> None:
        """Count one more episode record."""
        nq = int(_num(record.get("nq")))
        self.episodes += 1
        self.successes += bool(record.get("success"))
        self.spl_sum.add(_num(record.get("spl")))
        self.nq_sum += nq
        if nq > 0:
            self.interacted += 1
            self.interacted_nq_sum += nq
        self.rl_sum += int(_num(record.get("rl")))
        self.distractor_successes += bool(record.get("distractor_success"))
        self.steps_sum.add(_num(record.get("steps")))
        self.errors += bool(record.get("error"))
        self.user_failures += user_failed(record)

    def metrics(self) -> Metrics:
        """The same dict as :func:`aggregate` of every record added so far."""
        n = self.episodes

        def mean(total: Any, count: int) -> float:
            return float(total) / count if count else math.nan

        return {
            "sr": mean(self.successes, n),
            "spl": mean(self.spl_sum, n),
            "nq": mean(self.interacted_nq_sum, self.interacted),
            "nq_all": (self.nq_sum / n) if n else math.nan,
            "rl": mean(self.rl_sum, n),
            "distractor_sr": mean(self.distractor_successes, n),
            "steps": mean(self.steps_sum, n),
            "episodes": n,
            "errors": self.errors,
            "user_failures": self.user_failures,
        }


def termination_histogram(
    records: Sequence[dict[str, Any]], max_steps: int, bin_width: int = 100
) -> tuple[list[str], list[int], list[int]]:
    """Terminated episodes and successes per termination-step bin (paper Fig. 4).

    Bins are ``[0, w), [w, 2w), ...`` up to ``max_steps``, plus a separate bin for episodes that
    hit the step limit (``steps >= max_steps``), as in the paper's "500 (max)" bar.

    Returns:
        (bin labels, terminated episodes per bin, successful episodes per bin).

    Example:
        >>> termination_histogram([{"steps": 50, "success": True}, {"steps": 500}], 500)[1]
        [1, 0, 0, 0, 0, 1]
    """
    edges = list(range(0, max_steps, bin_width))
    labels = [f"{lo}-{min(lo + bin_width, max_steps) - 1}" for lo in edges] + [f"{max_steps} (max)"]
    counts = [0] * len(labels)
    succ = [0] * len(labels)
    for r in records:
        steps = int(_num(r.get("steps")))
        idx = len(labels) - 1 if steps >= max_steps else min(steps // bin_width, len(edges) - 1)
        counts[idx] += 1
        succ[idx] += int(bool(r.get("success")))
    return labels, counts, succ


def _episode_order(record: dict[str, Any]) -> tuple[str, str, str]:
    return (str(record.get("split", "")), str(record.get("episode_id", "")), str(record.get("seed", "")))


def houses_of(records: Sequence[dict[str, Any]]) -> list[str] | None:
    """Each record's house (``scene_id``), the cluster of the house-level intervals.

    Returns:
        One house per record, or None when a record has no ``scene_id`` (a record written
        without one cannot be put in a house: the intervals then resample episodes, and say so).

    Example:
        >>> houses_of([{"scene_id": "prochouse-s3"}, {"scene_id": "prochouse-s4"}])
        ['prochouse-s3', 'prochouse-s4']
        >>> houses_of([{"scene_id": "prochouse-s3"}, {}]) is None
        True
    """
    out = [str(r.get("scene_id") or "") for r in records]
    return None if any(not h for h in out) else out


def interval(
    values: Sequence[float],
    houses: Sequence[str] | None,
    den: Sequence[float] | None = None,
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
) -> Interval:
    """The mean of ``values`` (or ``sum(values) / sum(den)``) with its bootstrap interval.

    With ``houses`` (one per value) the interval resamples houses, each bringing all its
    episodes (:func:`procompnav.core.stats.cluster_bootstrap_ratio`; ``clusters`` = houses);
    with ``None`` it resamples the episodes as if independent (``clusters == 0``).

    Example:
        >>> interval([1, 0, 1, 1], ["a", "a", "b", "c"]).clusters, interval([1, 0, 1, 1], None).clusters
        (3, 0)
    """
    if houses is not None:
        if den is None:
            return cluster_bootstrap_mean(values, houses, resamples, level, seed)
        return cluster_bootstrap_ratio(values, den, houses, resamples, level, seed)
    if den is None:
        return bootstrap_mean(values, resamples=resamples, level=level, seed=seed)
    # each episode its own cluster is the episode bootstrap of a ratio
    iv = cluster_bootstrap_ratio(values, den, list(range(len(values))), resamples, level, seed)
    return Interval(iv.estimate, iv.lo, iv.hi, iv.n, iv.level, 0)


def metric_intervals(
    records: Iterable[dict[str, Any]],
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
    by_house: bool = True,
) -> dict[str, Interval]:
    """SR, SPL, NQ and RL of ``records`` with percentile bootstrap intervals over houses.

    Each estimate is the same float as :func:`aggregate`'s; the interval resamples the houses
    (``scene_id``), a drawn house bringing all its episodes (:func:`interval`), with the same
    ``seed`` for every metric; with ``by_house=False``, or when a record has no ``scene_id``,
    it resamples the episodes instead (the Interval's ``clusters`` is then 0). NQ rests on the
    episodes with interaction only (its ``n`` is their count), as the paper's NQ averages over
    them; SR, SPL and RL on all episodes. Records are put in a canonical order (split, episode id,
    seed) first, so the intervals do not depend on the order in which workers finished.

    Returns:
        ``{"sr", "spl", "nq", "rl"}`` -> :class:`~procompnav.core.stats.Interval` (fractions for
        SR and SPL).

    Example:
        >>> iv = metric_intervals([{"success": True, "nq": 2, "scene_id": "a"},
        ...                        {"success": False, "nq": 0, "scene_id": "b"}])
        >>> iv["sr"].estimate, iv["sr"].n, iv["sr"].clusters, iv["nq"].estimate, iv["nq"].n
        (0.5, 2, 2, 2.0, 1)
    """
    # a canonical order: the same records in any order (workers, shards) give the same intervals
    recs = sorted(records, key=_episode_order)
    houses = houses_of(recs) if by_house else None
    nq = [int(_num(r.get("nq"))) for r in recs]
    asked = [i for i, q in enumerate(nq) if q > 0]
    values = {
        "sr": ([1.0 if r.get("success") else 0.0 for r in recs], houses),
        "spl": ([_num(r.get("spl")) for r in recs], houses),
        "nq": ([float(nq[i]) for i in asked], None if houses is None else [houses[i] for i in asked]),
        "rl": ([float(int(_num(r.get("rl")))) for r in recs], houses),
    }
    out = {}
    for key, (vals, where) in values.items():
        if all(math.isfinite(v) for v in vals):
            out[key] = interval(vals, where, resamples=resamples, level=level, seed=seed)
        else:  # a NaN per-episode value makes the mean NaN, as in aggregate
            out[key] = Interval(math.nan, math.nan, math.nan, len(vals), level)
    return out
