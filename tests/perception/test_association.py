import numpy as np
import pytest
from scipy.spatial.distance import cdist

from procompnav.perception.association import CloudIndex, assign, merge_clouds, overlap_ratio
from procompnav.perception.backproject import voxel_downsample
from procompnav.perception.config import PoolConfig

EPS = 0.03


def _plane(x0, x1, y0, y1, z=0.5, step=0.02):
    xs, ys = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
    return np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, z)], 1).astype(np.float32)


def _brute(a, b, eps):
    d = cdist(a, b)
    return max((d.min(1) < eps).mean(), (d.min(0) < eps).mean())


@pytest.mark.parametrize("seed", range(5))
def test_overlap_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 0.5, (400, 3)).astype(np.float32)
    b = (a[rng.choice(400, 250, replace=False)] + rng.normal(0, 0.02, (250, 3))).astype(np.float32)
    b = np.concatenate([b, rng.uniform(0.3, 0.9, (150, 3)).astype(np.float32)])
    got, matched = overlap_ratio(CloudIndex(a), CloudIndex(b), EPS)
    assert got == pytest.approx(_brute(a, b, EPS))
    np.testing.assert_array_equal(matched, cdist(a, b).min(1) < EPS)


def test_overlap_is_max_of_directed_fractions():
    big = _plane(0, 1, 0, 1)
    part = big[big[:, 0] < 0.2]
    # every point of the part has a neighbour, only ~20 % of the big cloud does: max = 1
    assert overlap_ratio(CloudIndex(part), CloudIndex(big), EPS)[0] == 1.0
    assert overlap_ratio(CloudIndex(big), CloudIndex(part), EPS)[0] == 1.0
    far = CloudIndex(big + np.float32([5, 0, 0]))
    assert overlap_ratio(CloudIndex(big), far, EPS)[0] == 0.0
    assert overlap_ratio(CloudIndex(np.zeros((0, 3))), far, EPS)[0] == 0.0


def test_tree_is_cached_until_the_cloud_changes():
    idx = CloudIndex(_plane(0, 1, 0, 1))
    q = CloudIndex(_plane(0, 0.5, 0, 0.5))
    for _ in range(3):
        overlap_ratio(q, idx, EPS)
    assert idx.builds == 1
    idx.set_points(_plane(0, 1.2, 0, 1))
    overlap_ratio(q, idx, EPS)
    assert idx.builds == 2


def test_assign_threshold_best_and_bbox_skip():
    cfg = PoolConfig()
    base = _plane(0, 1, 0, 1)
    cands = [
        (1, CloudIndex(base[base[:, 0] < 0.5])),  # left half
        (2, CloudIndex(base)),  # the whole plane
        (3, CloudIndex(base + np.float32([10, 0, 0]))),  # far away: box test skips it
    ]
    det = CloudIndex(base[(base[:, 0] > 0.3) & (base[:, 0] < 0.9)])
    res = assign(det, cands, cfg)
    assert res.candidate_id == 2 and res.rule == "overlap" and res.overlap == 1.0
    assert res.compared == 2 and res.matched.all()
    # a detection 0.5 m away in z never overlaps: new candidate
    res = assign(CloudIndex(base + np.float32([0, 0, 0.5])), cands, cfg)
    assert res.candidate_id is None and res.rule == "new"


def test_assign_threshold_is_inclusive_and_ties_go_to_lower_id():
    cfg = PoolConfig(overlap_threshold=0.3)
    base = _plane(0, 1, 0, 1)
    det = CloudIndex(base)
    same = [(5, CloudIndex(base.copy())), (4, CloudIndex(base.copy()))]
    assert assign(det, same, cfg).candidate_id == 4
    # an overlap exactly at the threshold is assigned (paper App. B: 'at least 0.3')
    part = CloudIndex(np.concatenate([base[base[:, 0] < 0.29], base[base[:, 0] < 0.29][:1] + 5]))
    ratio, _ = overlap_ratio(det, part, EPS)
    res = assign(det, [(1, part)], PoolConfig(overlap_threshold=ratio))
    assert res.candidate_id == 1


def test_centroid_fallback_option():
    base = _plane(0, 1, 0, 1)
    near = [(1, CloudIndex(base + np.float32([0, 0, 0.3])))]
    det = CloudIndex(base)
    assert assign(det, near, PoolConfig()).candidate_id is None
    res = assign(det, near, PoolConfig(centroid_fallback_m=1.0))
    assert res.candidate_id == 1 and res.rule == "centroid"


def test_merge_appends_only_unmatched_and_caps():
    cfg = PoolConfig(max_points=10_000)
    old = voxel_downsample(_plane(0, 1, 0, 1), cfg.voxel_size)
    new = voxel_downsample(_plane(0.5, 1.5, 0, 1), cfg.voxel_size)
    _, matched = overlap_ratio(CloudIndex(new), CloudIndex(old), EPS)
    merged = merge_clouds(old, new, matched, cfg, np.random.default_rng(0))
    assert merged[:, 0].min() < 0.05 and merged[:, 0].max() > 1.4
    assert len(merged) == len(voxel_downsample(np.concatenate([old, new[~matched]]), cfg.voxel_size))
    capped = merge_clouds(old, new, matched, PoolConfig(max_points=50), np.random.default_rng(0))
    assert len(capped) == 50
