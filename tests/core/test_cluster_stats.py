"""House-level (cluster bootstrap) intervals: the episodes of one house are not independent."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from procompnav.core.stats import (
    bootstrap_mean,
    cluster_bootstrap_mean,
    cluster_bootstrap_ratio,
    cluster_paired_diff,
    cluster_paired_ratio,
    cluster_sign_flip_test,
    cluster_sums,
    paired_bootstrap_diff,
    paired_summary,
)


def houses(n_houses=20, per_house=5, seed=0):
    """Successes that depend on the house (each house has its own rate), one label per episode."""
    rng = np.random.default_rng(seed)
    rates = rng.uniform(0.1, 0.9, n_houses)
    values = [float(rng.random() < rates[h]) for h in range(n_houses) for _ in range(per_house)]
    labels = [f"prochouse-s{h}" for h in range(n_houses) for _ in range(per_house)]
    return values, labels


def repeated(values, labels, k):
    """Every episode ``k`` times, in its own house (as if a house's episodes were played k times)."""
    return [v for v in values for _ in range(k)], [c for c in labels for _ in range(k)]


def test_duplicating_each_house_does_not_shrink_the_house_interval_but_shrinks_the_episode_one():
    values, labels = houses()
    base = cluster_bootstrap_mean(values, labels, seed=3)
    big_v, big_l = repeated(values, labels, 20)
    dup = cluster_bootstrap_mean(big_v, big_l, seed=3)
    assert dup.n == 20 * base.n and dup.clusters == base.clusters == 20
    # each house's sum and count scale alike: the same draws give the same interval
    assert (dup.estimate, dup.lo, dup.hi) == pytest.approx((base.estimate, base.lo, base.hi), abs=1e-12)
    # resampling episodes as if independent: 20 copies narrow it about sqrt(20) = 4.5 times
    ep, ep_dup = bootstrap_mean(values, seed=3), bootstrap_mean(big_v, seed=3)
    assert (ep_dup.hi - ep_dup.lo) < (ep.hi - ep.lo) / 3
    assert (dup.hi - dup.lo) > 3 * (ep_dup.hi - ep_dup.lo)


def test_one_house_duplicated_many_times_has_no_interval():
    values = [1.0, 0.0, 1.0, 1.0, 0.0] * 40  # 200 episodes, all in one house
    iv = cluster_bootstrap_mean(values, ["prochouse-s5"] * 200)
    assert (iv.estimate, iv.n, iv.clusters) == (0.6, 200, 1)
    assert not iv.available and math.isnan(iv.lo) and math.isnan(iv.hi)
    # the episode bootstrap would claim about +-7 points
    assert bootstrap_mean(values).hi - bootstrap_mean(values).lo < 0.15
    # so does a paired difference inside one house
    diff = cluster_paired_diff(values, [0.0] * 200, ["h"] * 200)
    assert diff.estimate == 0.6 and not diff.available
    assert cluster_sign_flip_test([1.0] * 200, ["h"] * 200) == 1.0  # one flip pair: +- reach it


def test_house_interval_is_wider_when_houses_differ_and_about_the_same_when_they_do_not():
    values, labels = houses(40, 5, seed=1)
    assert (
        cluster_bootstrap_mean(values, labels).half_width > 1.1 * bootstrap_mean(values).half_width
    )  # rates 0.1..0.9 per house: within-house correlation widens it
    rng = np.random.default_rng(2)
    iid = (rng.random(200) < 0.5).astype(float).tolist()
    ratio = cluster_bootstrap_mean(iid, labels).half_width / bootstrap_mean(iid).half_width
    assert 0.75 < ratio < 1.3  # no house effect: the two agree up to resampling noise


def test_a_cluster_interval_covers_a_known_mean_at_about_the_nominal_rate():
    # 150 worlds of 30 houses x 5 episodes; each house's rate ~ Beta around 0.5: the true mean is 0.5
    rng = np.random.default_rng(0)
    hits_house = hits_episode = 0
    labels = [h for h in range(30) for _ in range(5)]
    for i in range(150):
        rates = rng.beta(1.0, 1.0, 30)
        values = (rng.random(150) < np.repeat(rates, 5)).astype(float)
        iv = cluster_bootstrap_mean(values, labels, resamples=400, seed=i)
        ep = bootstrap_mean(values, resamples=400, seed=i)
        hits_house += iv.lo <= 0.5 <= iv.hi
        hits_episode += ep.lo <= 0.5 <= ep.hi
    assert hits_house / 150 >= 0.86  # the nominal 95 %, less the bootstrap's small-sample shortfall
    assert hits_episode / 150 < hits_house / 150  # episodes as independent: undercovers


def test_ratios_pool_numerators_and_denominators_per_house():
    # precision as a pooled rate: 3 good of 4, 1 of 4, 2 of 2 -> 6 / 10
    iv = cluster_bootstrap_ratio([3, 1, 2], [4, 4, 2], ["a", "b", "c"], resamples=500, seed=0)
    assert iv.estimate == 0.6 and iv.n == 3 and iv.clusters == 3 and 0.25 <= iv.lo < 0.6 < iv.hi <= 1.0
    spl = cluster_paired_ratio([0.4, 0.6, 0.2, 0.0], [0.2, 0.2, 0.2, 0.0], ["a", "a", "b", "c"], seed=0)
    assert spl.estimate == pytest.approx(2.0) and spl.lo <= spl.estimate <= spl.hi
    # a drawn set of houses whose reference sums to 0 makes an infinite ratio, not a crash
    inf = cluster_paired_ratio([0.5, 0.5], [0.0, 0.5], ["a", "b"], resamples=200, seed=0)
    assert inf.estimate == 2.0 and math.isinf(inf.hi) and inf.lo >= 1.0
    empty = cluster_bootstrap_ratio([], [], [])
    assert empty.n == 0 and math.isnan(empty.estimate)
    with pytest.raises(ValueError, match="cluster labels"):
        cluster_bootstrap_mean([1.0, 0.0], ["a"])
    with pytest.raises(ValueError, match="differ in length"):
        cluster_bootstrap_ratio([1.0], [1.0, 2.0], ["a"])


def test_cluster_sign_flip_flips_houses_not_episodes():
    # 4 houses of 5 episodes, each episode +1: episode flips give 2 / 2^20, house flips 2 / 2^4
    labels = [h for h in range(4) for _ in range(5)]
    assert cluster_sign_flip_test([1.0] * 20, labels) == 2 / 16
    s = paired_summary([1.0] * 20, [0.0] * 20, clusters=labels)
    assert s.p == 2 / 16 and s.diff.clusters == 4
    assert paired_summary([1.0] * 20, [0.0] * 20).p < 1e-3  # the episode-level test


def test_paired_summary_leaves_incomplete_pairs_and_their_houses_out():
    a = [1.0, None, 0.0, 1.0]
    b = [0.0, 1.0, math.nan, 0.0]
    s = paired_summary(a, b, clusters=["x", "y", "z", "w"], resamples=300, seed=1)
    assert (s.diff.n, s.diff.clusters) == (2, 2)  # houses y and z hold no complete pair
    assert s.diff == cluster_paired_diff([1.0, 1.0], [0.0, 0.0], ["x", "w"], resamples=300, seed=1)
    with pytest.raises(ValueError, match="cluster labels"):
        paired_summary([1.0], [0.0], clusters=["a", "b"])


label_lists = st.lists(st.sampled_from("abcdefg"), min_size=1, max_size=40)


@settings(max_examples=60, deadline=None)
@given(data=st.data(), labels=label_lists, k=st.integers(2, 6))
def test_property_repeating_every_episode_leaves_the_house_interval(data, labels, k):
    values = data.draw(st.lists(st.integers(0, 1), min_size=len(labels), max_size=len(labels)))
    base = cluster_bootstrap_mean(values, labels, resamples=200, seed=0)
    dup = cluster_bootstrap_mean(*repeated(values, labels, k), resamples=200, seed=0)
    assert dup.clusters == base.clusters == len(set(labels)) and dup.n == k * base.n
    if base.available:
        assert (dup.lo, dup.hi) == pytest.approx((base.lo, base.hi), abs=1e-9)
    else:
        assert not dup.available and base.clusters == 1


@settings(max_examples=60, deadline=None)
@given(data=st.data(), labels=label_lists)
def test_property_interval_lies_within_the_house_means_and_ignores_order(data, labels):
    values = data.draw(st.lists(st.floats(0.0, 1.0), min_size=len(labels), max_size=len(labels)))
    iv = cluster_bootstrap_mean(values, labels, resamples=200, seed=5)
    sums, counts = cluster_sums(values, labels)
    means = sums / counts
    if iv.available:
        assert means.min() - 1e-9 <= iv.lo <= iv.hi <= means.max() + 1e-9
    order = data.draw(st.permutations(range(len(labels))))
    shuffled = cluster_bootstrap_mean(
        [values[i] for i in order], [labels[i] for i in order], resamples=200, seed=5
    )
    assert (shuffled.lo, shuffled.hi) == pytest.approx((iv.lo, iv.hi), nan_ok=True, abs=1e-12)
    assert shuffled.estimate == pytest.approx(iv.estimate, abs=1e-12)


def test_each_episode_its_own_house_is_the_episode_bootstrap_in_distribution():
    rng = np.random.default_rng(4)
    a, b = rng.random(60), rng.random(60)
    own = cluster_paired_diff(a, b, list(range(60)), resamples=4000, seed=0)
    ep = paired_bootstrap_diff(a, b, resamples=4000, seed=0)
    assert own.estimate == pytest.approx(ep.estimate) and own.half_width == pytest.approx(
        ep.half_width, rel=0.1
    )
