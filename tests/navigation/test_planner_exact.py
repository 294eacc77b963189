"""The planner's fast helpers give exactly what the plain numpy/scipy constructions give."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from procompnav.navigation import planner
from procompnav.navigation.planner import GridPlan

_SQUARE = ndimage.generate_binary_structure(2, 2)


def _graph_from_triplets(trav, step, node_cost=None):
    """The graph built edge list by edge list from COO triplets (the former construction)."""
    idx = np.full(trav.shape, -1, dtype=np.int64)
    n = int(trav.sum())
    idx[trav] = np.arange(n)
    h, w = trav.shape
    src, dst, wts = [], [], []
    for dr, dc, wgt in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, math.sqrt(2.0)), (1, -1, math.sqrt(2.0))):
        rs, rd = slice(0, h - dr), slice(dr, h)
        cs, cd = (slice(0, w - dc), slice(dc, w)) if dc >= 0 else (slice(-dc, w), slice(0, w + dc))
        ok = trav[rs, cs] & trav[rd, cd]
        if dr and dc:
            ok &= trav[rd, cs] & trav[rs, cd]
        src.append(idx[rs, cs][ok])
        dst.append(idx[rd, cd][ok])
        if node_cost is None:
            wts.append(np.full(int(ok.sum()), wgt * step))
        else:
            wts.append(wgt * step * 0.5 * (node_cost[rs, cs][ok] + node_cost[rd, cd][ok]))
    s, d, ww = np.concatenate(src), np.concatenate(dst), np.concatenate(wts)
    return csr_matrix((ww, (s, d)), shape=(n, n)), idx


@pytest.mark.parametrize("seed", range(6))
def test_graph_is_the_canonical_csr_of_the_triplets(seed):
    rng = np.random.default_rng(seed)
    for trial in range(40):
        h, w = (int(v) for v in rng.integers(1, 40, 2))
        trav = rng.random((h, w)) > rng.uniform(0.05, 0.6)
        if not trav.any():
            continue
        cost = None if trial % 2 else 1.0 + 2.0 * (rng.random((h, w)) > 0.5) + (rng.random((h, w)) > 0.7)
        want, want_idx = _graph_from_triplets(trav, 0.1, cost)
        got, got_idx = planner._graph(trav, 0.1, cost)
        np.testing.assert_array_equal(got_idx, want_idx)
        for a, b in ((got.indptr, want.indptr), (got.indices, want.indices), (got.data, want.data)):
            assert a.dtype == b.dtype
            np.testing.assert_array_equal(a, b)
        start = int(rng.integers(0, trav.sum()))
        d0, p0 = dijkstra(want, directed=False, indices=start, return_predecessors=True)
        d1, p1 = dijkstra(got, directed=False, indices=start, return_predecessors=True)
        np.testing.assert_array_equal(d1, d0)
        np.testing.assert_array_equal(p1, p0)


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_block_reductions_and_dilation(k):
    rng = np.random.default_rng(k)
    for h, w in ((1, 1), (5, 7), (23, 31)):
        a = rng.random((h * k, w * k)) > 0.3
        blocks = a.reshape(h, k, w, k)
        np.testing.assert_array_equal(planner._blocks(a, k, np.logical_and), blocks.all(axis=(1, 3)))
        np.testing.assert_array_equal(planner._blocks(a, k, np.logical_or), blocks.any(axis=(1, 3)))
        b = rng.random((h * k, w * k)) > 0.9
        want = ndimage.binary_dilation(b, structure=_SQUARE, iterations=k)
        np.testing.assert_array_equal(planner._dilate_square(b, k), want)


def _snap_reference(dist, block, radius):
    h, w = dist.shape
    r, c = int(block[0]), int(block[1])
    r0, r1 = max(r - radius, 0), min(r + radius + 1, h)
    c0, c1 = max(c - radius, 0), min(c + radius + 1, w)
    if r0 >= r1 or c0 >= c1 or not np.isfinite(dist[r0:r1, c0:c1]).any():
        return None
    yy, xx = np.mgrid[r0:r1, c0:c1]
    win = dist[r0:r1, c0:c1]
    score = np.where(np.isfinite(win), np.hypot(yy - r, xx - c) * 1e3 + win, np.inf)
    j = int(np.argmin(score))
    return (int(yy.ravel()[j]), int(xx.ravel()[j]))


def test_snap_matches_the_window_search():
    rng = np.random.default_rng(0)
    for _ in range(500):
        h, w = (int(v) for v in rng.integers(1, 25, 2))
        # ties on purpose: few distinct distances
        dist = np.where(rng.random((h, w)) < 0.5, np.inf, np.round(rng.random((h, w)) * 3, 1))
        plan = GridPlan(None, 0, 0, 2, dist > 0, dist, np.full((h, w), -1), None)  # type: ignore[arg-type]
        block = rng.integers(-4, 30, 2)
        radius = int(rng.integers(0, 5))
        assert plan._snap(block, radius) == _snap_reference(dist, block, radius)


def _approach_goal_reference(plan, points, cfg):
    """approach_goal's paper mode querying every reachable block (the former construction)."""
    from scipy.spatial import cKDTree

    reach = np.isfinite(plan.dist)
    rr, cc = np.nonzero(reach)
    centres = plan.block_centre(np.stack([rr, cc], axis=1))
    obj_d, _ = cKDTree(points).query(centres, k=1)
    inside = obj_d <= cfg.approach.stop_radius - cfg.map_resolution * cfg.planner_downsample
    if inside.any():
        j = np.nonzero(inside)[0]
        return centres[j[int(np.argmin(plan.dist[rr[j], cc[j]]))]]
    return centres[int(np.argmin(obj_d))]


def test_approach_goal_and_path_match_the_plain_search():
    from procompnav.navigation.config import ExplorationConfig
    from procompnav.navigation.maps import GridMap

    cfg = ExplorationConfig()
    gmap = GridMap(cfg, (0.0, 0.0), 0.18)
    rng = np.random.default_rng(3)
    for trial in range(150):
        h, w = (int(v) for v in rng.integers(5, 60, 2))
        trav = rng.random((h, w)) > 0.2
        graph, idx = planner._graph(trav, 0.1)
        start = tuple(int(v) for v in np.argwhere(trav)[0])
        dist, pred = dijkstra(graph, directed=False, indices=int(idx[start]), return_predecessors=True)
        nodes = np.flatnonzero(trav)
        plan = GridPlan(gmap, 390, 395, 2, trav, np.full((h, w), np.inf), np.full((h, w), -1), start)
        plan.dist.ravel()[nodes] = dist
        plan.pred.ravel()[nodes] = np.where(pred >= 0, nodes[np.maximum(pred, 0)], -1)
        # candidate points near, inside or far outside the planned crop
        centre = plan.block_centre(np.array([rng.uniform(-10, h + 10), rng.uniform(-10, w + 10)]))
        points = centre + rng.normal(scale=rng.choice([0.05, 0.5, 2.0]), size=(int(rng.integers(1, 40)), 2))
        got = planner.approach_goal(plan, points, cfg)
        want = _approach_goal_reference(plan, points, cfg)
        assert got is not None and got.tobytes() == want.tobytes(), trial
        path = plan.path_to(got, snap=0.0)
        chain_end = plan.block_of(got)
        node = int(chain_end[0]) * w + int(chain_end[1])
        chain = [node]
        while plan.pred.ravel()[node] >= 0:
            node = int(plan.pred.ravel()[node])
            chain.append(node)
        chain.reverse()
        want_path = plan.block_centre(np.stack([np.asarray(chain) // w, np.asarray(chain) % w], axis=1))
        assert path is not None and path.tobytes() == want_path.tobytes()
