import math

import numpy as np
import pytest
from pool_fakes import HashTextEmbedder, HistogramEmbedder, StepCaptioner, gt_detections
from pool_scene import observe

from procompnav.core.types import Candidate
from procompnav.errors import ConfigError
from procompnav.perception.config import PoolConfig
from procompnav.perception.pool import CandidatePool
from procompnav.sim.types import AgentPose, CameraIntrinsics

INTR = CameraIntrinsics.from_hfov(128, 128, 60.0)
CABINET = ((2.6, -0.25, 0.0), (3.4, 0.25, 0.9))


def _arc(centre, radius, degrees, n):
    for k in range(n):
        a = math.radians(degrees[0] + (degrees[1] - degrees[0]) * k / max(n - 1, 1))
        x, y = centre[0] + radius * math.cos(a), centre[1] + radius * math.sin(a)
        yield AgentPose(x, y, math.atan2(centre[1] - y, centre[0] - x))


def _sweep(pool, boxes, poses, ids=None):
    ids = ids or list(range(1, len(boxes) + 1))
    for step, pose in enumerate(poses):
        obs = observe(boxes, pose, INTR, step=step)
        pool.update(obs, gt_detections(obs, ids))


def test_one_object_seen_around_is_one_candidate():
    pool = CandidatePool(PoolConfig(), "cabinet")
    _sweep(pool, [CABINET], list(_arc((3.0, 0.0), 2.5, (100, 260), 17)))
    assert len(pool) == 1
    cand = pool.get(1)
    assert cand.detections == 17 and cand.instance_id == 1
    np.testing.assert_allclose(cand.centroid[:2], (3.0, 0.0), atol=0.3)
    # points lie on the box surface (within a voxel)
    lo, hi = np.array(CABINET[0]), np.array(CABINET[1])
    assert np.all(cand.points >= lo - 0.05) and np.all(cand.points <= hi + 0.05)
    assert len(cand.views) == 16  # capped at PoolConfig.max_views


def test_two_look_alikes_half_a_metre_apart_stay_two():
    left = ((2.6, -1.05, 0.0), (3.4, -0.25, 0.9))
    right = ((2.6, 0.25, 0.0), (3.4, 1.05, 0.9))  # 0.5 m gap
    pool = CandidatePool(PoolConfig(), "cabinet")
    _sweep(pool, [left, right], list(_arc((3.0, 0.0), 3.0, (150, 210), 9)))
    assert len(pool) == 2
    assert sorted(pool.get(i).instance_id for i in pool.ids) == [1, 2]
    # the reference's 1 m centroid fallback (§2.4) merges look-alikes that do not overlap: off by default
    merged = CandidatePool(PoolConfig(centroid_fallback_m=1.5), "cabinet")
    _sweep(merged, [left, right], list(_arc((3.0, 0.0), 3.0, (150, 210), 9)))
    assert len(merged) == 1


def test_build_candidates_returns_core_candidates_and_collage():
    pool = CandidatePool(PoolConfig(), "cabinet")
    # an asymmetric arc: mirror-image poses would give identical embeddings (K drops to distinct ones)
    _sweep(pool, [CABINET], list(_arc((3.0, 0.0), 2.5, (100, 200), 10)))
    cap, text, image = StepCaptioner(), HashTextEmbedder(), HistogramEmbedder()
    (cand,) = pool.build_candidates(cap, text, image)
    assert isinstance(cand, Candidate) and cand.id == 1
    assert cand.description.startswith("cabinet seen at steps")
    assert cand.text_embedding.shape == (8,) and cand.image_embedding.shape == (64,)
    assert np.linalg.norm(cand.image_embedding) == pytest.approx(1.0, abs=1e-5)
    assert cand.position == pytest.approx(tuple(pool.get(1).centroid))
    pc = pool.get(1)
    assert len(pc.selected_views) == 6 and len(set(pc.selected_views)) == 6
    assert pc.collage.shape == (2 * (224 + 18) + 3 * 4, 3 * 224 + 4 * 4, 3)
    assert len(cap.calls) == 1 and len(cap.calls[0]) == 6


def test_caching_recomputes_only_changed_candidates():
    a = ((2.6, -2.25, 0.0), (3.4, -1.75, 0.9))
    b = ((2.6, 1.75, 0.0), (3.4, 2.25, 0.9))
    pool = CandidatePool(PoolConfig(), "cabinet")
    # see each cabinet from three poses
    for step, (x, yaw) in enumerate(
        [(0.0, -0.6), (0.3, -0.6), (0.6, -0.6), (0.0, 0.6), (0.3, 0.6), (0.6, 0.6)]
    ):
        obs = observe([a, b], AgentPose(x, 0.0, yaw), INTR, step=step)
        pool.update(obs, gt_detections(obs, [1, 2]))
    assert len(pool) == 2
    cap, text, image = StepCaptioner(), HashTextEmbedder(), HistogramEmbedder()
    first = pool.build_candidates(cap, text, image)
    n_views = sum(len(pool.get(i).views) for i in pool.ids)
    assert len(cap.calls) == 2 and len(text.texts) == 2 and image.images == n_views
    # nothing new: no back-end is called again, same results
    again = pool.build_candidates(cap, text, image)
    assert len(cap.calls) == 2 and len(text.texts) == 2 and image.images == n_views and image.calls == 1
    assert [c.description for c in again] == [c.description for c in first]
    # a new view of cabinet b only: only b is recomputed, and only its new view is embedded
    obs = observe([a, b], AgentPose(0.9, 0.0, 0.6), INTR, step=10)
    changed = pool.update(obs, gt_detections(obs, [2]))
    b_id = changed[0]
    assert pool.get(b_id).description is None
    third = pool.build_candidates(cap, text, image)
    assert len(cap.calls) == 3 and 10 in cap.calls[-1] and len(text.texts) == 3
    assert image.images == n_views + 1
    other = [c for c in third if c.id != b_id][0]
    assert other.description == [c for c in first if c.id != b_id][0].description


def test_build_subset_of_ids_and_unknown_id():
    pool = CandidatePool(PoolConfig(), "cabinet")
    _sweep(pool, [CABINET], list(_arc((3.0, 0.0), 2.5, (170, 190), 3)))
    cap = StepCaptioner()
    assert pool.build_candidates(cap, HashTextEmbedder(), HistogramEmbedder(), ids=[]) == []
    assert cap.calls == []
    with pytest.raises(KeyError, match="no candidate 9"):
        pool.get(9)


def test_single_view_ablation_uses_one_view():
    pool = CandidatePool(PoolConfig(multi_view=False), "cabinet")
    _sweep(pool, [CABINET], list(_arc((3.0, 0.0), 2.5, (120, 240), 8)))
    cap, image = StepCaptioner(), HistogramEmbedder()
    pool.build_candidates(cap, HashTextEmbedder(), image)
    assert len(cap.calls) == 1 and len(cap.calls[0]) == 1
    assert image.images == 1  # only the used view is embedded
    assert len(pool.get(1).selected_views) == 1
    assert pool.get(1).collage.shape == (224 + 18 + 8, 224 + 8, 3)


def test_same_frame_split_detection_gives_one_view():
    pool = CandidatePool(PoolConfig(), "cabinet")
    obs = observe([CABINET], AgentPose(0.5, 0.0, 0.0), INTR, step=3)
    (det,) = gt_detections(obs, [1])
    left, right = det.mask.copy(), det.mask.copy()
    half = (det.box[0] + det.box[2]) // 2
    left[:, half:] = False
    right[:, :half] = False
    from procompnav.backends.protocols import Detection

    dets = [Detection(det.box, left, 1.0, "cabinet", 1), Detection(det.box, right, 1.0, "cabinet", 1)]
    pool.update(obs, dets)
    # the halves overlap in 3-D only along the seam; either way there is one view per frame and candidate
    for cid in pool.ids:
        assert len(pool.get(cid).views) == 1


def test_maturity_and_stats():
    pool = CandidatePool(PoolConfig(maturity_steps=20), "cabinet")
    _sweep(pool, [CABINET], list(_arc((3.0, 0.0), 2.5, (170, 190), 3)))
    assert len(pool) == 1 and pool.mature_count() == 0 and pool.mature_count(step=20) == 1
    assert CandidatePool(PoolConfig(), "cabinet").mature_count() == 0
    stats = pool.stats()
    assert stats["candidates"] == 1 and stats["detections"] == 3 and stats["created"] == 1
    assert stats["update_ms"] > 0 and "associate_ms" in stats and "backproject_ms" in stats


def test_empty_detections_are_counted_not_added():
    pool = CandidatePool(PoolConfig(), "cabinet")
    obs = observe([CABINET], AgentPose(0.5, 0.0, 0.0), INTR, step=0)
    (det,) = gt_detections(obs, [1])
    assert pool.update(obs, []) == []
    far = CandidatePool(PoolConfig(max_depth=1.0), "cabinet")
    assert far.update(obs, [det]) == [] and len(far) == 0 and far.stats()["detections_empty"] == 1


@pytest.mark.parametrize(
    "kwargs",
    [
        {"epsilon": 0},
        {"overlap_threshold": 1.5},
        {"n_views": 0},
        {"n_views": 20, "max_views": 10},
        {"max_depth": 0.1, "min_depth": 0.2},
        {"erosion_iterations": -1},
        {"centroid_fallback_m": 0.0},
        {"maturity_steps": 1.5},
    ],
)
def test_config_validation(kwargs):
    with pytest.raises(ConfigError):
        PoolConfig(**kwargs)


def test_merge_overlapping_joins_candidates_that_grow_together():
    # front view (camera below the top, no pitch) sees only the x = 2.6 face, the side view only
    # the y = -0.25 face: disjoint surfaces, two candidates. A diagonal view sees both faces.
    box = CABINET
    front = (AgentPose(0.4, 0.0, 0.0), 0)
    side = (AgentPose(3.0, -2.4, math.pi / 2), 1)
    diag = (AgentPose(1.4, -1.6, math.atan2(1.6, 1.6)), 2)
    counts = {}
    for merge in (False, True):
        pool = CandidatePool(PoolConfig(merge_overlapping=merge), "cabinet")
        for pose, step in (front, side, diag):
            obs = observe([box], pose, INTR, step=step, height=0.6, pitch=0.0)
            pool.update(obs, gt_detections(obs, [1]))
        counts[merge] = len(pool)
        if merge:
            (cid,) = pool.ids
            cand = pool.get(cid)
            assert cid == 1 and cand.detections == 3 and [v.step for v in cand.views] == [0, 1, 2]
            assert pool.stats()["merged_candidates"] == 1
            assert pool.resolve(2) == 1 and pool.resolve(1) == 1
            assert pool.get(2).id == 1  # an id held across updates follows the merge
            with pytest.raises(KeyError):
                pool.resolve(7)
    assert counts == {False: 2, True: 1}


def test_truncation_gap_joins_an_object_cut_by_adjacent_frames():
    # a wide front face at x = 3; two frames 30 deg apart with a 30 deg FOV see disjoint halves,
    # each cut by the image border (the paper's FOV and turn angle)
    wide = ((3.0, -1.5, 0.0), (3.6, 1.5, 0.9))
    intr = CameraIntrinsics.from_hfov(128, 128, 30.0)
    poses = [AgentPose(0.5, 0.0, math.radians(15)), AgentPose(0.5, 0.0, math.radians(-15))]
    sizes = {}
    for gap in (None, 0.1):
        pool = CandidatePool(PoolConfig(truncation_gap_m=gap), "cabinet")
        for step, pose in enumerate(poses):
            obs = observe([wide], pose, intr, step=step, height=0.6, pitch=0.0)
            pool.update(obs, gt_detections(obs, [1]))
        sizes[gap] = len(pool)
    assert sizes == {None: 2, 0.1: 1}
    # an object that is not cut by the frame never uses the gap rule: look-alikes 0.5 m apart stay two
    left = ((2.6, -1.05, 0.0), (3.4, -0.25, 0.9))
    right = ((2.6, 0.25, 0.0), (3.4, 1.05, 0.9))
    pool = CandidatePool(PoolConfig(truncation_gap_m=0.1), "cabinet")
    _sweep(pool, [left, right], list(_arc((3.0, 0.0), 3.0, (150, 210), 9)))
    assert sorted(pool.get(i).instance_id for i in pool.ids) == [1, 2]


def test_retry_after_a_text_embedder_failure_embeds_without_recaptioning():
    # a failed text embedder left captioned candidates without text embedding; the retry used to
    # skip them (they had a description) and returned Candidates with text_embedding=None
    from procompnav.errors import BackendError

    class FailingOnce(HashTextEmbedder):
        def __init__(self) -> None:
            super().__init__()
            self.failed = False

        def embed(self, texts):
            if not self.failed:
                self.failed = True
                raise BackendError("embedding service down")
            return super().embed(texts)

    pool = CandidatePool(PoolConfig(), "cabinet")
    _sweep(pool, [CABINET], list(_arc((3.0, 0.0), 2.5, (100, 200), 10)))
    cap, text, image = StepCaptioner(), FailingOnce(), HistogramEmbedder()
    with pytest.raises(BackendError):
        pool.build_candidates(cap, text, image)
    (cand,) = pool.build_candidates(cap, text, image)
    assert cand.text_embedding is not None and cand.text_embedding.shape == (8,)
    assert len(cap.calls) == 1  # the caption was reused, only the embedding was redone


def _assert_points_are_the_clouds(pool):
    for cid in pool.ids:
        cand, cloud = pool.get(cid), pool._clouds[cid]
        assert cand.cloud is cloud
        assert np.shares_memory(cand.points, cloud.points)  # a view, not a copy
        assert cand.points.shape == cloud.points.shape and cand.points.dtype == np.float32
        assert not cand.points.flags.writeable
        # the centroid is the mean of exactly these points (what the old copy-based property gave)
        np.testing.assert_array_equal(cand.centroid, cand.points.mean(axis=0, dtype=np.float64))


def test_candidate_points_are_the_cloud_index_data_not_a_copy():
    # one cabinet seen in three views: created, grown by merge_clouds, and (with
    # merge_overlapping) absorbing a second candidate - the points must follow the index each time
    front = (AgentPose(0.4, 0.0, 0.0), 0)
    side = (AgentPose(3.0, -2.4, math.pi / 2), 1)
    diag = (AgentPose(1.4, -1.6, math.atan2(1.6, 1.6)), 2)
    pool = CandidatePool(PoolConfig(merge_overlapping=True), "cabinet")
    sizes = []
    for pose, step in (front, side, diag):
        obs = observe([CABINET], pose, INTR, step=step, height=0.6, pitch=0.0)
        pool.update(obs, gt_detections(obs, [1]))
        _assert_points_are_the_clouds(pool)
        sizes.append(sum(len(pool.get(c).points) for c in pool.ids))
    assert len(pool) == 1 and sizes[0] < sizes[-1]  # the cloud grew and the candidate shows it
    assert pool.stats()["points"] == sizes[-1]
    cand = pool.get(1)
    with pytest.raises(ValueError):
        cand.points[0, 0] = 0.0  # read-only: the assignment rule's cloud cannot be edited by a caller
    with pytest.raises(AttributeError):
        cand.points = np.zeros((1, 3), np.float32)  # replacing it would bypass the index
    # a sweep that keeps merging new points into one candidate
    pool = CandidatePool(PoolConfig(), "cabinet")
    _sweep(pool, [CABINET], list(_arc((3.0, 0.0), 2.5, (100, 260), 9)))
    _assert_points_are_the_clouds(pool)
