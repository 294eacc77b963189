import numpy as np
import pytest

from procompnav.backends.offline.detector import GroundTruthDetector, mask_box
from procompnav.errors import BackendError
from procompnav.sim.types import AgentPose, CameraIntrinsics, Observation


def obs(ids, depth=None, step=0):
    ids = np.asarray(ids, dtype=np.int32)
    depth = np.full(ids.shape, 2.0, np.float32) if depth is None else depth
    return Observation(
        np.zeros((*ids.shape, 3), np.uint8),
        depth,
        AgentPose(1.0, 2.0, 0.5),
        np.eye(4),
        CameraIntrinsics.from_hfov(ids.shape[1], ids.shape[0], 60.0),
        step,
        False,
        ids,
    )


def test_detects_instances_of_the_category_and_its_synonyms(scene, id_image):
    det = GroundTruthDetector(min_area_frac=0.01)
    det.set_scene(scene)
    ids = id_image((1, 0, 20, 0, 20), (6, 25, 40, 25, 40), (5, 0, 10, 30, 40))
    for word in ("cabinet", "cupboard", "Cabinet"):
        found = det.detect(obs(ids), word)
        assert [d.instance_id for d in found] == [1, 6]
        assert all(d.label == word for d in found)
    d = det.detect(obs(ids), "cabinet")[0]
    assert np.array_equal(d.mask, ids == 1) and d.box == (0, 0, 20, 20) and 0.5 <= d.score <= 1.0
    assert det.detect(obs(ids), "sofa") == []


def test_area_range_and_speckle_limits(scene, id_image):
    det = GroundTruthDetector(min_area_frac=0.05, max_range_m=5.0, min_component_px=4)
    det.set_scene(scene)
    ids = id_image((1, 0, 20, 0, 20), (6, 30, 33, 30, 33))  # 6 is too small
    ids[39, 0] = 1  # a one-pixel speckle of 1 far away
    depth = np.full(ids.shape, 2.0, np.float32)
    found = det.detect(obs(ids, depth), "cabinet")
    assert [d.instance_id for d in found] == [1]
    assert not found[0].mask[39, 0]
    depth[ids == 1] = 7.0  # beyond range
    assert det.detect(obs(ids, depth), "cabinet") == []
    depth[ids == 1] = 0.0  # no depth return at all
    assert det.detect(obs(ids, depth), "cabinet") == []


def test_noise_knobs_are_seeded(scene, id_image):
    ids = id_image((1, 0, 20, 0, 20), (5, 0, 20, 20, 40))
    miss = GroundTruthDetector(min_area_frac=0.01, miss_rate=1.0)
    miss.set_scene(scene)
    assert miss.detect(obs(ids), "cabinet") == []
    fp = GroundTruthDetector(min_area_frac=0.01, false_positive_rate=1.0)
    fp.set_scene(scene)
    found = fp.detect(obs(ids), "cabinet")
    assert [d.instance_id for d in found] == [1, 5] and found[1].label == "cabinet"
    part = GroundTruthDetector(min_area_frac=0.01, partial_rate=1.0)
    part.set_scene(scene)
    a = part.detect(obs(ids), "cabinet")[0]
    assert 0 < a.mask.sum() < (ids == 1).sum() and not (a.mask & (ids != 1)).any()
    assert np.array_equal(part.detect(obs(ids), "cabinet")[0].mask, a.mask)  # same frame, same noise
    half = GroundTruthDetector(min_area_frac=0.01, miss_rate=0.5, seed=1)
    half.set_scene(scene)
    hits = [len(half.detect(obs(ids, step=s), "cabinet")) for s in range(200)]
    assert 60 < sum(hits) < 140


def test_errors_are_actionable(scene, id_image):
    det = GroundTruthDetector()
    with pytest.raises(BackendError, match="set_scene"):
        det.detect(obs(id_image((1, 0, 5, 0, 5))), "cabinet")
    det.set_scene(scene)
    bare = obs(id_image((1, 0, 5, 0, 5)))
    bare = Observation(bare.rgb, bare.depth, bare.pose, bare.camera_to_world, bare.intrinsics)
    with pytest.raises(BackendError, match="zero_shot"):
        det.detect(bare, "cabinet")


def test_mask_box():
    m = np.zeros((5, 6), bool)
    m[1:3, 2:5] = True
    assert mask_box(m) == (2, 1, 5, 3)


def test_id_counts_equal_np_unique():
    from procompnav.backends.offline.detector import _id_counts

    rng = np.random.default_rng(0)
    for top in (1, 5, 300, 10**5, 10**7):
        for n in (0, 1, 17, 4000):
            ids = rng.integers(1, top + 1, n).astype(np.int32)
            vals, counts = _id_counts(ids)
            want_vals, want_counts = np.unique(ids, return_counts=True)
            assert vals.dtype == want_vals.dtype and counts.dtype == want_counts.dtype
            np.testing.assert_array_equal(vals, want_vals)
            np.testing.assert_array_equal(counts, want_counts)
