"""Shortest paths on the agent's own grid (8-connected Dijkstra) and their conversion to discrete actions.

Planning runs on the map's touched bounding box (plus a margin), downsampled by
``planner_downsample`` with a conservative rule: a block is traversable only if every fine cell in
it is navigable. With ``unknown_traversable`` (default) unexplored cells are traversable
(optimistic planning: the agent finds out when it gets there and replans); otherwise a block also
needs an explored cell. Diagonal moves need both side neighbours free, so paths never cut corners.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.maps import GridMap
from procompnav.sim.types import Action, AgentPose

__all__ = ["GridPlan", "action_towards", "approach_goal", "plan_from", "wrap_angle"]

_SQUARE = ndimage.generate_binary_structure(2, 2)
# (row step, column step, length in blocks) of the edges from a block to its later neighbours,
# in increasing node id (row-major): right, lower left, below, lower right (see _graph)
_NEIGHBOURS = ((0, 1, 1.0), (1, -1, math.sqrt(2.0)), (1, 0, 1.0), (1, 1, math.sqrt(2.0)))


def wrap_angle(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _shift(a: np.ndarray, dr: int, dc: int) -> tuple[slice, slice, slice, slice]:
    h, w = a.shape
    rs = slice(0, h - dr)
    rd = slice(dr, h)
    if dc >= 0:
        cs, cd = slice(0, w - dc), slice(dc, w)
    else:
        cs, cd = slice(-dc, w), slice(0, w + dc)
    return rs, cs, rd, cd


def _blocks(a: np.ndarray, k: int, op: np.ufunc) -> np.ndarray:
    """``op`` (``np.logical_and`` / ``np.logical_or``) over each k x k block of the bool grid ``a``.

    Equal to ``a.reshape(h, k, w, k).all/any(axis=(1, 3))``; reducing over two strided axes is
    about 30 times slower in numpy than these k + k - 2 elementwise passes over strided views.
    """
    rows = a[0::k].copy()
    for i in range(1, k):
        op(rows, a[i::k], out=rows)
    out = rows[:, 0::k].copy()
    for j in range(1, k):
        op(out, rows[:, j::k], out=out)
    return out


def _graph(
    trav: np.ndarray, step: float, node_cost: np.ndarray | None = None
) -> tuple[csr_matrix, np.ndarray]:
    """The 8-connected graph of the traversable blocks as a canonical CSR matrix, and node ids.

    Each edge is stored once, from its first block in row-major order (``directed=False``
    makes it two-way). Node ids follow row-major order, and a block's neighbours after it are,
    in increasing id: right, lower left, below, lower right. Stacking the four edge masks in
    that order and flattening lists the edges sorted by (source, target), i.e. the canonical
    CSR layout that building from COO triplets produced (same indptr, indices and data), without
    the triplets' sort.
    """
    h, w = trav.shape
    idx = np.full(trav.shape, -1, dtype=np.int64)
    pos = np.flatnonzero(trav)  # node id -> flat block index
    n = pos.size
    idx.ravel()[pos] = np.arange(n)
    row, col = np.divmod(pos, w)
    flat_trav = trav.ravel()
    cost = None if node_cost is None else np.asarray(node_cost, dtype=np.float64).ravel()
    cost_pos = None if cost is None else cost[pos]
    ok = np.zeros((n, 4), dtype=bool)
    dst = np.zeros((n, 4), dtype=np.int64)
    wts = np.zeros((n, 4))
    for slot, (dr, dc, wgt) in enumerate(_NEIGHBOURS):
        inside = (row + dr < h) & (col + dc >= 0) & (col + dc < w)
        nb = np.where(inside, pos + dr * w + dc, 0)
        sel = inside & flat_trav[nb]
        if dr and dc:  # no corner cutting: both orthogonal neighbours must be free too
            sel &= flat_trav[np.where(inside, pos + dr * w, 0)] & flat_trav[np.where(inside, pos + dc, 0)]
        ok[:, slot] = sel
        dst[:, slot] = idx.ravel()[nb]
        if cost is None or cost_pos is None:
            wts[:, slot] = wgt * step
        else:  # mean of the two blocks' cost multipliers
            wts[:, slot] = wgt * step * 0.5 * (cost_pos + cost[nb])
    indptr = np.zeros(n + 1, dtype=np.int64)
    # edges per node: four int additions (a bool sum along the short axis is ~10x slower)
    counts = ok[:, 0].astype(np.int64)
    for slot in range(1, 4):
        counts += ok[:, slot]
    np.cumsum(counts, out=indptr[1:])
    indices = dst[ok]
    data = wts[ok]
    return csr_matrix((data, indices, indptr), shape=(n, n)), idx


def _dilate_square(a: np.ndarray, iterations: int) -> np.ndarray:
    """``ndimage.binary_dilation(a, 3 x 3 square, iterations)`` by shifted ORs (outside = empty)."""
    out = a.copy()
    for _ in range(iterations):
        rows = out.copy()
        rows[1:] |= out[:-1]
        rows[:-1] |= out[1:]
        out = rows.copy()
        out[:, 1:] |= rows[:, :-1]
        out[:, :-1] |= rows[:, 1:]
    return out


@functools.lru_cache(maxsize=16)
def _offset_lengths(radius: int) -> np.ndarray:
    """(2r+1, 2r+1) ``hypot(dy, dx)`` of the block offsets within ``radius`` (read-only)."""
    yy, xx = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    out = np.hypot(yy, xx)
    out.flags.writeable = False
    return out


@dataclass
class GridPlan:
    """One single-source Dijkstra run from the agent on a (downsampled) crop of the map.

    Attributes:
        gmap: the map planned on.
        r0, c0: fine-grid cell of the crop's corner.
        k: downsampling factor (block size in fine cells).
        trav: (h, w) bool traversable blocks.
        dist: (h, w) path length in metres from the start block, ``inf`` where unreachable.
        pred: (h, w) int flat index of each block's predecessor block, -1 for none.
        start: (row, col) start block, or None if no traversable block was near the agent.
    """

    gmap: GridMap
    r0: int
    c0: int
    k: int
    trav: np.ndarray
    dist: np.ndarray
    pred: np.ndarray
    start: tuple[int, int] | None

    def block_of(self, xy: np.ndarray) -> np.ndarray:
        """World points (..., 2) -> (row, col) blocks of this plan (may be out of range)."""
        cell = self.gmap.world_to_cell(xy)
        return np.stack([(cell[..., 0] - self.r0) // self.k, (cell[..., 1] - self.c0) // self.k], axis=-1)

    def block_centre(self, blocks: np.ndarray) -> np.ndarray:
        """Blocks (..., 2) -> world xy (..., 2) of their centres."""
        blocks = np.asarray(blocks, dtype=np.float64)
        res = self.gmap.resolution
        x = self.gmap.origin[0] + (self.c0 + (blocks[..., 1] + 0.5) * self.k) * res
        y = self.gmap.origin[1] + (self.r0 + (blocks[..., 0] + 0.5) * self.k) * res
        return np.stack([x, y], axis=-1)

    def _snap(self, block: np.ndarray, radius_blocks: int) -> tuple[int, int] | None:
        """The reachable block nearest (by path length) to ``block`` within a square window."""
        h, w = self.dist.shape
        r, c = int(block[0]), int(block[1])
        r0, r1 = max(r - radius_blocks, 0), min(r + radius_blocks + 1, h)
        c0, c1 = max(c - radius_blocks, 0), min(c + radius_blocks + 1, w)
        if r0 >= r1 or c0 >= c1:
            return None
        win = self.dist[r0:r1, c0:c1]
        finite = np.isfinite(win)
        if not finite.any():
            return None
        # Prefer the geometrically closest reachable block, then the shorter path.
        offsets = _offset_lengths(radius_blocks)[
            r0 - r + radius_blocks : r1 - r + radius_blocks, c0 - c + radius_blocks : c1 - c + radius_blocks
        ]
        score = np.where(finite, offsets * 1e3 + win, np.inf)
        j = int(np.argmin(score))
        return (r0 + j // (c1 - c0), c0 + j % (c1 - c0))

    def distances(self, xy: np.ndarray, snap: float = 0.25) -> np.ndarray:
        """Path lengths (metres) to world points (K, 2), ``inf`` where unreachable.

        Each point is snapped to the nearest reachable block within ``snap`` metres.
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        rad = max(int(math.ceil(snap / (self.k * self.gmap.resolution))), 0)
        out = np.full(xy.shape[0], np.inf)
        for i, b in enumerate(self.block_of(xy)):
            s = self._snap(b, rad)
            if s is not None:
                out[i] = self.dist[s]
        return out

    def path_to(self, xy: np.ndarray, snap: float = 0.25) -> np.ndarray | None:
        """World points (N, 2) of the path from the start block to ``xy``, or None if unreachable."""
        rad = max(int(math.ceil(snap / (self.k * self.gmap.resolution))), 0)
        goal = self._snap(self.block_of(np.asarray(xy, dtype=np.float64)), rad)
        if goal is None or self.start is None:
            return None
        w = self.dist.shape[1]
        node = goal[0] * w + goal[1]
        chain = [node]
        pred = self.pred.ravel()
        node = int(pred[node])
        while node >= 0:
            chain.append(node)
            node = int(pred[node])
        chain.reverse()
        blocks = np.stack([np.asarray(chain) // w, np.asarray(chain) % w], axis=1)
        return self.block_centre(blocks)


def plan_from(
    gmap: GridMap,
    start_xy: tuple[float, float],
    downsample: int = 2,
    unknown_traversable: bool = True,
    margin_cells: int = 20,
    start_snap: float = 0.6,
    include_xy: np.ndarray | None = None,
    clearance: float = 0.0,
    clearance_penalty: float = 0.0,
    unseen_penalty: float = 0.0,
) -> GridPlan:
    """Single-source Dijkstra from ``start_xy`` over the map's touched region.

    Args:
        gmap: the agent's map.
        start_xy: agent position (world metres).
        downsample: block size in fine cells.
        unknown_traversable: plan through unexplored cells (optimistic).
        margin_cells: fine cells added around the touched bounding box.
        start_snap: if the agent's block is blocked (e.g. after a collision mark), start from the
            nearest traversable block within this distance (metres).
        include_xy: optional (K, 2) world points the crop must contain (e.g. goals).
        clearance: blocks within this distance (metres) of a non-traversable block cost
            ``1 + clearance_penalty`` times more, so paths keep off walls where there is room.
        clearance_penalty: the extra cost factor near obstacles (0 = plain shortest paths).
        unseen_penalty: extra cost factor of blocks never actually in view (``gmap.seen``): low
            obstacles close to the camera are below its view, so paths prefer floor seen from afar.

    Returns:
        The plan (``start`` None and all distances ``inf`` if no start block was found).
    """
    r0, r1, c0, c1 = gmap.crop(margin_cells)
    pts = [np.asarray(start_xy, dtype=np.float64).reshape(1, 2)]
    if include_xy is not None and len(include_xy):
        pts.append(np.asarray(include_xy, dtype=np.float64).reshape(-1, 2))
    cells = gmap.world_to_cell(np.concatenate(pts))
    r0 = max(min(r0, int(cells[:, 0].min()) - margin_cells), 0)
    c0 = max(min(c0, int(cells[:, 1].min()) - margin_cells), 0)
    r1 = min(max(r1, int(cells[:, 0].max()) + margin_cells + 1), gmap.size)
    c1 = min(max(c1, int(cells[:, 1].max()) + margin_cells + 1), gmap.size)
    k = downsample
    h, w = -(-(r1 - r0) // k), -(-(c1 - c0) // k)
    r1, c1 = min(r0 + h * k, gmap.size), min(c0 + w * k, gmap.size)
    nav = np.zeros((h * k, w * k), dtype=bool)
    nav[: r1 - r0, : c1 - c0] = ~gmap.inflated[r0:r1, c0:c1]
    trav = _blocks(nav, k, np.logical_and)
    if not unknown_traversable:
        exp = np.zeros_like(nav)
        exp[: r1 - r0, : c1 - c0] = gmap.explored[r0:r1, c0:c1]
        trav &= _blocks(exp, k, np.logical_or)
    plan = GridPlan(gmap, r0, c0, k, trav, np.full((h, w), np.inf), np.full((h, w), -1, dtype=np.int64), None)
    sb = plan.block_of(np.asarray(start_xy, dtype=np.float64))
    start: tuple[int, int] | None = None
    if 0 <= sb[0] < h and 0 <= sb[1] < w and trav[sb[0], sb[1]]:
        start = (int(sb[0]), int(sb[1]))
    else:
        rad = int(math.ceil(start_snap / (k * gmap.resolution)))
        ra, rb = max(int(sb[0]) - rad, 0), min(int(sb[0]) + rad + 1, h)
        ca, cb = max(int(sb[1]) - rad, 0), min(int(sb[1]) + rad + 1, w)
        if ra < rb and ca < cb and trav[ra:rb, ca:cb].any():
            yy, xx = np.mgrid[ra:rb, ca:cb]
            d = np.where(trav[ra:rb, ca:cb], np.hypot(yy - sb[0], xx - sb[1]), np.inf)
            j = int(np.argmin(d))
            start = (int(yy.ravel()[j]), int(xx.ravel()[j]))
    if start is None:
        return plan
    node_cost = None
    n_clear = int(round(clearance / (k * gmap.resolution)))
    if n_clear > 0 and clearance_penalty > 0:
        near = _dilate_square(~trav, n_clear)
        node_cost = 1.0 + clearance_penalty * near
    if unseen_penalty > 0:
        seen = np.zeros_like(nav)
        seen[: r1 - r0, : c1 - c0] = gmap.seen[r0:r1, c0:c1]
        unseen = ~_blocks(seen, k, np.logical_or)
        node_cost = (1.0 if node_cost is None else node_cost) + unseen_penalty * unseen
    graph, idx = _graph(trav, k * gmap.resolution, node_cost)
    dist, pred = dijkstra(graph, directed=False, indices=int(idx[start]), return_predecessors=True)
    nodes = np.nonzero(trav.ravel())[0]  # node id -> flat block index
    plan.dist.ravel()[nodes] = dist
    pred_flat = np.where(pred >= 0, nodes[np.maximum(pred, 0)], -1)
    plan.pred.ravel()[nodes] = pred_flat
    plan.start = start
    return plan


def approach_goal(plan: GridPlan, points: np.ndarray, cfg: ExplorationConfig) -> np.ndarray | None:
    """The block to drive to for a candidate with world points ``points`` (N, 2), or None.

    ``approach="paper"``: among reachable blocks within its ``stop_radius`` (minus one block, so
    that arriving puts the agent inside the radius) of any point, the one with the shortest path;
    if there is none, the reachable block nearest to the points. ``"reference"``: the reachable
    block nearest to the points' centroid (authors' code §3.10's goal is the centroid itself).
    """
    reach = np.isfinite(plan.dist)
    if not reach.any():
        return None
    rr, cc = np.divmod(np.flatnonzero(reach), reach.shape[1])  # = np.nonzero, faster
    centres = plan.block_centre(np.stack([rr, cc], axis=1))
    if cfg.approach.name == "reference":
        return centres[int(np.argmin(np.hypot(*(centres - points.mean(axis=0)).T)))]
    tree = cKDTree(points)
    limit = cfg.approach.stop_radius - cfg.map_resolution * cfg.planner_downsample
    # Only blocks within ``limit`` of the points' bounding box (plus a margin far above rounding)
    # can be within ``limit`` of a point: query those first, the same distances as querying all
    # (each query is answered on its own), in the same order, so the same block wins.
    lo = points.min(axis=0) - (limit + 1e-6)
    hi = points.max(axis=0) + (limit + 1e-6)
    near = np.flatnonzero(np.all((centres >= lo) & (centres <= hi), axis=1))
    if near.size:
        near_d, _ = tree.query(centres[near], k=1)
        j = near[near_d <= limit]
        if j.size:
            return centres[j[int(np.argmin(plan.dist[rr[j], cc[j]]))]]
    obj_d, _ = tree.query(centres, k=1)  # none within reach: the nearest reachable block
    return centres[int(np.argmin(obj_d))]


def action_towards(pose: AgentPose, path: np.ndarray, lookahead: float, turn_angle_deg: float) -> Action:
    """Discrete action following ``path`` (N, 2) world points from the agent.

    The look-ahead point is the first path point at least ``lookahead`` metres from the agent (the
    last point if none is); the agent turns until it faces it within half a turn step, then moves
    forward.
    """
    d = np.hypot(path[:, 0] - pose.x, path[:, 1] - pose.y)
    far = np.nonzero(d >= lookahead)[0]
    target = path[far[0]] if far.size else path[-1]
    err = wrap_angle(math.atan2(target[1] - pose.y, target[0] - pose.x) - pose.yaw)
    half = math.radians(turn_angle_deg) / 2.0
    if err > half:
        return Action.TURN_LEFT
    if err < -half:
        return Action.TURN_RIGHT
    return Action.MOVE_FORWARD
