"""Confidence intervals and paired tests for per-episode results (numpy + stdlib, deterministic).

Every function that resamples takes an explicit ``seed``; the same inputs and seed give the same
numbers on every run and platform (numpy's PCG64 stream).

* :func:`bootstrap_mean` — the nonparametric bootstrap over episodes (Efron & Tibshirani 1993,
  "An Introduction to the Bootstrap", ch. 13): resample the n episodes with replacement, take the
  mean, repeat; the percentile interval is the (α/2, 1-α/2) quantiles of those means.
* :func:`paired_bootstrap_diff` — the same over *pairs* (one episode run by two methods): the
  pair is resampled as a unit, so the interval of the mean difference keeps the correlation.
* :func:`mcnemar_exact` — McNemar's test for two paired success/failure outcomes, exact form: under
  H0 the b + c discordant pairs split Binomial(b + c, 1/2) (McNemar 1947; Fagerland, Lydersen &
  Laake 2013, "The McNemar test for binary matched-pairs data", BMC Med. Res. Methodol. 13:91).
* :func:`sign_flip_test` — the paired permutation (sign-flip) test of a mean difference
  (Fisher 1935; Good 2005, "Permutation, Parametric and Bootstrap Tests of Hypotheses", ch. 3):
  exact enumeration of all 2^n sign vectors for small n, Monte Carlo otherwise.
* :func:`paired_summary` — both means, their paired difference and its sign-flip p-value over the
  complete pairs: a pair with a missing value (``None`` or NaN) on either side is left out
  (complete-case analysis), never read as 0.

* :func:`cluster_bootstrap_ratio` — the cluster (block) bootstrap: the episodes of one house share
  its layout, objects and distractors, so they are not independent draws. It resamples *clusters*
  (houses) with replacement, each drawn cluster bringing all its episodes, and takes the ratio
  of the sums over the drawn clusters (Davison & Hinkley 1997, "Bootstrap Methods and their
  Application", Sec. 3.8; Field & Welsh 2007, "Bootstrapping clustered data", JRSS B 69:369).
  :func:`cluster_bootstrap_mean` (a mean: the ratio to a count), :func:`cluster_paired_diff`
  (pairs kept together inside their cluster) and :func:`cluster_paired_ratio` (``mean(a) /
  mean(b)``) are its special cases; :func:`cluster_sign_flip_test` flips the sign of each
  cluster's summed difference. With one cluster there is nothing to resample: the interval is
  not available (NaN ends), never a zero-width one.

A percentile interval of a proportion collapses to a point when every episode succeeds (or none
does), and it undercovers for small n: it says how much the episodes (or houses) at hand vary,
not more. With few clusters (fewer than about 20) a cluster interval undercovers as well.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

__all__ = [
    "DEFAULT_LEVEL",
    "DEFAULT_RESAMPLES",
    "EXACT_SIGN_FLIP_MAX_N",
    "Interval",
    "PairedSummary",
    "bootstrap_mean",
    "cluster_bootstrap_mean",
    "cluster_bootstrap_ratio",
    "cluster_paired_diff",
    "cluster_paired_ratio",
    "cluster_sign_flip_test",
    "cluster_sums",
    "complete_pairs",
    "discordant_pairs",
    "mcnemar_exact",
    "paired_bootstrap_diff",
    "paired_summary",
    "sign_flip_test",
]

# 2000 resamples: Efron & Tibshirani (1993, Sec. 19.3) advise >= 1000 for percentile intervals
DEFAULT_RESAMPLES = 2000
DEFAULT_LEVEL = 0.95
# up to this many pairs the sign-flip test enumerates all 2^n sign vectors (2^16 = 65536)
EXACT_SIGN_FLIP_MAX_N = 16
# at most this many resampled values are held in memory at once (chunks of resamples)
_CHUNK_VALUES = 1_000_000


@dataclass(frozen=True)
class Interval:
    """A point estimate with its confidence interval.

    Attributes:
        estimate: the statistic on the data (the plain mean; NaN when ``n == 0``).
        lo: lower end of the interval (NaN when ``n == 0``).
        hi: upper end of the interval (NaN when ``n == 0``).
        n: number of episodes (or pairs) it rests on.
        level: coverage the interval is built for, e.g. 0.95.
        clusters: number of clusters (houses) the interval resampled; 0 when it resampled the
            episodes themselves. With one cluster the ends are NaN: not available.
    """

    estimate: float
    lo: float
    hi: float
    n: int
    level: float = DEFAULT_LEVEL
    clusters: int = 0

    @property
    def half_width(self) -> float:
        """Half the interval's width (``(hi - lo) / 2``)."""
        return (self.hi - self.lo) / 2.0

    @property
    def available(self) -> bool:
        """Whether the interval has ends (not with no data, nor with a single cluster)."""
        return not (math.isnan(self.lo) or math.isnan(self.hi))

    def scaled(self, factor: float) -> Interval:
        """The same interval with estimate and ends multiplied by ``factor`` (e.g. 100 for %)."""
        return Interval(
            self.estimate * factor, self.lo * factor, self.hi * factor, self.n, self.level, self.clusters
        )


def _check(resamples: int, level: float) -> None:
    if resamples < 1:
        raise ValueError(f"resamples={resamples} must be >= 1")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level={level} must be in (0, 1)")


def _as_vector(values: Sequence[float] | np.ndarray) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(arr)):
        raise ValueError("values must be finite (drop or replace NaN/inf per episode first)")
    return arr


def _same_length(
    a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray, what: str = "paired samples"
) -> tuple[np.ndarray, np.ndarray]:
    """``a`` and ``b`` as finite vectors of one length; else ValueError naming ``what`` and both lengths."""
    xa, xb = _as_vector(a), _as_vector(b)
    if xa.shape != xb.shape:
        raise ValueError(f"{what} differ in length: {xa.shape[0]} and {xb.shape[0]}")
    return xa, xb


def _resampled_means(values: np.ndarray, resamples: int, seed: int) -> np.ndarray:
    """Means of ``resamples`` bootstrap samples of ``values`` (indices drawn in fixed chunks)."""
    n = values.shape[0]
    rng = np.random.default_rng(seed)
    rows = max(1, _CHUNK_VALUES // n)
    out = np.empty(resamples, dtype=np.float64)
    for start in range(0, resamples, rows):
        stop = min(resamples, start + rows)
        idx = rng.integers(0, n, size=(stop - start, n))
        out[start:stop] = values[idx].mean(axis=1)
    return out


def _percentile(means: np.ndarray, level: float) -> tuple[float, float]:
    alpha = 1.0 - level
    lo, hi = np.quantile(means, [alpha / 2.0, 1.0 - alpha / 2.0])
    return float(lo), float(hi)


def _mean(values: np.ndarray) -> float:
    # fsum: the same float as eval.metrics.aggregate's means of the same values
    return math.fsum(values.tolist()) / values.shape[0]


def bootstrap_mean(
    values: Sequence[float] | np.ndarray,
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
) -> Interval:
    """The mean of ``values`` with a percentile bootstrap interval (resampling the values).

    Args:
        values: one finite number per episode (1.0/0.0 for success, SPL, tokens, ...).
        resamples: bootstrap samples drawn.
        level: interval coverage in (0, 1).
        seed: seeds the resampling.

    Returns:
        ``Interval(mean, lo, hi, n)``; all NaN when there are no values, ``lo == hi == value``
        for a single one (one episode says nothing about its spread).

    Raises:
        ValueError: ``resamples < 1``, ``level`` outside (0, 1), or a non-finite value.

    Example:
        >>> iv = bootstrap_mean([1, 0, 1, 1], seed=0)
        >>> iv.estimate, iv.n, 0.0 <= iv.lo <= iv.estimate <= iv.hi <= 1.0
        (0.75, 4, True)
        >>> bootstrap_mean([1, 1, 1]).lo
        1.0
    """
    _check(resamples, level)
    arr = _as_vector(values)
    n = arr.shape[0]
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0, level)
    est = _mean(arr)
    if n == 1 or bool(np.all(arr == arr[0])):
        return Interval(est, est, est, n, level)
    lo, hi = _percentile(_resampled_means(arr, resamples, seed), level)
    return Interval(est, lo, hi, n, level)


def paired_bootstrap_diff(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
) -> Interval:
    """``mean(a) - mean(b)`` over paired episodes, with a paired percentile bootstrap interval.

    ``a[i]`` and ``b[i]`` are the two methods' values on the same episode; pairs are resampled
    together, so the interval is that of the mean per-episode difference ``a[i] - b[i]``.

    Raises:
        ValueError: ``a`` and ``b`` differ in length, or see :func:`bootstrap_mean`.

    Example:
        >>> iv = paired_bootstrap_diff([1, 1, 1, 0], [0, 1, 0, 0], seed=0)
        >>> iv.estimate, iv.n, iv.lo <= iv.estimate <= iv.hi
        (0.5, 4, True)
    """
    xa, xb = _same_length(a, b)
    return bootstrap_mean(xa - xb, resamples=resamples, level=level, seed=seed)


def discordant_pairs(a: Sequence[bool], b: Sequence[bool]) -> tuple[int, int]:
    """McNemar's discordant counts of paired outcomes: (a succeeded and b failed, the reverse).

    Example:
        >>> discordant_pairs([True, True, False, False], [False, True, True, False])
        (1, 1)
    """
    if len(a) != len(b):
        raise ValueError(f"paired samples differ in length: {len(a)} and {len(b)}")
    only_a = sum(1 for x, y in zip(a, b, strict=True) if x and not y)
    only_b = sum(1 for x, y in zip(a, b, strict=True) if y and not x)
    return only_a, only_b


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value from the discordant counts ``b`` and ``c``.

    ``p = min(1, 2 · P[X <= min(b, c)])`` with ``X ~ Binomial(b + c, 1/2)``, computed in exact
    rational arithmetic; no discordant pair gives ``p = 1``.

    Raises:
        ValueError: a negative count.

    Example:
        >>> mcnemar_exact(1, 5)  # 2 * (C(6,0) + C(6,1)) / 2^6 = 14 / 64
        0.21875
        >>> mcnemar_exact(0, 10), mcnemar_exact(3, 3), mcnemar_exact(0, 0)
        (0.001953125, 1.0, 1.0)
    """
    if b < 0 or c < 0:
        raise ValueError(f"discordant counts must be >= 0, got b={b}, c={c}")
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(b, c) + 1))
    return float(min(Fraction(1), Fraction(2 * tail, 2**n)))


def sign_flip_test(
    diffs: Sequence[float] | np.ndarray,
    resamples: int = 10_000,
    seed: int = 0,
    exact_max_n: int = EXACT_SIGN_FLIP_MAX_N,
) -> float:
    """Two-sided paired permutation p-value of ``mean(diffs) == 0`` by flipping signs.

    Under H0 each per-episode difference is as likely positive as negative. The p-value is the
    share of sign vectors whose ``|mean|`` reaches the observed one: over all ``2^n`` vectors when
    ``n <= exact_max_n``, else ``(1 + hits) / (1 + resamples)`` over random ones (never 0).

    Args:
        diffs: per-episode differences ``a[i] - b[i]``.
        resamples: random sign vectors when not exact.
        seed: seeds the random sign vectors.
        exact_max_n: largest n that is enumerated exactly.

    Returns:
        p in (0, 1]; 1.0 when there are no pairs or every difference is 0.

    Example:
        >>> sign_flip_test([1.0, 1.0, 1.0])  # only +++ and --- reach |mean| = 1: 2 / 8
        0.25
        >>> sign_flip_test([0.5, -0.5])
        1.0
    """
    if resamples < 1:
        raise ValueError(f"resamples={resamples} must be >= 1")
    d = _as_vector(diffs)
    n = d.shape[0]
    if n == 0 or bool(np.all(d == 0.0)):
        return 1.0
    observed = abs(float(d.sum()))
    # a flipped sum equal to the observed one up to rounding counts as reaching it
    tol = 1e-9 * max(1.0, float(np.abs(d).sum()))
    if n <= exact_max_n:
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=n)))
        sums = np.abs(signs @ d)
        return float(np.count_nonzero(sums >= observed - tol)) / signs.shape[0]
    rng = np.random.default_rng(seed)
    hits = 0
    rows = max(1, _CHUNK_VALUES // n)
    for start in range(0, resamples, rows):
        count = min(resamples, start + rows) - start
        signs = rng.choice(np.array([1.0, -1.0]), size=(count, n))
        hits += int(np.count_nonzero(np.abs(signs @ d) >= observed - tol))
    return (1 + hits) / (1 + resamples)


def cluster_sums(
    values: Sequence[float] | np.ndarray, clusters: Sequence[Hashable]
) -> tuple[np.ndarray, np.ndarray]:
    """Per-cluster sums of ``values`` and per-cluster counts, clusters in sorted label order.

    Sorting the labels makes every resampling independent of the order of the episodes.

    Raises:
        ValueError: ``values`` and ``clusters`` differ in length, or a non-finite value.

    Example:
        >>> cluster_sums([1.0, 0.0, 1.0, 1.0], ["b", "a", "b", "c"])
        (array([0., 2., 1.]), array([1., 2., 1.]))
    """
    arr = _as_vector(values)
    if arr.shape[0] != len(clusters):
        raise ValueError(f"{arr.shape[0]} values but {len(clusters)} cluster labels")
    labels = sorted(set(clusters), key=lambda c: (type(c).__name__, c))  # type: ignore[arg-type]
    index = {c: i for i, c in enumerate(labels)}
    idx = np.fromiter((index[c] for c in clusters), dtype=np.int64, count=len(clusters))
    return np.bincount(idx, weights=arr, minlength=len(labels)), np.bincount(
        idx, minlength=len(labels)
    ).astype(np.float64)


def _resampled_ratios(num: np.ndarray, den: np.ndarray, resamples: int, seed: int) -> np.ndarray:
    """``sum(num[drawn]) / sum(den[drawn])`` for ``resamples`` draws of the G clusters with replacement."""
    g = num.shape[0]
    rng = np.random.default_rng(seed)
    rows = max(1, _CHUNK_VALUES // g)
    out = np.empty(resamples, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):  # a drawn set with den 0: +-inf or NaN
        for start in range(0, resamples, rows):
            stop = min(resamples, start + rows)
            idx = rng.integers(0, g, size=(stop - start, g))
            out[start:stop] = num[idx].sum(axis=1) / den[idx].sum(axis=1)
    return out


def _ratio_percentile(ratios: np.ndarray, level: float) -> tuple[float, float]:
    """Percentile ends of resampled ratios; a 0/0 resample is dropped, +-inf ones are kept as ends."""
    finite_or_inf = ratios[~np.isnan(ratios)]
    if finite_or_inf.shape[0] == 0:
        return math.nan, math.nan
    if np.all(np.isfinite(finite_or_inf)):
        return _percentile(finite_or_inf, level)
    alpha = 1.0 - level
    lo, hi = np.quantile(finite_or_inf, [alpha / 2.0, 1.0 - alpha / 2.0], method="inverted_cdf")
    return float(lo), float(hi)


def cluster_bootstrap_ratio(
    num: Sequence[float] | np.ndarray,
    den: Sequence[float] | np.ndarray,
    clusters: Sequence[Hashable],
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
) -> Interval:
    """``sum(num) / sum(den)`` with a cluster bootstrap interval (clusters drawn, episodes kept together).

    Each resample draws as many clusters as there are, with replacement, and takes the ratio of
    the sums of ``num`` and ``den`` over every episode of the drawn clusters (a cluster drawn
    twice counts twice). A mean is ``den = 1`` per episode; a pooled rate such as precision is
    ``num`` = good candidates, ``den`` = candidates per episode.

    Args:
        num: per-episode numerators (finite).
        den: per-episode denominators (finite), as many as ``num``.
        clusters: per-episode cluster labels (e.g. the episode's house, ``scene_id``).
        resamples: bootstrap samples drawn.
        level: interval coverage in (0, 1).
        seed: seeds the resampling.

    Returns:
        ``Interval(ratio, lo, hi, n=len(num), clusters=G)``. All NaN for no episodes; NaN ends
        (not available) with a single cluster; a resample whose drawn denominators sum to 0 is
        left out when its numerators do too, else it is an infinite ratio and may be an end.

    Raises:
        ValueError: lengths differ, a non-finite value, ``resamples < 1`` or ``level`` outside (0, 1).

    Example:
        >>> iv = cluster_bootstrap_ratio([1, 2, 3, 4], [2, 2, 2, 2], ["a", "a", "b", "c"], seed=0)
        >>> iv.estimate, iv.n, iv.clusters
        (1.25, 4, 3)
        >>> cluster_bootstrap_ratio([1, 0], [1, 1], ["a", "a"]).available
        False
    """
    _check(resamples, level)
    xn, xd = _same_length(num, den, "numerators and denominators")
    n = xn.shape[0]
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0, level, 0)
    sums, _ = cluster_sums(xn, clusters)
    dens, _ = cluster_sums(xd, clusters)
    g = sums.shape[0]
    total = math.fsum(xd.tolist())
    # fsum: the same float as the plain mean of eval.metrics.aggregate when den is 1 per episode
    est = math.fsum(xn.tolist()) / total if total else math.nan
    if g == 1:
        return Interval(est, math.nan, math.nan, n, level, 1)
    lo, hi = _ratio_percentile(_resampled_ratios(sums, dens, resamples, seed), level)
    return Interval(est, lo, hi, n, level, g)


def cluster_bootstrap_mean(
    values: Sequence[float] | np.ndarray,
    clusters: Sequence[Hashable],
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
) -> Interval:
    """The mean of ``values`` with a cluster bootstrap interval (:func:`cluster_bootstrap_ratio`, den 1).

    Repeating every cluster's episodes ``k`` times leaves the interval as it is (each cluster's
    sum and count scale alike), where :func:`bootstrap_mean` would narrow it by about ``sqrt(k)``.

    Example:
        >>> iv = cluster_bootstrap_mean([1, 1, 0, 0, 1, 0], ["h1", "h1", "h2", "h2", "h3", "h3"], seed=0)
        >>> iv.estimate, iv.n, iv.clusters, 0.0 <= iv.lo <= iv.hi <= 1.0
        (0.5, 6, 3, True)
    """
    arr = _as_vector(values)
    return cluster_bootstrap_ratio(arr, np.ones_like(arr), clusters, resamples, level, seed)


def cluster_paired_diff(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    clusters: Sequence[Hashable],
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
) -> Interval:
    """``mean(a) - mean(b)`` over paired episodes, resampling clusters of pairs.

    Example:
        >>> iv = cluster_paired_diff([1, 1, 1, 0], [0, 1, 0, 0], ["x", "x", "y", "z"], seed=0)
        >>> iv.estimate, iv.n, iv.clusters
        (0.5, 4, 3)
    """
    xa, xb = _same_length(a, b)
    return cluster_bootstrap_mean(xa - xb, clusters, resamples, level, seed)


def cluster_paired_ratio(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    clusters: Sequence[Hashable],
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
) -> Interval:
    """``mean(a) / mean(b)`` over paired episodes (e.g. SPL 1.4x), resampling clusters of pairs.

    Example:
        >>> cluster_paired_ratio([0.5, 0.25, 0.75], [0.25, 0.25, 0.25], ["x", "y", "z"], seed=0).estimate
        2.0
    """
    xa, xb = _same_length(a, b)
    return cluster_bootstrap_ratio(xa, xb, clusters, resamples, level, seed)


def cluster_sign_flip_test(
    diffs: Sequence[float] | np.ndarray,
    clusters: Sequence[Hashable],
    resamples: int = 10_000,
    seed: int = 0,
    exact_max_n: int = EXACT_SIGN_FLIP_MAX_N,
) -> float:
    """Two-sided sign-flip p-value of ``mean(diffs) == 0`` flipping whole clusters.

    Under H0 the two methods are exchangeable within each cluster, so each cluster's *summed*
    difference is as likely positive as negative; :func:`sign_flip_test` on those sums (exact up
    to ``exact_max_n`` clusters). Unlike the episode-level tests it does not take the episodes of
    one house as independent evidence. One cluster gives at best ``p = 1``.

    Example:
        >>> cluster_sign_flip_test([1.0, 1.0, 1.0, 1.0], ["a", "a", "b", "b"])  # 2 of 4 flips reach |2|
        0.5
    """
    sums, _ = cluster_sums(diffs, clusters)
    return sign_flip_test(sums, resamples=resamples, seed=seed, exact_max_n=exact_max_n)


@dataclass(frozen=True)
class PairedSummary:
    """Two methods' means over the same episodes, and their paired difference.

    Attributes:
        a: mean of the first method's values with its bootstrap interval (``n``: complete pairs).
        b: the same for the second method.
        diff: ``mean(a - b)`` with its paired bootstrap interval.
        p: two-sided sign-flip p-value of ``diff`` (1.0 with no pairs); flipping whole clusters
            when the summary was made with ``clusters``.
    """

    a: Interval
    b: Interval
    diff: Interval
    p: float


def _complete(a: Sequence[float | None], b: Sequence[float | None]) -> list[int]:
    if len(a) != len(b):
        raise ValueError(f"paired samples differ in length: {len(a)} and {len(b)}")
    return [
        i
        for i, (x, y) in enumerate(zip(a, b, strict=True))
        if x is not None and y is not None and not math.isnan(x) and not math.isnan(y)
    ]


def complete_pairs(a: Sequence[float | None], b: Sequence[float | None]) -> tuple[np.ndarray, np.ndarray]:
    """The pairs ``(a[i], b[i])`` where neither value is missing (``None`` or NaN), as two arrays.

    Raises:
        ValueError: ``a`` and ``b`` differ in length.

    Example:
        >>> complete_pairs([1.0, None, 3.0, 4.0], [0.0, 2.0, float("nan"), 1.0])
        (array([1., 4.]), array([0., 1.]))
    """
    keep = _complete(a, b)
    xa = np.array([float(a[i]) for i in keep], dtype=np.float64)  # type: ignore[arg-type]
    xb = np.array([float(b[i]) for i in keep], dtype=np.float64)  # type: ignore[arg-type]
    return xa, xb


def paired_summary(
    a: Sequence[float | None],
    b: Sequence[float | None],
    resamples: int = DEFAULT_RESAMPLES,
    level: float = DEFAULT_LEVEL,
    seed: int = 0,
    sign_flip_resamples: int = 10_000,
    clusters: Sequence[Hashable] | None = None,
) -> PairedSummary:
    """Means of ``a`` and ``b`` and of ``a - b`` over their complete pairs, with intervals.

    ``a[i]`` and ``b[i]`` are two methods' values on episode ``i``; ``None`` or NaN marks a value
    that was not recorded or is undefined (e.g. no comparison, so no pool), and leaves the pair
    out of all three means. Every interval uses ``seed``, so the difference's interval is the one
    :func:`paired_bootstrap_diff` gives on the complete pairs. With ``clusters`` (one label per
    episode, e.g. its house) every interval resamples clusters and the p-value flips them
    (:func:`cluster_bootstrap_mean`, :func:`cluster_paired_diff`, :func:`cluster_sign_flip_test`).

    Returns:
        :class:`PairedSummary`; NaN intervals with ``n == 0`` and ``p == 1.0`` when no pair is
        complete.

    Example:
        >>> s = paired_summary([2.0, 3.0, None, 5.0], [1.0, 1.0, 9.0, 2.0], seed=0)
        >>> s.a.estimate, s.b.estimate, s.diff.estimate, s.diff.n, s.p
        (3.3333333333333335, 1.3333333333333333, 2.0, 3, 0.25)
        >>> s = paired_summary([2.0, 3.0, None, 5.0], [1.0, 1.0, 9.0, 2.0], clusters=["x", "x", "y", "z"])
        >>> s.diff.clusters, s.p  # two houses left: flips of (3, 3) reach |6| in 2 of 4
        (2, 0.5)
    """
    keep = _complete(a, b)
    xa = np.array([float(a[i]) for i in keep], dtype=np.float64)  # type: ignore[arg-type]
    xb = np.array([float(b[i]) for i in keep], dtype=np.float64)  # type: ignore[arg-type]
    if clusters is None:
        return PairedSummary(
            a=bootstrap_mean(xa, resamples=resamples, level=level, seed=seed),
            b=bootstrap_mean(xb, resamples=resamples, level=level, seed=seed),
            diff=paired_bootstrap_diff(xa, xb, resamples=resamples, level=level, seed=seed),
            p=sign_flip_test(xa - xb, resamples=sign_flip_resamples, seed=seed),
        )
    if len(clusters) != len(a):
        raise ValueError(f"{len(a)} pairs but {len(clusters)} cluster labels")
    labels = [clusters[i] for i in keep]
    return PairedSummary(
        a=cluster_bootstrap_mean(xa, labels, resamples, level, seed),
        b=cluster_bootstrap_mean(xb, labels, resamples, level, seed),
        diff=cluster_paired_diff(xa, xb, labels, resamples, level, seed),
        p=cluster_sign_flip_test(xa - xb, labels, resamples=sign_flip_resamples, seed=seed),
    )
