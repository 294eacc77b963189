"""The map update's shortcuts (unwrap, truncated ray samples, lazy angles) change no cell or angle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_synth import BoxSim, room_boxes

from procompnav.core.embodiment import Embodiment
from procompnav.navigation import maps
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.maps import GridMap
from procompnav.sim.types import Action

BODY = Embodiment()


class FullSampleMap(GridMap):
    """The fog-of-war ray cast over every sample up to max_depth and np.unwrap: the plain form."""

    def _reveal(self, x, y, col_az, col_range, col_near=None):
        cfg, res = self.config, self.resolution
        span = abs(float(col_az[-1] - col_az[0]))
        n_rays = max(col_az.size, int(math.ceil(span * cfg.max_depth / res)) + 1)
        order = np.argsort(col_az)
        az_sorted, rng_sorted = col_az[order], col_range[order]
        ray_az = np.linspace(az_sorted[0], az_sorted[-1], n_rays)
        j = np.clip(np.searchsorted(az_sorted, ray_az), 1, az_sorted.size - 1)
        near_sorted = col_near[order]
        ray_rng = np.minimum(rng_sorted[j - 1], rng_sorted[j])
        ray_near = np.maximum(near_sorted[j - 1], near_sorted[j])
        s = np.arange(0.0, cfg.max_depth + res / 2.0, res / 2.0)
        rows = np.floor((y + np.sin(ray_az)[:, None] * s[None, :] - self.origin[1]) / res).astype(np.int64)
        cols = np.floor((x + np.cos(ray_az)[:, None] * s[None, :] - self.origin[0]) / res).astype(np.int64)
        inside = (rows >= 0) & (rows < self.size) & (cols >= 0) & (cols < self.size)
        flat = np.where(inside, rows * self.size + cols, 0)
        hit = self.obstacle.ravel()[flat] & inside
        blocked_before = np.zeros_like(hit)
        blocked_before[:, 1:] = np.logical_or.accumulate(hit, axis=1)[:, :-1]
        vis = inside & ~blocked_before & (s[None, :] <= ray_rng[:, None] + 0.5 * res) & (ray_rng[:, None] > 0)
        self.explored.ravel()[flat[vis]] = True
        seen = vis & (s[None, :] >= ray_near[:, None] - 0.5 * res)
        self.seen.ravel()[flat[seen]] = True
        self._grow_bbox(rows[vis], cols[vis])
        self._visible = (rows[vis], cols[vis], np.broadcast_to(ray_az[:, None], vis.shape)[vis], None)
        self._visible_rel = None


@pytest.mark.parametrize("no_return_as_free", [True, False])
def test_update_equals_the_full_sample_ray_cast(no_return_as_free, monkeypatch):
    cfg = ExplorationConfig(depth_stride=2, no_return_as_free=no_return_as_free)
    boxes = room_boxes(9.0, 4.0, extra=[(3.6, 1.0, 0.0, 4.6, 1.8, 0.8), (6.0, 2.5, 0.0, 6.4, 4.0, 2.5)])
    sim = BoxSim(boxes, width=96, height=96)
    obs = sim.reset(2.0, 2.0, 0.3)
    fast, plain = (
        GridMap(cfg, (2.0, 2.0), BODY.agent_radius),
        FullSampleMap(cfg, (2.0, 2.0), BODY.agent_radius),
    )
    actions = (
        [Action.TURN_LEFT] * 12
        + [Action.MOVE_FORWARD] * 8
        + [Action.TURN_RIGHT] * 3
        + [Action.MOVE_FORWARD] * 6
    )
    for action in actions:
        fast.update(obs.depth, obs.intrinsics, obs.camera_to_world)
        with monkeypatch.context() as m:
            m.setattr(maps, "_unwrap", np.unwrap)
            plain.update(obs.depth, obs.intrinsics, obs.camera_to_world)
        for name in ("obstacle", "inflated", "explored", "seen"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(plain, name))
        for a, b in zip(fast.last_visible, plain.last_visible, strict=True):
            np.testing.assert_array_equal(a, b)
        assert fast.bbox == plain.bbox and fast.last_half_fov == plain.last_half_fov
        obs = sim.step(action)


def test_unwrap_is_numpys():
    rng = np.random.default_rng(0)
    cases = [np.array([0.0]), np.array([-0.0, 0.1]), np.array([3.0, -3.0, 3.1]), np.array([0.0, np.nan, 1.0])]
    cases += [np.cumsum(rng.uniform(-1.0, 1.0, 50)) for _ in range(20)]
    cases += [np.arctan2(rng.normal(size=64), rng.normal(size=64)) for _ in range(20)]
    for p in cases:
        got, want = maps._unwrap(p), np.unwrap(p)
        np.testing.assert_array_equal(got, want)
        assert np.array_equal(np.signbit(got), np.signbit(want))


@pytest.mark.parametrize("radius", [0.0, 1.0, 2.5, 4.1, 6.0])
def test_dilate_rows_equals_binary_dilation(radius):
    from scipy import ndimage

    fp = maps.disk(radius)
    rows = maps._row_half_widths(fp)
    assert rows is not None
    rng = np.random.default_rng(int(radius * 10))
    for h, w in ((1, 1), (2, 9), (7, 3), (40, 55)):
        for p in (0.0, 0.02, 0.3):
            seed = rng.random((h, w)) < p
            want = ndimage.binary_dilation(seed, structure=fp)
            np.testing.assert_array_equal(maps.dilate_rows(seed, rows), want)


def test_row_half_widths_refuses_a_footprint_with_gaps():
    assert maps._row_half_widths(np.array([[1, 0, 1]], dtype=bool)) is None
    assert maps._row_half_widths(np.array([[0, 1, 1]], dtype=bool)) is None


def test_cell_conversions_equal_the_stacked_forms():
    m = GridMap(ExplorationConfig(), (3.3, -1.7), BODY.agent_radius)
    rng = np.random.default_rng(0)
    for shape in ((2,), (1, 2), (5, 2), (3, 4, 2), (0, 2)):
        xy = rng.uniform(-30.0, 30.0, shape)
        col = np.floor((xy[..., 0] - m.origin[0]) / m.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - m.origin[1]) / m.resolution).astype(np.int64)
        got = m.world_to_cell(xy)
        assert got.dtype == np.int64 and got.shape == shape
        np.testing.assert_array_equal(got, np.stack([row, col], axis=-1))
        cells = rng.integers(-10, 900, shape).astype(np.float64)
        x = m.origin[0] + (cells[..., 1] + 0.5) * m.resolution
        y = m.origin[1] + (cells[..., 0] + 0.5) * m.resolution
        assert m.cell_to_world(cells).tobytes() == np.stack([x, y], axis=-1).tobytes()


def test_marking_the_same_disk_again_changes_nothing_and_a_new_one_marks():
    m = GridMap(ExplorationConfig(), (0.0, 0.0), BODY.agent_radius)
    m.mark_explored_disk((0.0, 0.0), 0.18)
    once, box = m.explored.copy(), m.bbox
    m.mark_explored_disk((0.001, 0.0), 0.18)  # same cell
    np.testing.assert_array_equal(m.explored, once)
    assert m.bbox == box
    m.mark_explored_disk((1.0, 0.0), 0.18)
    assert m.explored.sum() == 2 * once.sum() and m.bbox != box
    m.mark_explored_disk((0.0, 0.0), 0.4)  # same cell, larger radius
    assert m.explored.sum() > 2 * once.sum()
