"""Navigable grid, geodesic distance fields and goal view points of a ProcHouse house.

The grid marks a cell navigable when a disc of the agent radius at its centre clears every box that
reaches between the floor (+2 cm) and the agent height. Geodesic distances are shortest paths on the
8-connected grid (edge costs res and res·√2, no corner cutting), computed by Dijkstra
(``scipy.sparse.csgraph``) from a set of source cells, so the per-step distance to the goal is a
table lookup. They over-estimate the Euclidean shortest path by at most ~8 % (8-connectivity).
"""

from __future__ import annotations

import math

import numpy as np

from procompnav.sim.prochouse.house import House
from procompnav.sim.prochouse.raycast import cast_rays

__all__ = ["FLOOR_CLEARANCE", "NavGrid", "obstacle_rects", "point_rect_distance"]

FLOOR_CLEARANCE = 0.02  # boxes lower than this (floors, rugs) do not block the agent


def point_rect_distance(xy: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (M, 2) to rectangles (N, 4) ``[x0, y0, x1, y1]`` → (M, N)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 1, 2)
    r = np.asarray(rects, dtype=np.float64).reshape(1, -1, 4)
    dx = np.maximum(np.maximum(r[..., 0] - xy[..., 0], xy[..., 0] - r[..., 2]), 0.0)
    dy = np.maximum(np.maximum(r[..., 1] - xy[..., 1], xy[..., 1] - r[..., 3]), 0.0)
    return np.hypot(dx, dy)


def obstacle_rects(house: House, agent_height: float) -> np.ndarray:
    """Floor rectangles (N, 4) ``[x0, y0, x1, y1]`` of the boxes that block an agent of ``agent_height``."""
    b = house.boxes
    return b[(b[:, 5] > FLOOR_CLEARANCE) & (b[:, 2] < agent_height)][:, [0, 1, 3, 4]]


class NavGrid:
    """The navigable grid of one house for one agent radius.

    Attributes:
        resolution: cell size (m).
        origin: world (x, y) of the corner of cell (0, 0).
        navigable: (ny, nx) bool, free cells.
        main: (ny, nx) bool, the largest connected component of ``navigable`` (episodes live here).
    """

    def __init__(
        self, house: House, agent_radius: float, agent_height: float, resolution: float = 0.05
    ) -> None:
        from scipy import ndimage

        self.house = house
        self.agent_radius = agent_radius
        self.resolution = res = resolution
        self.origin = np.array([-0.25, -0.25])
        nx = int(math.ceil((house.width + 0.5) / res))
        ny = int(math.ceil((house.depth + 0.5) / res))
        xs = self.origin[0] + (np.arange(nx) + 0.5) * res
        ys = self.origin[1] + (np.arange(ny) + 0.5) * res
        free = np.zeros((ny, nx), dtype=bool)
        free[np.ix_((ys > 0) & (ys < house.depth), (xs > 0) & (xs < house.width))] = True
        self.obstacle_rects = obstacle_rects(house, agent_height)
        for x0, y0, x1, y1 in self.obstacle_rects:
            i0, i1 = np.searchsorted(xs, [x0 - agent_radius, x1 + agent_radius])
            j0, j1 = np.searchsorted(ys, [y0 - agent_radius, y1 + agent_radius])
            if i0 >= i1 or j0 >= j1:
                continue
            dx = np.maximum(np.maximum(x0 - xs[i0:i1], xs[i0:i1] - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - ys[j0:j1], ys[j0:j1] - y1), 0.0)
            free[j0:j1, i0:i1] &= (dy[:, None] ** 2 + dx[None, :] ** 2) >= agent_radius**2
        self.navigable = free
        # 4-connected labelling equals the graph's connectivity: diagonals never cut corners
        labels, n = ndimage.label(free)
        if n == 0:
            self.main = np.zeros_like(free)
        else:
            sizes = np.bincount(labels.ravel())[1:]
            self.main = labels == (1 + int(np.argmax(sizes)))
        self.xs, self.ys = xs, ys
        # nearest main-component cell of every cell (for snapping positions)
        _, self._nearest = ndimage.distance_transform_edt(~self.main, return_indices=True)
        self._build_graph()

    def _build_graph(self) -> None:
        from scipy.sparse import coo_matrix

        m = self.main
        ny, nx = m.shape
        index = np.full(m.shape, -1, dtype=np.int64)
        index[m] = np.arange(int(m.sum()))
        self._index = index
        rows, cols, costs = [], [], []
        res = self.resolution
        for dy, dx, cost in (
            (0, 1, res),
            (1, 0, res),
            (1, 1, res * math.sqrt(2)),
            (1, -1, res * math.sqrt(2)),
        ):
            ra, rb = slice(0, ny - dy), slice(dy, ny)
            ca, cb = (slice(0, nx - dx), slice(dx, nx)) if dx >= 0 else (slice(1, nx), slice(0, nx - 1))
            ok = m[ra, ca] & m[rb, cb]
            if dy and dx:  # no corner cutting: both orthogonal neighbours must be free
                ok &= m[rb, ca] & m[ra, cb]
            rows.append(index[ra, ca][ok])
            cols.append(index[rb, cb][ok])
            costs.append(np.full(int(ok.sum()), cost))
        n = int(m.sum())
        self._graph = coo_matrix(
            (np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        ).tocsr()

    # ---- coordinates --------------------------------------------------------------------------
    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) indices of world points (M, 2), clipped to the grid."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        col = np.clip(
            np.floor((xy[:, 0] - self.origin[0]) / self.resolution).astype(np.int64),
            0,
            self.main.shape[1] - 1,
        )
        row = np.clip(
            np.floor((xy[:, 1] - self.origin[1]) / self.resolution).astype(np.int64),
            0,
            self.main.shape[0] - 1,
        )
        return row, col

    def snap(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of the nearest main-component cell of each world point (M, 2)."""
        row, col = self.cell_of(xy)
        return self._nearest[0][row, col], self._nearest[1][row, col]

    def cell_center(self, row: np.ndarray, col: np.ndarray) -> np.ndarray:
        """World (x, y) of cell centres, (M, 2)."""
        return np.stack([self.xs[col], self.ys[row]], axis=-1)

    def in_main(self, xy: np.ndarray) -> np.ndarray:
        """Whether world points (M, 2) lie in main-component cells."""
        row, col = self.cell_of(xy)
        return self.main[row, col]

    # ---- geodesics --------------------------------------------------------------------------
    def distance_field(self, sources_xy: np.ndarray) -> np.ndarray:
        """Geodesic distance (m) from the nearest source to every cell, (ny, nx); inf where unreachable.

        Sources are snapped to their nearest main-component cell.
        """
        from scipy.sparse.csgraph import dijkstra

        out = np.full(self.main.shape, np.inf)
        src = np.asarray(sources_xy, dtype=np.float64).reshape(-1, 2)
        if len(src) == 0 or not self.main.any():
            return out
        row, col = self.snap(src)
        idx = np.unique(self._index[row, col])
        dist = dijkstra(self._graph, directed=False, indices=idx, min_only=True)
        out[self.main] = dist
        return out

    def lookup(self, field: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Distances of world points (M, 2) in ``field``, at their nearest main-component cell."""
        row, col = self.snap(xy)
        return field[row, col]

    # ---- view points ------------------------------------------------------------------------
    def view_points(
        self, instance_id: int, radius: float, camera_height: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Main-component cells (every second row/column) within ``radius`` of the object's footprint that see it.

        Line of sight is tested from the camera (cell centre at ``camera_height``) to six points of
        the object's box (centre, top centre, four side-face centres); a point counts as seen when
        the first box the ray enters belongs to the object. The seen fraction is returned as the
        CoIN ``iou`` stand-in.

        Returns:
            ``points`` (M, 2) world (x, y) and ``visibility`` (M,) in (0, 1].
        """
        obj = self.house.scene_graph.object(instance_id)
        lo, hi = np.array(obj.bbox_min), np.array(obj.bbox_max)
        rect = np.array([lo[0], lo[1], hi[0], hi[1]])
        # candidates on a 2-cell lattice: view points 2 cells apart are plenty as distance sources
        lattice = np.zeros_like(self.main)
        lattice[::2, ::2] = True
        rows, cols = np.nonzero(self.main & lattice)
        pts = self.cell_center(rows, cols)
        near = point_rect_distance(pts, rect[None])[:, 0] <= radius
        pts = pts[near]
        if len(pts) == 0:
            return np.zeros((0, 2)), np.zeros(0)
        c = (lo + hi) / 2
        e = (hi - lo) / 2 * 0.98
        targets = np.array(
            [c, c + [0, 0, e[2]], c + [e[0], 0, 0], c - [e[0], 0, 0], c + [0, e[1], 0], c - [0, e[1], 0]]
        )
        cams = np.concatenate([pts, np.full((len(pts), 1), camera_height)], axis=1)
        o = np.repeat(cams, len(targets), axis=0)
        d = np.tile(targets, (len(pts), 1)) - o
        # only boxes in the region spanned by cameras and object can block
        span_lo = np.minimum(cams.min(0), lo) - 0.01
        span_hi = np.maximum(cams.max(0), hi) + 0.01
        b = self.house.boxes
        sel = np.nonzero(np.all(b[:, :3] <= span_hi, axis=1) & np.all(b[:, 3:] >= span_lo, axis=1))[0]
        t, idx = cast_rays(o, d, b[sel])
        seen = (idx >= 0) & (t <= 1.0 + 1e-6)
        seen &= self.house.box_ids[sel][np.maximum(idx, 0)] == instance_id
        vis = seen.reshape(len(pts), len(targets)).mean(axis=1)
        keep = vis > 0
        return pts[keep], vis[keep]
