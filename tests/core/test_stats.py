import math

import numpy as np
import pytest

from procompnav.core.stats import (
    Interval,
    bootstrap_mean,
    complete_pairs,
    discordant_pairs,
    mcnemar_exact,
    paired_bootstrap_diff,
    paired_summary,
    sign_flip_test,
)


def test_mcnemar_matches_hand_computed_tables():
    # b=2, c=8: n=10, P[X<=2] = (1 + 10 + 45) / 1024 = 56/1024, two-sided 112/1024
    assert mcnemar_exact(2, 8) == pytest.approx(112 / 1024, abs=0)
    assert mcnemar_exact(8, 2) == mcnemar_exact(2, 8)  # symmetric
    # b=0, c=6: 2 / 64
    assert mcnemar_exact(0, 6) == 2 / 64
    # b=1, c=1 or b=c: the two-sided tail is capped at 1
    assert mcnemar_exact(1, 1) == 1.0 and mcnemar_exact(7, 7) == 1.0
    assert mcnemar_exact(0, 0) == 1.0
    # large counts stay exact and tiny: b=0, c=200 -> 2 / 2^200
    assert mcnemar_exact(0, 200) == 2.0**-199
    with pytest.raises(ValueError, match=">= 0"):
        mcnemar_exact(-1, 3)


def test_mcnemar_agrees_with_a_binomial_tail_computed_independently():
    # P[X <= 11] for X ~ Bin(30, 1/2) summed in floating point from the pmf
    pmf = [math.comb(30, k) * 0.5**30 for k in range(12)]
    assert mcnemar_exact(11, 19) == pytest.approx(2 * sum(pmf), rel=1e-12)


def test_discordant_pairs_counts_each_direction():
    a = [True, True, True, False, False, True]
    b = [False, False, True, True, False, True]
    assert discordant_pairs(a, b) == (2, 1)
    with pytest.raises(ValueError, match="differ in length"):
        discordant_pairs([True], [True, False])


def test_bootstrap_interval_covers_the_mean_and_is_seeded():
    rng = np.random.default_rng(3)
    values = (rng.random(120) < 0.6).astype(float)
    iv = bootstrap_mean(values, resamples=2000, seed=7)
    assert iv.n == 120 and iv.estimate == values.mean()
    assert iv.lo < iv.estimate < iv.hi
    # binomial standard error ~ sqrt(p(1-p)/n) = 0.045: a 95 % interval about +-0.09 wide
    assert 0.12 < iv.hi - iv.lo < 0.24
    assert bootstrap_mean(values, resamples=2000, seed=7) == iv  # deterministic
    assert bootstrap_mean(values, resamples=2000, seed=8) != iv  # the seed matters
    wider = bootstrap_mean(values, resamples=2000, level=0.99, seed=7)
    assert wider.lo <= iv.lo and wider.hi >= iv.hi


def test_bootstrap_coverage_is_close_to_nominal_on_a_known_mean():
    # 200 samples of 80 episodes at p=0.5: the 95 % interval holds p about 95 % of the time
    rng = np.random.default_rng(0)
    hits = 0
    for i in range(200):
        values = (rng.random(80) < 0.5).astype(float)
        iv = bootstrap_mean(values, resamples=500, seed=i)
        hits += iv.lo <= 0.5 <= iv.hi
    assert 0.88 <= hits / 200 <= 0.99


def test_bootstrap_degenerate_cases():
    empty = bootstrap_mean([])
    assert empty.n == 0 and all(math.isnan(x) for x in (empty.estimate, empty.lo, empty.hi))
    one = bootstrap_mean([0.4])
    assert (one.estimate, one.lo, one.hi, one.n) == (0.4, 0.4, 0.4, 1)
    allwin = bootstrap_mean([1.0] * 50)
    assert (allwin.estimate, allwin.lo, allwin.hi) == (1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        bootstrap_mean([1.0, math.nan])
    with pytest.raises(ValueError, match="resamples"):
        bootstrap_mean([1.0, 0.0], resamples=0)
    with pytest.raises(ValueError, match="level"):
        bootstrap_mean([1.0, 0.0], level=1.0)


def test_bootstrap_chunking_does_not_change_the_draws(monkeypatch):
    import procompnav.core.stats as stats

    values = np.arange(50, dtype=float)
    whole = bootstrap_mean(values, resamples=300, seed=1)
    monkeypatch.setattr(stats, "_CHUNK_VALUES", 50 * 7)  # 7 resamples per chunk
    assert bootstrap_mean(values, resamples=300, seed=1) == whole


def test_paired_difference_interval():
    a = [1, 1, 1, 1, 0, 1, 1, 0, 1, 1] * 5
    b = [1, 0, 1, 0, 0, 1, 0, 0, 1, 1] * 5
    iv = paired_bootstrap_diff(a, b, seed=0)
    assert iv.n == 50 and iv.estimate == pytest.approx(0.3)
    assert 0.0 < iv.lo < 0.3 < iv.hi  # b never beats a: the interval stays above 0
    same = paired_bootstrap_diff(a, a, seed=0)
    assert (same.estimate, same.lo, same.hi) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="differ in length"):
        paired_bootstrap_diff([1, 0], [1])


def test_sign_flip_exact_and_monte_carlo():
    # all n differences positive: only the all-+ and all-- vectors reach the observed |sum|
    assert sign_flip_test([0.3] * 10) == 2 / 2**10
    assert sign_flip_test([0.2, -0.2, 0.0]) == 1.0
    assert sign_flip_test([]) == 1.0 and sign_flip_test([0.0, 0.0]) == 1.0
    # d = (1, 2, 3): |sum| = 6 reached by +++ and ---; 4 reached by ++- and --+ ... count by hand
    # sums: 6, 0, 2, -4, 4, -2, 0, -6 -> |.| >= 6: 2 of 8
    assert sign_flip_test([1.0, 2.0, 3.0]) == 0.25
    rng = np.random.default_rng(1)
    d = rng.normal(0.5, 1.0, 40)
    p = sign_flip_test(d, resamples=4000, seed=3)
    assert p == sign_flip_test(d, resamples=4000, seed=3)
    assert 0.0 < p < 0.05  # a shift of half a standard deviation over 40 pairs
    null = sign_flip_test(rng.normal(0.0, 1.0, 40), resamples=4000, seed=3)
    assert null > 0.01
    # the exact path and the Monte Carlo path agree on the same data
    small = [0.5, -0.1, 0.3, 0.2, 0.4, -0.2, 0.1, 0.6]
    assert sign_flip_test(small, resamples=20000, seed=0, exact_max_n=0) == pytest.approx(
        sign_flip_test(small), abs=0.01
    )


def test_interval_helpers():
    iv = Interval(0.5, 0.4, 0.7, 10)
    assert iv.half_width == pytest.approx(0.15)
    assert iv.scaled(100) == Interval(50.0, 40.0, 70.0, 10)


def test_paired_summary_known_answer_leaves_out_incomplete_pairs():
    # pairs 1 and 3 have a missing side; the complete ones are (4, 1), (6, 2), (5, 3), (3, 3)
    a = [4.0, None, 6.0, 7.0, 5.0, 3.0]
    b = [1.0, 2.0, 2.0, math.nan, 3.0, 3.0]
    s = paired_summary(a, b, resamples=500, seed=2)
    assert (s.a.n, s.b.n, s.diff.n) == (4, 4, 4)
    assert s.a.estimate == 4.5 and s.b.estimate == 2.25
    assert s.diff.estimate == 2.25  # (3 + 4 + 2 + 0) / 4
    # the difference's interval is the library's on the complete pairs, with the same seed
    assert s.diff == paired_bootstrap_diff([4, 6, 5, 3], [1, 2, 3, 3], resamples=500, seed=2)
    assert s.a == bootstrap_mean([4, 6, 5, 3], resamples=500, seed=2)
    # d = (3, 4, 2, 0): |sum| = 9 is reached only by the sign vectors +++? and ---? -> 4 of 16
    assert s.p == 4 / 16
    # a missing value is never read as 0: the same data with 0 in its place differs
    assert paired_summary([4.0, 0.0], [1.0, 2.0]).diff.estimate == 0.5  # (3 - 2) / 2
    assert paired_summary([4.0, None], [1.0, 2.0]).diff.estimate == 3.0


def test_paired_summary_without_complete_pairs_is_undefined_not_zero():
    s = paired_summary([None, 1.0], [2.0, None])
    assert (s.a.n, s.b.n, s.diff.n, s.p) == (0, 0, 0, 1.0)
    assert all(math.isnan(v) for iv in (s.a, s.b, s.diff) for v in (iv.estimate, iv.lo, iv.hi))
    xa, xb = complete_pairs([1, None, math.nan], [None, 2, 3])
    assert xa.shape == xb.shape == (0,)
    with pytest.raises(ValueError, match="differ in length"):
        complete_pairs([1.0], [1.0, 2.0])
