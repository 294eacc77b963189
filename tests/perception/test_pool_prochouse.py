"""Pool construction in real ProcHouse houses: scripted sweeps, ground-truth detector, exact depth."""

import itertools
import math

import numpy as np
import pytest

from procompnav.perception.config import PoolConfig
from procompnav.perception.pool import CandidatePool
from procompnav.sim.types import AgentPose, CameraIntrinsics, Observation

prochouse = pytest.importorskip("procompnav.sim.prochouse.generator")
from procompnav.backends.offline.detector import GroundTruthDetector  # noqa: E402
from procompnav.errors import SimulatorError  # noqa: E402
from procompnav.sim.prochouse.navgrid import NavGrid  # noqa: E402
from procompnav.sim.prochouse.render import camera_to_world, make_renderer  # noqa: E402

K = CameraIntrinsics.from_hfov(256, 256, 30.0)  # ProcHouseConfig defaults: 256x256, paper's 30 deg FOV
CAMERA_HEIGHT = 1.31


class World:
    def __init__(self, seed: int) -> None:
        self.house = prochouse.generate_house(seed)
        try:
            self.renderer = make_renderer(self.house, "moderngl")
        except SimulatorError:
            self.renderer = make_renderer(self.house, "raycast")
        self.grid = NavGrid(self.house, 0.18, 1.41, 0.05)
        self.detector = GroundTruthDetector()
        self.detector.set_scene(self.house.scene_graph)

    def free(self, x: float, y: float) -> bool:
        row, col = self.grid.cell_of(np.array([[x, y]]))
        return bool(self.grid.main[row[0], col[0]])

    def observe(self, x: float, y: float, yaw: float, step: int) -> Observation:
        c2w = camera_to_world((x, y, CAMERA_HEIGHT), yaw)
        rgb, depth, ids = self.renderer.render(c2w, K)
        return Observation(rgb, depth, AgentPose(x, y, yaw), c2w, K, step=step, instance_ids=ids)

    def run(self, pool: CandidatePool, poses) -> None:
        for step, (x, y, yaw) in enumerate(poses):
            obs = self.observe(x, y, yaw, step)
            pool.update(obs, self.detector.detect(obs, pool.category))


def _gap(a, b) -> np.ndarray:
    lo = np.maximum(np.array(a.bbox_min) - np.array(b.bbox_max), np.array(b.bbox_min) - np.array(a.bbox_max))
    return lo[:2]


def _lookalike_pair():
    """First house with two same-category furniture pieces side by side, 0.2-0.8 m apart, one room."""
    for seed in range(40):
        world = World(seed)
        objs = [o for o in world.house.scene_graph.objects if not o.small]
        for a, b in itertools.combinations(objs, 2):
            gap = _gap(a, b)
            if a.category == b.category and a.room == b.room and 0.2 <= gap.max() <= 0.8 and gap.min() < 0:
                return world, a, b
    pytest.skip("no look-alike pair in the first 40 houses")


def _room_sweep(world, room_id):
    """360-degree turns (12 x 30 deg) every 0.5 m along the two midlines of a room."""
    x0, y0, x1, y1 = world.house.rooms[room_id].bounds
    spots = [(x, (y0 + y1) / 2) for x in np.arange(x0 + 0.5, x1 - 0.4, 0.5)]
    spots += [((x0 + x1) / 2, y) for y in np.arange(y0 + 0.5, y1 - 0.4, 0.5)]
    return [(x, y, k * math.pi / 6) for x, y in spots if world.free(x, y) for k in range(12)]


@pytest.fixture(scope="module")
def pair():
    return _lookalike_pair()


@pytest.mark.slow
def test_lookalikes_side_by_side_stay_separate(pair):
    world, a, b = pair
    poses = _room_sweep(world, a.room)
    for cfg in (
        PoolConfig(),
        PoolConfig(merge_overlapping=True),
        PoolConfig(truncation_gap_m=0.1, merge_overlapping=True),
    ):
        pool = CandidatePool(cfg, a.category)
        world.run(pool, poses)
        owners = {iid: [c for c in pool.ids if iid in pool.get(c).instance_counts] for iid in (a.id, b.id)}
        assert owners[a.id] and owners[b.id], "both look-alikes are in the pool"
        # no candidate holds detections of both: the two stay two
        assert not set(owners[a.id]) & set(owners[b.id])
        # no candidate mixes instances at all (ground-truth masks, exact depth)
        assert all(len(pool.get(c).instance_counts) == 1 for c in pool.ids)
    # with the merge and truncation options each look-alike ends as exactly one candidate
    assert len(owners[a.id]) == 1 and len(owners[b.id]) == 1


@pytest.mark.slow
def test_one_object_seen_from_many_poses_is_one_candidate(pair):
    world, a, _ = pair
    centre = np.array(a.center[:2])
    # the arc faces the room interior: from the object towards the room centre, +-60 degrees
    x0, y0, x1, y1 = world.house.rooms[a.room].bounds
    base = math.atan2((y0 + y1) / 2 - centre[1], (x0 + x1) / 2 - centre[0])
    poses = []
    for deg in np.arange(-60, 61, 5):
        ang = base + math.radians(deg)
        x, y = centre + 2.6 * np.array([math.cos(ang), math.sin(ang)])
        if world.free(x, y):
            poses.append((x, y, ang + math.pi))
    assert len(poses) >= 8
    pool = CandidatePool(PoolConfig(), a.category)
    world.run(pool, poses)
    owners = [c for c in pool.ids if a.id in pool.get(c).instance_counts]
    assert len(owners) == 1
    cand = pool.get(owners[0])
    assert cand.detections >= len(poses) // 2
    # the candidate's cloud lies on the object (within a voxel)
    lo, hi = np.array(a.bbox_min) - 0.06, np.array(a.bbox_max) + 0.06
    assert np.all((cand.points >= lo) & (cand.points <= hi))


class _CountingCaptioner:
    def __init__(self, inner):
        self.inner, self.calls = inner, 0

    def describe(self, collage, views, category):
        self.calls += 1
        return self.inner.describe(collage, views, category)


@pytest.mark.slow
def test_offline_backends_describe_each_candidate_once(pair):
    from procompnav.backends.offline.captioner import SceneGraphCaptioner
    from procompnav.backends.offline.embedders import ColorLayoutImageEmbedder, HashingTextEmbedder

    world, a, _ = pair
    pool = CandidatePool(PoolConfig(truncation_gap_m=0.1, merge_overlapping=True), a.category)
    world.run(pool, _room_sweep(world, a.room))
    inner = SceneGraphCaptioner()
    inner.set_scene(world.house.scene_graph)
    captioner = _CountingCaptioner(inner)
    text, image = HashingTextEmbedder(), ColorLayoutImageEmbedder()
    first = pool.build_candidates(captioner, text, image)
    assert captioner.calls == len(pool) >= 2
    assert [c.id for c in first] == pool.ids
    for cand in first:
        pc = pool.get(cand.id)
        # the views given to the captioner show this candidate's own instance
        assert inner.candidate_id([pc.views[i] for i in pc.selected_views]) == pc.instance_id
        assert cand.description and a.category in cand.description
        assert 1 <= len(pc.selected_views) <= 6 and pc.collage.dtype == np.uint8
    again = pool.build_candidates(captioner, text, image)
    assert captioner.calls == len(pool)  # cached: no new captions
    assert [c.description for c in again] == [c.description for c in first]
