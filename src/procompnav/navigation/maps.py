"""Top-down obstacle, navigable and explored (fog-of-war) grids built incrementally from depth frames.

The grid is a fixed square of ``map_extent`` metres centred on the episode start (40 m by default,
enough for a 250 m² house from any start). Cell ``(r, c)`` covers world
``x in [x0 + c*res, x0 + (c+1)*res)`` and ``y in [y0 + r*res, y0 + (r+1)*res)``, so row index grows
with y (an image of the grid shows the world mirrored vertically). Points outside the extent are
dropped. Only depth, intrinsics and ``camera_to_world`` are used (no simulator ground truth).

Per frame (vectorised, on every ``depth_stride``-th pixel):

1. back-project to the world (z up, floor at z = 0) and mark cells holding points whose height lies
   in ``[obstacle_min_height, obstacle_max_height]`` as obstacles;
2. re-dilate the obstacles by the agent radius only around the newly marked cells;
3. reveal the fog of war: cast rays over the horizontal field of view (enough rays that neighbours
   are at most one cell apart at ``max_depth``), each clipped by the nearest obstacle point of its
   image column (or the farthest return, or ``max_depth`` for returns beyond it and, with
   ``no_return_as_free``, for pixels without a return) and by obstacle cells already on the map.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from procompnav.navigation.config import ExplorationConfig
from procompnav.sim.types import CameraIntrinsics

__all__ = ["GridMap", "disk"]

# New obstacle cells up to which add_obstacles stamps footprints instead of dilating a box.
_FEW_NEW_CELLS = 64


def _unwrap(p: np.ndarray) -> np.ndarray:
    """``np.unwrap(p)`` of a 1-D array, without its arithmetic when no step reaches pi.

    Then np.unwrap adds a cumulative correction of zeros to ``p[1:]``; adding 0.0 here gives
    the same array (signed zeros included). Otherwise (or with NaNs) np.unwrap itself.
    """
    if p.size > 1:
        dd = np.diff(p)
        if float(np.abs(dd).max()) < math.pi:
            up = p.copy()
            up[1:] = p[1:] + 0.0
            return up
    return np.unwrap(p)


def dilate_rows(seed: np.ndarray, half_widths: tuple[tuple[int, int], ...]) -> np.ndarray:
    """Binary dilation of ``seed`` by a footprint given as one centred run of cells per row.

    ``half_widths`` holds ``(dy, hw)``: row ``dy`` of the footprint (relative to its centre)
    covers columns ``-hw .. hw``, as every row of a :func:`disk` does. The result equals
    ``ndimage.binary_dilation(seed, structure=footprint)`` (outside the array counts as empty):
    the union over the rows of the seed dilated horizontally by ``hw`` and shifted by ``dy``,
    a few shifted ORs per row instead of a pass over the footprint per cell.
    """
    h, _ = seed.shape
    out = np.zeros_like(seed)
    across: dict[int, np.ndarray] = {}
    for dy, hw in half_widths:
        if abs(dy) >= h:
            continue
        row = across.get(hw)
        if row is None:
            row = seed.copy()
            for dx in range(1, hw + 1):
                row[:, dx:] |= seed[:, :-dx]
                row[:, :-dx] |= seed[:, dx:]
            across[hw] = row
        if dy >= 0:
            out[dy:] |= row[: h - dy]
        else:
            out[:dy] |= row[-dy:]
    return out


def _row_half_widths(footprint: np.ndarray) -> tuple[tuple[int, int], ...] | None:
    """``(dy, hw)`` per non-empty row of a centred footprint whose rows are centred runs, else None."""
    k = footprint.shape[0] // 2
    out = []
    for i, line in enumerate(footprint):
        cols = np.flatnonzero(line) - footprint.shape[1] // 2
        if cols.size == 0:
            continue
        hw = int(cols.max())
        if cols.size != 2 * hw + 1 or int(cols.min()) != -hw:
            return None
        out.append((i - k, hw))
    return tuple(out)


def disk(radius_cells: float) -> np.ndarray:
    """Boolean disk footprint with the given radius in cells, shape (2k+1, 2k+1)."""
    k = int(math.floor(radius_cells))
    yy, xx = np.mgrid[-k : k + 1, -k : k + 1]
    return (yy**2 + xx**2) <= radius_cells**2


class GridMap:
    """The agent's own map of one episode.

    Attributes:
        resolution: metres per cell.
        size: cells per side.
        origin: world (x0, y0) of the corner of cell (0, 0).
        obstacle: (size, size) bool, cells holding obstacle points (or marked by collisions).
        inflated: (size, size) bool, ``obstacle`` dilated by the agent radius (not navigable).
        explored: (size, size) bool, cells revealed by the fog-of-war ray cast.
    """

    def __init__(
        self, config: ExplorationConfig, center_xy: tuple[float, float], agent_radius: float
    ) -> None:
        self.config = config
        self.agent_radius = agent_radius  # the simulator's embodiment's (Explorer passes it)
        self.resolution = config.map_resolution
        self.size = int(math.ceil(config.map_extent / self.resolution))
        half = self.size * self.resolution / 2.0
        self.origin = (float(center_xy[0]) - half, float(center_xy[1]) - half)
        self.obstacle = np.zeros((self.size, self.size), dtype=bool)
        self.inflated = np.zeros((self.size, self.size), dtype=bool)
        self.explored = np.zeros((self.size, self.size), dtype=bool)
        # Cells actually in view (beyond the near blind zone below the camera), a subset of explored.
        self.seen = np.zeros((self.size, self.size), dtype=bool)
        # Cells within this distance of an obstacle centre are not navigable: agent radius plus
        # the margin (by default half a cell, because an obstacle cell's points may lie anywhere
        # in it).
        self._inflate_radius = (agent_radius + config.clearance_margin) / self.resolution
        self._inflate_fp = disk(self._inflate_radius)
        self._pad = self._inflate_fp.shape[0] // 2
        self._inflate_rows = _row_half_widths(self._inflate_fp)  # a disk: always runs per row
        fr, fc = np.nonzero(self._inflate_fp)
        self._inflate_offsets = (fr - self._pad, fc - self._pad)  # footprint cells around its centre
        self._disk_offsets: dict[float, tuple[np.ndarray, np.ndarray]] = {}  # radius -> disk offsets
        self._last_disk: tuple[int, int, float] | None = None  # (row, col, radius) last marked
        self._ray_cache: dict[tuple[object, ...], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        # Bounding box (r0, r1, c0, c1), half-open, of every cell touched so far.
        self.bbox: tuple[int, int, int, int] | None = None
        self.version = 0  # bumped whenever obstacles are added
        empty = np.zeros(0, dtype=np.int64)
        # Cells revealed by the last frame, each one's ray azimuth (radians) and the optical
        # axis' azimuth; last_visible turns them into angles from the axis when it is read
        # (only the value map reads them).
        self._visible: tuple[np.ndarray, np.ndarray, np.ndarray, float | None] = (
            empty,
            empty,
            np.zeros(0),
            None,
        )
        self._visible_rel: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.last_half_fov = 0.0

    @property
    def last_visible(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows, columns and ray angle from the optical axis (radians) of the cells the last frame revealed."""
        if self._visible_rel is None:
            rows, cols, ray_az, axis = self._visible
            if axis is None:  # only _reveal ran: the rays' azimuths themselves
                rel = ray_az
            else:
                rel = (ray_az - axis + math.pi) % (2.0 * math.pi) - math.pi
            self._visible_rel = (rows, cols, rel)
        return self._visible_rel

    # ------------------------------------------------------------------ coordinates
    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """World points (..., 2) -> integer cells (..., 2) as (row, col); may be out of range."""
        xy = np.asarray(xy, dtype=np.float64)
        # written into one array (the same values as stacking the two; np.stack costs more here)
        out = np.empty((*xy.shape[:-1], 2), dtype=np.int64)
        out[..., 0] = np.floor((xy[..., 1] - self.origin[1]) / self.resolution)
        out[..., 1] = np.floor((xy[..., 0] - self.origin[0]) / self.resolution)
        return out

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """Cells (..., 2) as (row, col) -> world xy (..., 2) of the cell centres."""
        cells = np.asarray(cells, dtype=np.float64)
        out = np.empty((*cells.shape[:-1], 2))
        out[..., 0] = self.origin[0] + (cells[..., 1] + 0.5) * self.resolution
        out[..., 1] = self.origin[1] + (cells[..., 0] + 0.5) * self.resolution
        return out

    def in_bounds(self, cells: np.ndarray) -> np.ndarray:
        """Boolean mask of the cells (..., 2) that lie on the grid."""
        cells = np.asarray(cells)
        return (
            (cells[..., 0] >= 0)
            & (cells[..., 0] < self.size)
            & (cells[..., 1] >= 0)
            & (cells[..., 1] < self.size)
        )

    @property
    def navigable(self) -> np.ndarray:
        """(size, size) bool: not within the agent radius of an obstacle."""
        return ~self.inflated

    def crop(self, margin: int = 2) -> tuple[int, int, int, int]:
        """Bounding box of the touched cells grown by ``margin`` cells, clipped to the grid."""
        if self.bbox is None:
            return (0, 0, 0, 0)
        r0, r1, c0, c1 = self.bbox
        return (
            max(r0 - margin, 0),
            min(r1 + margin, self.size),
            max(c0 - margin, 0),
            min(c1 + margin, self.size),
        )

    def _grow_bbox(self, rows: np.ndarray, cols: np.ndarray) -> None:
        if rows.size == 0:
            return
        box = (int(rows.min()), int(rows.max()) + 1, int(cols.min()), int(cols.max()) + 1)
        if self.bbox is None:
            self.bbox = box
        else:
            b = self.bbox
            self.bbox = (min(b[0], box[0]), max(b[1], box[1]), min(b[2], box[2]), max(b[3], box[3]))

    # ------------------------------------------------------------------ updates
    def add_obstacles(self, rows: np.ndarray, cols: np.ndarray) -> None:
        """Mark cells as obstacles and re-dilate around them (incremental, local)."""
        ok = (rows >= 0) & (rows < self.size) & (cols >= 0) & (cols < self.size)
        rows, cols = rows[ok], cols[ok]
        if rows.size == 0:
            return
        new = ~self.obstacle[rows, cols]
        if not new.any():
            return
        rows, cols = rows[new], cols[new]
        self.obstacle[rows, cols] = True
        self.explored[rows, cols] = True
        self._grow_bbox(rows, cols)
        p = self._pad
        r0, r1 = max(int(rows.min()) - p, 0), min(int(rows.max()) + p + 1, self.size)
        c0, c1 = max(int(cols.min()) - p, 0), min(int(cols.max()) + p + 1, self.size)
        if rows.size <= _FEW_NEW_CELLS:
            # Few new cells (most frames): stamp the footprint around each one. Dilation by a
            # symmetric footprint is the union of its copies centred on the cells, so this is
            # the same grid as the box dilation below.
            fr, fc = self._inflate_offsets
            sr = (rows[:, None] + fr[None, :]).ravel()
            sc = (cols[:, None] + fc[None, :]).ravel()
            ok = (sr >= 0) & (sr < self.size) & (sc >= 0) & (sc < self.size)
            self.inflated[sr[ok], sc[ok]] = True
            self.version += 1
            return
        # Dilating only the new cells inside their padded box is exact: dilation is a union.
        seed = np.zeros((r1 - r0, c1 - c0), dtype=bool)
        seed[rows - r0, cols - c0] = True
        grown = self._inflate(seed)
        self.inflated[r0:r1, c0:c1] |= grown
        self.version += 1

    def _inflate(self, seed: np.ndarray) -> np.ndarray:
        """``seed`` dilated by the inflation footprint (same cells as ndimage.binary_dilation)."""
        if self._inflate_rows is None:
            return np.asarray(ndimage.binary_dilation(seed, structure=self._inflate_fp))
        return dilate_rows(seed, self._inflate_rows)

    def remove_obstacles(self, rows: np.ndarray, cols: np.ndarray) -> None:
        """Clear obstacle cells and recompute the inflation around them (local)."""
        ok = (rows >= 0) & (rows < self.size) & (cols >= 0) & (cols < self.size)
        rows, cols = rows[ok], cols[ok]
        if rows.size == 0 or not self.obstacle[rows, cols].any():
            return
        self.obstacle[rows, cols] = False
        p = self._pad
        r0, r1 = max(int(rows.min()) - p, 0), min(int(rows.max()) + p + 1, self.size)
        c0, c1 = max(int(cols.min()) - p, 0), min(int(cols.max()) + p + 1, self.size)
        # Recomputing the padded box needs the obstacles up to one more radius around it.
        a0, a1 = max(r0 - p, 0), min(r1 + p, self.size)
        b0, b1 = max(c0 - p, 0), min(c1 + p, self.size)
        grown = self._inflate(self.obstacle[a0:a1, b0:b1])
        self.inflated[r0:r1, c0:c1] = grown[r0 - a0 : r1 - a0, c0 - b0 : c1 - b0]
        self.version += 1

    def clearance(self, xy: np.ndarray, max_range: float = 0.5) -> np.ndarray:
        """Distance (N,) from world points (N, 2) to the nearest obstacle cell centre, capped at ``max_range``."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        k = int(math.ceil(max_range / self.resolution))
        cells = self.world_to_cell(xy)
        r0, r1 = max(int(cells[:, 0].min()) - k, 0), min(int(cells[:, 0].max()) + k + 1, self.size)
        c0, c1 = max(int(cells[:, 1].min()) - k, 0), min(int(cells[:, 1].max()) + k + 1, self.size)
        out = np.full(xy.shape[0], max_range)
        if r0 >= r1 or c0 >= c1:
            return out
        rr, cc = np.divmod(np.flatnonzero(self.obstacle[r0:r1, c0:c1]), c1 - c0)  # = np.nonzero, faster
        if rr.size == 0:
            return out
        centres = self.cell_to_world(np.stack([rr + r0, cc + c0], axis=1))
        d = np.hypot(xy[:, None, 0] - centres[None, :, 0], xy[:, None, 1] - centres[None, :, 1]).min(axis=1)
        return np.minimum(d, max_range)

    def mark_explored_disk(self, xy: tuple[float, float], radius: float) -> None:
        """Mark the cells within ``radius`` of ``xy`` as explored (the agent's own footprint)."""
        cell = self.world_to_cell(np.asarray(xy))
        key = (int(cell[0]), int(cell[1]), float(radius))
        if key == self._last_disk:
            return  # the same disk as the last call (turns in place): explored cells stay explored
        self._last_disk = key
        offsets = self._disk_offsets.get(radius)
        if offsets is None:
            fp = disk(radius / self.resolution)
            k = fp.shape[0] // 2
            rr, cc = np.nonzero(fp)
            offsets = self._disk_offsets[radius] = (rr - k, cc - k)
        rows, cols = offsets[0] + cell[0], offsets[1] + cell[1]
        ok = (rows >= 0) & (rows < self.size) & (cols >= 0) & (cols < self.size)
        self.explored[rows[ok], cols[ok]] = True
        self._grow_bbox(rows[ok], cols[ok])

    def _rays(
        self, intr: CameraIntrinsics, shape: tuple[int, int]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        key = (intr, shape, self.config.depth_stride)
        if key not in self._ray_cache:
            s = self.config.depth_stride
            vs = np.arange(s // 2, shape[0], s)
            us = np.arange(s // 2, shape[1], s)
            # Camera-frame ray per unit z-depth (OpenCV axes), see sim/types.py.
            rx = (us + 0.5 - intr.cx) / intr.fx
            ry = (vs + 0.5 - intr.cy) / intr.fy
            self._ray_cache[key] = (vs, us, rx, ry)
        return self._ray_cache[key]

    def update(self, depth: np.ndarray, intrinsics: CameraIntrinsics, camera_to_world: np.ndarray) -> None:
        """Integrate one depth frame.

        Args:
            depth: (H, W) float32 metric z-depth, 0 = no return.
            intrinsics: the depth camera's pinhole intrinsics.
            camera_to_world: (4, 4) camera pose, OpenCV camera axes, z-up world.
        """
        cfg = self.config
        _, _, rx, ry = self._rays(intrinsics, depth.shape)
        s0 = cfg.depth_stride // 2
        # (h, w) subsampled: rows vs, columns us (the slices select the same pixels as np.ix_)
        d = depth[s0 :: cfg.depth_stride, s0 :: cfg.depth_stride].astype(np.float64)
        valid = d > cfg.min_depth
        far = valid & (d > cfg.max_depth)
        dc = np.minimum(d, cfg.max_depth)
        rot = np.asarray(camera_to_world[:3, :3], dtype=np.float64)
        t = np.asarray(camera_to_world[:3, 3], dtype=np.float64)
        # World coordinates of every subsampled pixel at its (capped) depth.
        px = rx[None, :] * dc
        py = ry[:, None] * dc
        wx = rot[0, 0] * px + rot[0, 1] * py + rot[0, 2] * dc + t[0]
        wy = rot[1, 0] * px + rot[1, 1] * py + rot[1, 2] * dc + t[1]
        wz = rot[2, 0] * px + rot[2, 1] * py + rot[2, 2] * dc + t[2]
        is_obs = valid & ~far & (wz >= cfg.obstacle_min_height) & (wz <= cfg.obstacle_max_height)
        # cells of the obstacle points only (the same values as the whole grid's, selected)
        cells_r = np.floor((wy[is_obs] - self.origin[1]) / self.resolution).astype(np.int64)
        cells_c = np.floor((wx[is_obs] - self.origin[0]) / self.resolution).astype(np.int64)
        self.add_obstacles(cells_r, cells_c)

        # Per-column free range (horizontal distance from the camera).
        hdist = np.hypot(wx - t[0], wy - t[1])
        obs_range = np.where(is_obs, hdist, np.inf).min(axis=0)
        seen_range = np.where(valid, hdist, 0.0).max(axis=0)
        if cfg.no_return_as_free:
            # A pixel without a return saw nothing within the sensor range: free up to max_depth.
            seen_range = np.where((~valid | far).any(axis=0), cfg.max_depth, seen_range)
        col_range = np.where(np.isfinite(obs_range), obs_range, seen_range)
        # Horizontal azimuth of each column's central ray (the ray at image row cy).
        dir_x = rot[0, 0] * rx + rot[0, 2]
        dir_y = rot[1, 0] * rx + rot[1, 2]
        az = _unwrap(np.arctan2(dir_y, dir_x))
        # Nearest return per column: closer cells are below the view (the camera's blind zone).
        near = np.where(valid, hdist, np.inf).min(axis=0)
        near = np.where(np.isfinite(near), near, col_range)
        self._reveal(t[0], t[1], az, col_range, near)
        # For the value map: each visible cell's ray angle from the optical axis, half the FOV.
        rows, cols, ray_az, _ = self._visible
        self._visible = (rows, cols, ray_az, math.atan2(rot[1, 2], rot[0, 2]))
        self.last_half_fov = abs(float(az[-1] - az[0])) / 2.0

    def _reveal(
        self,
        x: float,
        y: float,
        col_az: np.ndarray,
        col_range: np.ndarray,
        col_near: np.ndarray | None = None,
    ) -> None:
        """Ray-cast the fog of war from (x, y) over the columns' azimuths, clipped by obstacles."""
        cfg = self.config
        res = self.resolution
        span = abs(float(col_az[-1] - col_az[0]))
        n_rays = max(col_az.size, int(math.ceil(span * cfg.max_depth / res)) + 1)
        order = np.argsort(col_az)
        az_sorted, rng_sorted = col_az[order], col_range[order]
        ray_az = np.linspace(az_sorted[0], az_sorted[-1], n_rays)
        # Conservative range per ray: the smaller of its two neighbouring columns.
        j = np.clip(np.searchsorted(az_sorted, ray_az), 1, az_sorted.size - 1) if az_sorted.size > 1 else None
        near_sorted = np.zeros_like(rng_sorted) if col_near is None else col_near[order]
        if j is None:
            ray_rng = np.full(n_rays, rng_sorted[0])
            ray_near = np.full(n_rays, near_sorted[0])
        else:
            ray_rng = np.minimum(rng_sorted[j - 1], rng_sorted[j])
            ray_near = np.maximum(near_sorted[j - 1], near_sorted[j])
        step = res / 2.0
        s = np.arange(0.0, cfg.max_depth + step, step)
        # Samples beyond every ray's range are never visible (the test below): leave them out.
        s = s[: int(np.searchsorted(s, float(ray_rng.max()) + 0.5 * res, side="right"))]
        # floor((y + sin * s - y0) / res) per sample, in place in one buffer (same operations in
        # the same order; y + p equals p + y)
        buf = np.multiply.outer(np.sin(ray_az), s)
        buf += y
        buf -= self.origin[1]
        buf /= res
        rows = np.floor(buf, out=buf).astype(np.int64)
        np.multiply.outer(np.cos(ray_az), s, out=buf)
        buf += x
        buf -= self.origin[0]
        buf /= res
        cols = np.floor(buf, out=buf).astype(np.int64)
        inside = (rows >= 0) & (rows < self.size) & (cols >= 0) & (cols < self.size)
        # Flat cell index per sample (0 outside the grid, masked by ``inside``); the grids are
        # C-contiguous, so ``ravel()`` is a view and writing through it marks the grid itself.
        flat = np.where(inside, rows * self.size + cols, 0)
        hit = self.obstacle.ravel()[flat] & inside
        # A sample is visible if no obstacle cell came strictly before it on its ray.
        blocked_before = np.zeros_like(hit)
        blocked_before[:, 1:] = np.logical_or.accumulate(hit, axis=1)[:, :-1]
        vis = inside & ~blocked_before & (s[None, :] <= ray_rng[:, None] + 0.5 * res) & (ray_rng[:, None] > 0)
        self.explored.ravel()[flat[vis]] = True
        seen = vis & (s[None, :] >= ray_near[:, None] - 0.5 * res)
        self.seen.ravel()[flat[seen]] = True
        vis_rows, vis_cols = rows[vis], cols[vis]
        self._grow_bbox(vis_rows, vis_cols)
        # the rays' azimuths per visible cell: ray i's samples are consecutive in ``vis``
        self._visible = (vis_rows, vis_cols, np.repeat(ray_az, vis.sum(axis=1)), None)
        self._visible_rel = None
