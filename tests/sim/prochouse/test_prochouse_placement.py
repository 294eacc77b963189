"""The generator's parts: look-alike attributes, object geometry, placement and spatial relations."""

import numpy as np
import pytest

from procompnav.sim.prochouse.catalog import FURNITURE, SMALL
from procompnav.sim.prochouse.config import HouseConfig
from procompnav.sim.prochouse.layout import generate_layout
from procompnav.sim.prochouse.lookalikes import SCALES, LookalikeSampler
from procompnav.sim.prochouse.objects import PlacedObject, build_object, footprint, rotate_rect
from procompnav.sim.prochouse.placement import Placer
from procompnav.sim.prochouse.relations import spatial_relations


@pytest.mark.parametrize("k", range(5))
def test_rotate_rect_quarter_turns(k):
    rect = (0.5, 1.0, 2.0, 1.5)  # 1.5 x 0.5
    r = rotate_rect(rect, k)
    w, d = r[2] - r[0], r[3] - r[1]
    assert (w, d) == pytest.approx((1.5, 0.5) if k % 2 == 0 else (0.5, 1.5))
    assert rotate_rect(rect, k) == rotate_rect(rect, k + 4)
    assert rotate_rect(rotate_rect(rect, k), 4 - k % 4) == pytest.approx(rect)


@pytest.mark.parametrize("k", range(4))
def test_built_object_sits_at_its_origin_with_its_footprint(k):
    cat = FURNITURE["table"]
    raw = ("brown", "wood", 1.0, cat.dims)
    obj = build_object(7, cat, 2, False, k, (1.0, 2.0, 0.0), raw, 0.03)
    ex, ey = footprint(cat, raw, k)
    assert obj.id == 7 and obj.room == 2 and obj.attrs["color"] == "brown"
    assert obj.aabb[:3] == pytest.approx((1.0, 2.0, 0.0), abs=1e-4)
    assert obj.aabb[3] - obj.aabb[0] == pytest.approx(ex, abs=2e-4)
    assert obj.aabb[4] - obj.aabb[1] == pytest.approx(ey, abs=2e-4)
    assert obj.surface is not None and obj.surface[4] == pytest.approx(obj.aabb[5], abs=1e-3)


def test_lookalikes_copy_the_prototype_and_change_at_most_two_attributes():
    cat = FURNITURE["cabinet"]
    same = LookalikeSampler(np.random.default_rng(0), lookalike_strength=1.0)
    proto = same.draw(cat)
    assert proto[2] in SCALES
    for _ in range(50):
        color, material, scale, dims = same.draw(cat)
        assert dims == proto[3]  # base dims are the prototype's
        assert (color != proto[0]) + (material != proto[1]) + (scale != proto[2]) <= 2
    fresh = LookalikeSampler(np.random.default_rng(0), lookalike_strength=0.0)
    first = fresh.draw(cat)
    assert all(fresh.draw(cat)[3] != first[3] for _ in range(20))  # dims jitter on every fresh draw


def _placer(seed=3):
    rng = np.random.default_rng([seed, 0x9E3779B9])
    cfg = HouseConfig()
    return Placer(rng, cfg, generate_layout(rng, cfg))


def test_placed_furniture_stays_in_its_room_and_out_of_doorways():
    placer = _placer()
    placed = []
    for room, kind in enumerate(placer.layout.types):
        for name in sorted(n for n, c in FURNITURE.items() if kind in c.rooms)[:4]:
            obj = placer.place_furniture(FURNITURE[name], room)
            if obj is not None:
                placed.append(obj)
    assert len(placed) >= 5 and [o.id for o in placer.objects] == list(range(1, len(placer.objects) + 1))
    for o in placed:
        x0, y0, x1, y1 = placer.interiors[o.room]
        a = o.aabb
        assert x0 - 1e-6 <= a[0] and a[3] <= x1 + 1e-6 and y0 - 1e-6 <= a[1] and a[4] <= y1 + 1e-6
        assert a[5] <= placer.cfg.wall_height
        for zx0, zy0, zx1, zy1 in placer.door_zones:
            assert not (
                a[0] < zx1 and zx0 < a[3] and a[1] < zy1 and zy0 < a[4] and a[2] < placer.cfg.door_height
            )


def test_small_object_on_a_host_records_its_support():
    placer = _placer()
    room = next(i for i, kind in enumerate(placer.layout.types) if kind in FURNITURE["table"].rooms)
    table = placer.place_furniture(FURNITURE["table"], room)
    assert table is not None
    book = next(b for b in (placer.place_small(SMALL["book"], support=table) for _ in range(10)) if b)
    assert book.small and book.room == table.room and book.support == ("on_top_of", table.id)
    x0, y0, x1, y1, z = table.surface
    assert book.aabb[2] == pytest.approx(z, abs=1e-3)
    assert x0 <= book.aabb[0] and book.aabb[3] <= x1 and y0 <= book.aabb[1] and book.aabb[4] <= y1


def _obj(i, aabb, room=0, small=False, support=None):
    return PlacedObject(i, FURNITURE["cabinet"], room, {}, [], aabb, 0.0, small=small, support=support)


def test_spatial_relations_support_then_near_furniture_then_near_small_objects():
    objs = [
        _obj(1, (0.0, 0.0, 0.0, 1.0, 1.0, 1.0)),
        _obj(2, (1.2, 0.0, 0.0, 2.0, 1.0, 1.0)),  # 0.2 m from 1: next to it
        _obj(3, (2.5, 0.0, 0.0, 3.0, 1.0, 1.0)),  # 0.5 m from 2: not
        _obj(4, (0.0, 1.1, 0.0, 1.0, 2.0, 1.0), room=1),  # 0.1 m from 1, another room: not
        _obj(5, (0.1, 0.1, 1.0, 0.2, 0.2, 1.1), small=True, support=("on_top_of", 1)),
        _obj(6, (0.3, 0.1, 1.0, 0.4, 0.2, 1.1), small=True, support=("on_top_of", 1)),  # 0.1 m from 5
        _obj(7, (0.8, 0.8, 1.0, 0.9, 0.9, 1.1), small=True, support=("on_top_of", 1)),  # 0.4 m from 6
    ]
    rels = [(r.kind, r.subject, r.object) for r in spatial_relations(objs)]
    assert rels == [
        ("on_top_of", 5, 1),
        ("on_top_of", 6, 1),
        ("on_top_of", 7, 1),
        ("next_to", 1, 2),
        ("next_to", 5, 6),
    ]
