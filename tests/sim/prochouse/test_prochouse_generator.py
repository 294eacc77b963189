"""House generation: determinism, house constraints, categories, look-alikes, files."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from procompnav.sim.prochouse.catalog import COLORS, FURNITURE, MATERIALS, ROOM_TYPES
from procompnav.sim.prochouse.catalog import SMALL as SMALL_CATS
from procompnav.sim.prochouse.config import HouseConfig
from procompnav.sim.prochouse.generator import generate_house, seed_of_scene
from procompnav.sim.prochouse.scene_io import load_scene, save_scene
from procompnav.sim.scenegraph import RELATIONS

SMALL = HouseConfig(min_rooms=4, max_rooms=5, min_area_m2=60.0, max_area_m2=80.0)


def test_same_seed_gives_byte_identical_files(tmp_path):
    a = save_scene(generate_house(5, SMALL), tmp_path / "a")
    b = save_scene(generate_house(5, SMALL), tmp_path / "b")
    for kind in ("glb", "scene", "house"):
        assert a[kind].read_bytes() == b[kind].read_bytes(), kind
    c = save_scene(generate_house(6, SMALL), tmp_path / "c")
    assert c["house"].read_bytes() != a["house"].read_bytes()


def test_catalog_sizes():
    assert len(FURNITURE) >= 25 and len(SMALL_CATS) >= 15
    for cat in [*FURNITURE.values(), *SMALL_CATS.values()]:
        assert set(cat.colors) <= set(COLORS) and set(cat.materials) <= set(MATERIALS)


@pytest.mark.parametrize("seed", range(8))
def test_house_constraints(seed):
    cfg = HouseConfig()
    house = generate_house(seed)
    sg = house.scene_graph
    assert cfg.min_rooms <= len(house.rooms) <= cfg.max_rooms
    assert cfg.min_area_m2 <= house.width * house.depth <= cfg.max_area_m2
    assert {r.type for r in house.rooms} <= set(ROOM_TYPES)
    assert house.boxes[:, 5].max() == pytest.approx(cfg.wall_height + 0.05)  # ceiling slab on the walls
    ids = {o.id for o in sg.objects}
    assert set(np.unique(house.box_ids)) == ids | {0}
    for o in sg.objects:
        assert set(o.attributes) == {"color", "material", "size", "shape"}
        assert o.attributes["color"] in COLORS
        assert -0.1 <= o.bbox_min[0] and o.bbox_max[0] <= house.width + 0.1
        assert -0.1 <= o.bbox_min[1] and o.bbox_max[1] <= house.depth + 0.1
    for r in sg.relations:
        assert r.kind in RELATIONS and r.subject in ids and r.object in ids
    counts = Counter(o.category for o in sg.objects if not o.small)
    assert any(2 <= n <= 6 for n in counts.values())
    assert len(house.doors) >= len(house.rooms) - 1  # a spanning tree at least


def test_furniture_does_not_interpenetrate(small_house):
    objs = [o for o in small_house.scene_graph.objects if not o.small]
    lo = np.array([o.bbox_min for o in objs])
    hi = np.array([o.bbox_max for o in objs])
    overlap = np.all((lo[:, None] < hi[None] - 1e-6) & (lo[None] < hi[:, None] - 1e-6), axis=-1)
    np.fill_diagonal(overlap, False)
    assert not overlap.any()


def test_many_houses_have_multi_instance_targets():
    hits = 0
    for seed in range(10):
        counts = Counter(o.category for o in generate_house(seed, SMALL).scene_graph.objects)
        hits += sum(2 <= n <= 6 for n in counts.values()) >= 3
    assert hits >= 8


def test_lookalikes_share_most_attributes():
    cfg = HouseConfig(lookalike_strength=1.0)
    shared = []
    for seed in range(4):
        sg = generate_house(seed, cfg).scene_graph
        for cat in {o.category for o in sg.objects}:
            inst = sg.of_category(cat)
            for o in inst[1:]:
                shared.append(
                    sum(
                        o.attributes[k] == inst[0].attributes[k]
                        for k in ("color", "material", "size", "shape")
                    )
                )
    assert shared and min(shared) >= 2  # at most two attributes differ
    assert np.mean(shared) >= 2.8


def test_lookalike_knob_zero_gives_more_variety():
    def variety(strength: float) -> float:
        diffs = []
        for seed in range(4):
            sg = generate_house(seed, HouseConfig(lookalike_strength=strength)).scene_graph
            for cat in {o.category for o in sg.objects}:
                inst = sg.of_category(cat)
                diffs += [o.attributes["color"] != inst[0].attributes["color"] for o in inst[1:]]
        return float(np.mean(diffs))

    assert variety(0.0) > variety(1.0)


def test_reload_reproduces_geometry(tmp_path, small_house):
    save_scene(small_house, tmp_path)
    back = load_scene(tmp_path, small_house.scene_id)
    np.testing.assert_array_equal(back.boxes, small_house.boxes)
    np.testing.assert_array_equal(back.box_ids, small_house.box_ids)
    np.testing.assert_array_equal(back.box_colors, small_house.box_colors)
    assert back.scene_graph.to_json() == small_house.scene_graph.to_json()
    assert back.rooms == small_house.rooms and back.doors == small_house.doors


def test_scene_ids_encode_the_seed(small_house):
    assert seed_of_scene(small_house.scene_id) == 3
    assert seed_of_scene("prochouse/prochouse-s42.glb") == 42
    assert seed_of_scene("hm3d/val/xyz.basis.glb") is None
