import math

import numpy as np
import pytest

from procompnav.backends.protocols import View
from procompnav.perception.collage import collage_layout, make_collage
from procompnav.perception.views import (
    ViewInfo,
    crop_box,
    kmeans,
    make_view,
    redundant_view,
    select_diverse_views,
    select_single_view,
    view_image,
)
from procompnav.sim.types import AgentPose


def _view(step, pose=AgentPose(0, 0, 0), size=64, box=(10, 10, 30, 40)):
    rgb = np.full((size, size, 3), step % 256, np.uint8)
    mask = np.zeros((size, size), bool)
    mask[box[1] : box[3], box[0] : box[2]] = True
    return View(rgb, mask, box, pose, step)


def test_kmeans_separates_blobs_and_is_seeded():
    rng = np.random.default_rng(0)
    centres = np.array([[0, 0], [5, 5], [0, 8]], float)
    x = np.concatenate([c + rng.normal(0, 0.3, (20, 2)) for c in centres])
    labels, cents = kmeans(x, 3, seed=42)
    assert len(set(labels[:20])) == len(set(labels[20:40])) == len(set(labels[40:])) == 1
    assert len(set(labels)) == 3
    np.testing.assert_allclose(np.sort(cents[:, 0]), np.sort(centres[:, 0]), atol=0.3)
    labels2, cents2 = kmeans(x, 3, seed=42)
    np.testing.assert_array_equal(labels, labels2)


def test_select_diverse_views_bounds_distinct_and_deterministic():
    rng = np.random.default_rng(3)
    emb = rng.normal(size=(14, 8))
    sel = select_diverse_views(emb, 6, seed=42)
    assert len(sel) == 6 and len(set(sel)) == 6 and sel == sorted(sel)
    assert select_diverse_views(emb, 6, seed=42) == sel
    # fewer views than K: all of them
    assert select_diverse_views(emb[:4], 6, seed=42) == [0, 1, 2, 3]
    # duplicates: K drops to the number of distinct embeddings
    dup = np.repeat(emb[:2], 5, axis=0)
    assert len(select_diverse_views(dup, 6, seed=42)) == 2
    assert select_diverse_views(np.zeros((0, 8)), 6, seed=1) == []


def test_select_diverse_views_picks_one_per_cluster():
    # three tight groups of views: one representative each
    emb = np.array([[0, 0]] * 4 + [[10, 0]] * 3 + [[0, 10]] * 5, float)
    emb += np.random.default_rng(0).normal(0, 0.01, emb.shape)
    sel = select_diverse_views(emb, 3, seed=42)
    groups = {0 if i < 4 else 1 if i < 7 else 2 for i in sel}
    assert groups == {0, 1, 2}


def test_make_view_downscales_with_nearest_ids():
    rgb = np.random.default_rng(0).integers(0, 255, (512, 512, 3), dtype=np.uint8)
    ids = np.zeros((512, 512), np.int32)
    ids[100:300, 200:400] = 7
    mask = ids == 7
    v = make_view(rgb, mask, AgentPose(1, 2, 0.5), 9, ids, max_side=256)
    assert v.rgb.shape == (256, 256, 3) and v.mask.shape == (256, 256) and v.instance_ids.shape == (256, 256)
    assert set(np.unique(v.instance_ids)) == {0, 7}
    assert v.box == (100, 50, 200, 150) and v.step == 9
    same = make_view(rgb[:200, :200], mask[:200, :200], AgentPose(0, 0, 0), 1, None, max_side=256)
    assert same.rgb.shape == (200, 200, 3) and same.instance_ids is None
    assert same.rgb is not rgb  # an owned copy


def test_crop_box_and_view_image():
    assert crop_box((10, 10, 30, 20), (64, 64), 0.5) == (0, 0, 40, 35)
    v = _view(1, box=(20, 20, 36, 44))
    crop = view_image(v, 0.25, crop=True)
    assert crop.shape[:2] == (36, 36)  # square: the longer box side (24) x 1.5
    assert view_image(v, 0.25, crop=False).shape == (64, 64, 3)


def test_redundant_view_drops_the_smaller_of_the_closest_pair():
    poses = [AgentPose(0, 0, 0), AgentPose(3, 0, 0), AgentPose(3.05, 0, 0.01), AgentPose(0, 3, math.pi)]
    views = [_view(i, p) for i, p in enumerate(poses)]
    infos = [
        ViewInfo(100, np.zeros(3)),
        ViewInfo(100, np.zeros(3)),
        ViewInfo(50, np.zeros(3)),
        ViewInfo(100, np.zeros(3)),
    ]
    assert redundant_view(views, infos) == 2
    infos[2] = ViewInfo(500, np.zeros(3))
    assert redundant_view(views, infos) == 1


def test_select_single_view_nearest_centroid_then_area():
    infos = [
        ViewInfo(10, np.array([1.0, 0, 0])),
        ViewInfo(50, np.array([0.2, 0, 0])),
        ViewInfo(80, np.array([0.2, 0, 0])),
    ]
    assert select_single_view(infos, np.zeros(3)) == 2


@pytest.mark.parametrize("n,rows,cols", [(1, 1, 1), (3, 1, 3), (5, 1, 5), (6, 2, 3)])
def test_collage_layout_and_size(n, rows, cols):
    assert collage_layout(n) == (rows, cols)
    views = [_view(i) for i in range(n)]
    img = make_collage(views, panel_size=64)
    assert img.dtype == np.uint8 and img.shape == (
        rows * (64 + 18) + (rows + 1) * 4,
        cols * 64 + (cols + 1) * 4,
        3,
    )
    # each panel shows its view's colour in the middle and a red outline somewhere
    for i in range(n):
        r, c = divmod(i, cols)
        y = 4 + r * (64 + 18 + 4) + 18 + 32
        x = 4 + c * (64 + 4) + 32
        assert tuple(img[y, x]) == (i, i, i)
    assert np.any(np.all(img == [255, 0, 0], axis=-1))
    # the "View i" label draws dark pixels in each label strip
    assert (img[4 : 4 + 18, 4 : 4 + 64] < 100).any()


def test_collage_rejects_empty():
    with pytest.raises(ValueError):
        make_collage([])
