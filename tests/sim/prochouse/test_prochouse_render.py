"""Renderers: moderngl agrees with the ray caster; camera conventions; depth round trip; EGL errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from procompnav.errors import SimulatorError
from procompnav.sim.prochouse import render
from procompnav.sim.prochouse.navgrid import NavGrid
from procompnav.sim.prochouse.render import RaycastRenderer, camera_to_world, make_renderer
from procompnav.sim.types import CameraIntrinsics


def _poses(house, n=6):
    grid = NavGrid(house, 0.18, 1.41, 0.05)
    rows, cols = np.nonzero(grid.main)
    rng = np.random.default_rng(0)
    pick = rng.choice(len(rows), n, replace=False)
    xy = grid.cell_center(rows[pick], cols[pick])
    return [camera_to_world((x, y, 1.31), rng.uniform(0, 2 * math.pi), rng.uniform(-0.3, 0.1)) for x, y in xy]


@pytest.mark.parametrize("size", [(96, 96), (80, 60)])
def test_moderngl_matches_raycaster(small_house, has_egl, size):
    if not has_egl:
        pytest.skip("no headless EGL here (apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri)")
    gl = make_renderer(small_house, "moderngl", depth_max=100.0)
    rc = make_renderer(small_house, "raycast", depth_max=100.0)
    K = CameraIntrinsics.from_hfov(size[0], size[1], 30.0)
    agree, n = 0, 0
    for c2w in _poses(small_house):
        rgb_a, z_a, id_a = gl.render(c2w, K)
        rgb_b, z_b, id_b = rc.render(c2w, K)
        assert rgb_a.shape == (size[1], size[0], 3) and z_a.dtype == np.float32 and id_a.dtype == np.int32
        same = id_a == id_b
        agree += same.sum()
        n += same.size
        both = same & (z_a > 0) & (z_b > 0)
        dz = np.abs(z_a[both] - z_b[both])
        # structure shares id 0, so a silhouette pixel can agree on the id but hit wall vs floor
        assert np.mean(dz <= 1e-3) >= 0.998 and np.median(dz) <= 1e-5
        # faces of one box meeting at an edge may shade a silhouette pixel differently
        assert np.all(rgb_a[same] == rgb_b[same], axis=-1).mean() >= 0.99
    assert agree / n >= 0.995
    gl.release()


@pytest.mark.parametrize("renderer", ["moderngl", "raycast"])
def test_camera_conventions(make_box_house, has_egl, renderer):
    if renderer == "moderngl" and not has_egl:
        pytest.skip("no headless EGL here")
    # box 1 straight ahead at 2 m, box 2 high and to the left (+y) of a camera looking along +x
    house = make_box_house(
        8.0,
        6.0,
        [(1, "cabinet", (3.0, 2.5, 0.0, 3.5, 3.5, 1.2)), (2, "picture", (5.5, 3.6, 1.6, 5.6, 4.6, 2.3))],
    )
    r = make_renderer(house, renderer, depth_max=50.0)
    K = CameraIntrinsics.from_hfov(64, 48, 60.0)
    rgb, depth, ids = r.render(camera_to_world((1.0, 3.0, 1.0), 0.0), K)
    assert ids[24, 32] == 1 and depth[24, 32] == pytest.approx(2.0, abs=1e-4)
    rows, cols = np.nonzero(ids == 2)
    assert rows.max() < 24 and cols.max() < 32  # above the horizon (small v), left (small u)
    assert ids[-1, 0] == 0 and ids[-1, -1] == 0  # floor beside the cabinet is structure


def test_depth_back_projects_onto_the_hit_box(small_house):
    r = RaycastRenderer(small_house, depth_max=100.0)
    K = CameraIntrinsics.from_hfov(40, 30, 40.0)
    c2w = _poses(small_house, 1)[0]
    _, depth, ids = r.render(c2w, K)
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(np.float64)
    cam = np.stack([(u + 0.5 - K.cx) * z / K.fx, (v + 0.5 - K.cy) * z / K.fy, z, np.ones_like(z)])
    world = (c2w @ cam)[:3].T
    b = small_house.boxes
    inside = np.all(
        (world[:, None] >= b[None, :, :3] - 2e-3) & (world[:, None] <= b[None, :, 3:] + 2e-3), axis=-1
    )
    hit_id = ids[v, u]
    ok = [(small_house.box_ids[inside[k]] == hit_id[k]).any() for k in range(len(z))]
    assert np.mean(ok) == 1.0


def test_missing_egl_raises_with_the_apt_fix(monkeypatch, small_house):
    moderngl = pytest.importorskip("moderngl")

    def broken(**_kw):
        raise Exception("libEGL.so.1: cannot open shared object file")

    monkeypatch.setattr(render, "_CONTEXT", {})
    monkeypatch.setattr(moderngl, "create_context", broken)
    with pytest.raises(SimulatorError, match="apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri"):
        make_renderer(small_house, "moderngl")


def test_depth_beyond_range_reads_zero(make_box_house):
    house = make_box_house(12.0, 4.0)
    K = CameraIntrinsics.from_hfov(32, 32, 30.0)
    _, depth, _ = RaycastRenderer(house, depth_max=5.0).render(camera_to_world((1.0, 2.0, 1.3), 0.0), K)
    assert depth[16, 16] == 0.0 and depth.max() <= 5.0


def test_moderngl_outputs_are_fresh_contiguous_arrays(small_house, has_egl):
    """RGB, depth and ids come out C-contiguous with their documented dtypes, owning no GL memory."""
    if not has_egl:
        pytest.skip("no EGL")
    r = make_renderer(small_house, "moderngl", depth_max=5.0)
    K = CameraIntrinsics.from_hfov(64, 48, 60.0)
    c2w = _poses(small_house, 1)[0]
    rgb, depth, ids = r.render(c2w, K)
    assert rgb.shape == (48, 64, 3) and rgb.dtype == np.uint8 and rgb.flags.c_contiguous
    assert depth.shape == (48, 64) and depth.dtype == np.float32 and depth.flags.c_contiguous
    assert ids.shape == (48, 64) and ids.dtype == np.int32 and ids.flags.c_contiguous
    again = r.render(c2w, K)  # a second frame does not overwrite the first one's arrays
    assert all(np.array_equal(a, b) for a, b in zip((rgb, depth, ids), again))
    assert all(not np.shares_memory(a, b) for a, b in zip((rgb, depth, ids), again))
    r.release()
