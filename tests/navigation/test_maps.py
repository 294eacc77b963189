import math

import numpy as np
import pytest
from nav_synth import BoxSim, camera_to_world, footprint_distance, render_depth, room_boxes
from scipy import ndimage

from procompnav.core.embodiment import Embodiment
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.maps import GridMap, disk
from procompnav.sim.types import Action, CameraIntrinsics

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives

CFG = ExplorationConfig(depth_stride=2)
BOX = (3.6, 3.0, 0.0, 4.6, 3.8, 0.8)  # a low cabinet the camera looks over


def sweep(boxes, x, y, cfg=CFG, width=96):
    sim = BoxSim(boxes, width=width, height=width)
    obs = sim.reset(x, y, 0.0)
    m = GridMap(cfg, (x, y), BODY.agent_radius)
    for _ in range(12):
        m.update(obs.depth, obs.intrinsics, obs.camera_to_world)
        obs = sim.step(Action.TURN_LEFT)
    return m


def cell_centres(m):
    rr, cc = np.mgrid[0 : m.size, 0 : m.size]
    return m.cell_to_world(np.stack([rr, cc], axis=-1))


def visible_from(boxes, xy0, pts, max_range):
    """2-D line of sight from xy0 to each point (N, 2) against the box footprints."""
    ok = np.hypot(pts[:, 0] - xy0[0], pts[:, 1] - xy0[1]) <= max_range
    for f in np.linspace(0.0, 1.0, 120)[1:]:
        q = xy0 + f * (pts - xy0)
        ok &= footprint_distance(boxes, q) > 0.0
    return ok


def test_sweep_matches_ground_truth_free_space():
    boxes = room_boxes(6.0, 5.0, extra=[BOX])
    m = sweep(boxes, 2.0, 2.0)
    r0, r1, c0, c1 = m.crop(6)
    pts = cell_centres(m)[r0:r1, c0:c1].reshape(-1, 2)
    inside = (pts[:, 0] > 0) & (pts[:, 0] < 6) & (pts[:, 1] > 0) & (pts[:, 1] < 5)
    gt_free = inside & (footprint_distance(boxes, pts) >= BODY.agent_radius)
    gt = gt_free & visible_from(boxes, np.array([2.0, 2.0]), pts, CFG.max_depth)
    ours = (m.explored & ~m.inflated)[r0:r1, c0:c1].ravel()
    iou = (gt & ours).sum() / (gt | ours).sum()
    # Disagreement is confined to a one-to-two cell band along the inflated boundary (about 20 m of
    # boundary x 0.05 m against about 24 m² of free space, i.e. up to 4 %), so 0.93 leaves room for
    # discretisation only (measured 0.97); a leak behind a wall or a missed region would cost far more.
    assert iou >= 0.93, iou
    # Nothing seen outside the room.
    assert not (ours & ~inside).any()


def test_obstacles_lie_on_surfaces_and_floor_stays_free():
    boxes = room_boxes(6.0, 5.0, extra=[BOX])
    m = sweep(boxes, 2.0, 2.0)
    rr, cc = np.nonzero(m.obstacle)
    pts = m.cell_to_world(np.stack([rr, cc], axis=1))
    # Every obstacle cell centre is within one cell diagonal of a real surface.
    assert footprint_distance(boxes, pts).max() <= m.resolution * math.sqrt(2)
    # Walls are closed after dilation: the room interior is a closed region of navigable space.
    nav = ~m.inflated
    lab, _ = ndimage.label(nav)
    start = m.world_to_cell(np.array([2.0, 2.0]))
    outside = m.world_to_cell(np.array([-1.0, -1.0]))
    assert lab[tuple(start)] != lab[tuple(outside)]


def test_height_band_ignores_rugs_and_high_shelves():
    rug = (1.0, 1.0, 0.0, 3.0, 2.0, 0.03)
    shelf = (3.0, 3.0, 1.8, 4.0, 4.0, 2.0)
    boxes = room_boxes(6.0, 5.0, extra=[rug, shelf])
    m = sweep(boxes, 2.0, 3.0)
    rr, cc = np.nonzero(m.obstacle)
    pts = m.cell_to_world(np.stack([rr, cc], axis=1))
    walls_only = room_boxes(6.0, 5.0)
    assert footprint_distance(walls_only, pts).max() <= m.resolution * math.sqrt(2)


def test_no_return_pixels_are_free_to_max_depth_or_ignored():
    intr = CameraIntrinsics.from_hfov(64, 64, 79.0)
    zeros = np.zeros((64, 64), np.float32)
    m = GridMap(CFG, (0.0, 0.0), BODY.agent_radius)
    m.update(zeros, intr, camera_to_world(0, 0, 0, 1.31))
    assert not m.obstacle.any()
    rr, cc = np.nonzero(m.explored)
    pts = m.cell_to_world(np.stack([rr, cc], axis=1))
    # The whole cone up to max_depth, nothing beyond, nothing behind the camera.
    reach = np.hypot(pts[:, 0], pts[:, 1])
    assert reach.max() <= CFG.max_depth + m.resolution and reach.max() >= CFG.max_depth - m.resolution
    assert pts[:, 0].min() >= -m.resolution
    ang = np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))[reach > 1.0]
    assert abs(ang.max() - 79.0 / 2) < 2.5 and abs(ang.min() + 79.0 / 2) < 2.5
    m2 = GridMap(ExplorationConfig(depth_stride=2, no_return_as_free=False), (0.0, 0.0), BODY.agent_radius)
    m2.update(zeros, intr, camera_to_world(0, 0, 0, 1.31))
    assert not m2.obstacle.any() and not m2.explored.any()


def test_far_wall_beyond_sensor_range_leaves_a_frontier_at_max_depth():
    """A 12 m corridor seen with 0 beyond 5 m (ProcHouse's depth_max): revealed to 5 m only."""
    boxes = room_boxes(12.0, 2.0)
    intr = CameraIntrinsics.from_hfov(96, 96, 30.0)  # the paper's narrow FOV
    c2w = camera_to_world(0.5, 1.0, 0.0, 1.31)
    depth = render_depth(boxes, c2w, intr, far=5.0)
    m = GridMap(CFG, (0.5, 1.0), BODY.agent_radius)
    m.update(depth, intr, c2w)
    rr, cc = np.nonzero(m.explored)
    xs = m.cell_to_world(np.stack([rr, cc], axis=1))[:, 0]
    assert 5.2 <= xs.max() <= 5.6


def test_incremental_inflation_equals_full_dilation():
    boxes = room_boxes(6.0, 5.0, extra=[BOX])
    m = sweep(boxes, 2.0, 2.0)
    full = ndimage.binary_dilation(m.obstacle, structure=disk(BODY.agent_radius / CFG.map_resolution + 0.5))
    assert np.array_equal(full, m.inflated)


@pytest.mark.parametrize("batch", [1, 7, 64, 65, 300])
def test_inflation_of_added_cells_equals_full_dilation_in_small_and_large_batches(batch):
    """Few new cells are stamped one footprint each, many dilate a box: both give the full dilation."""
    cfg = ExplorationConfig(map_extent=3.0)
    m = GridMap(cfg, (0.0, 0.0), BODY.agent_radius)
    rng = np.random.default_rng(batch)
    for _ in range(4):  # cells near the grid border too: footprints are clipped there
        cells = rng.integers(-2, m.size + 2, size=(batch, 2))
        m.add_obstacles(cells[:, 0], cells[:, 1])
    full = ndimage.binary_dilation(m.obstacle, structure=m._inflate_fp)
    assert m.obstacle.any() and np.array_equal(full, m.inflated)


def test_points_outside_extent_are_dropped():
    cfg = ExplorationConfig(map_extent=4.0, depth_stride=2)
    boxes = room_boxes(10.0, 3.0)
    m = sweep(boxes, 1.0, 1.5, cfg=cfg)
    assert m.obstacle.any()
    assert m.size == 80


def test_pitched_camera_maps_the_same_walls():
    """A camera tilted down 20° still puts obstacles on the walls and none on the floor."""
    boxes = room_boxes(5.0, 4.0)
    intr = CameraIntrinsics.from_hfov(96, 96, 79.0)
    m = GridMap(CFG, (2.0, 2.0), BODY.agent_radius)
    pitch = math.radians(20)
    for k in range(12):
        c2w = camera_to_world(2.0, 2.0, k * math.pi / 6, 1.31)
        rot = np.array(
            [[1, 0, 0], [0, math.cos(pitch), -math.sin(pitch)], [0, math.sin(pitch), math.cos(pitch)]]
        )
        c2w[:3, :3] = c2w[:3, :3] @ rot.T  # rotate about the camera x axis: look down
        m.update(render_depth(boxes, c2w, intr), intr, c2w)
    rr, cc = np.nonzero(m.obstacle)
    assert rr.size > 50
    pts = m.cell_to_world(np.stack([rr, cc], axis=1))
    assert footprint_distance(boxes, pts).max() <= m.resolution * math.sqrt(2)


@pytest.mark.parametrize("res", [0.05, 0.1])
def test_world_cell_round_trip(res):
    m = GridMap(ExplorationConfig(map_resolution=res), (1.0, -2.0), BODY.agent_radius)
    xy = np.array([[1.01, -1.97], [3.3, 0.2]])
    back = m.cell_to_world(m.world_to_cell(xy))
    assert np.all(np.abs(back - xy) <= res / 2 + 1e-9)


def test_removing_obstacles_restores_the_exact_inflation():
    boxes = room_boxes(6.0, 5.0, extra=[BOX])
    m = sweep(boxes, 2.0, 2.0)
    before = m.inflated.copy()
    bump = m.world_to_cell(np.array([[2.5, 2.0], [2.55, 2.0], [2.5, 2.05]]))
    m.add_obstacles(bump[:, 0], bump[:, 1])
    assert m.inflated.sum() > before.sum()
    m.remove_obstacles(bump[:, 0], bump[:, 1])
    assert np.array_equal(m.inflated, before)
    full = ndimage.binary_dilation(m.obstacle, structure=disk(BODY.agent_radius / CFG.map_resolution + 0.5))
    assert np.array_equal(full, m.inflated)


@pytest.mark.parametrize("resolution", [0.05, 0.1])
def test_default_margin_is_half_a_cell_at_any_resolution(resolution):
    cfg = ExplorationConfig(map_resolution=resolution)
    assert cfg.clearance_margin == pytest.approx(0.5 * resolution)
    m = GridMap(cfg, (0.0, 0.0), BODY.agent_radius)
    assert m._inflate_radius == pytest.approx(BODY.agent_radius / resolution + 0.5)
    fixed = ExplorationConfig(map_resolution=resolution, obstacle_margin=0.1)
    assert GridMap(fixed, (0.0, 0.0), BODY.agent_radius)._inflate_radius == pytest.approx(
        (BODY.agent_radius + 0.1) / resolution
    )
