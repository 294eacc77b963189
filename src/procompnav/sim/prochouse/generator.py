"""Seeded house generator: floor plan, furniture, small objects and look-alikes, assembled into a House.

The parts live in :mod:`.layout` (rooms, walls, doorways), :mod:`.placement` (furniture and small
objects), :mod:`.lookalikes` (attributes), :mod:`.objects` (object geometry) and :mod:`.relations`.
"""

from __future__ import annotations

import dataclasses
import logging
import re

import numpy as np

from procompnav.errors import SimulatorError
from procompnav.sim.prochouse.catalog import FURNITURE, SMALL
from procompnav.sim.prochouse.config import HouseConfig
from procompnav.sim.prochouse.house import House
from procompnav.sim.prochouse.layout import Layout, generate_layout, structure_boxes
from procompnav.sim.prochouse.objects import PlacedObject
from procompnav.sim.prochouse.placement import Placer
from procompnav.sim.prochouse.relations import spatial_relations
from procompnav.sim.scenegraph import Room, SceneGraph, SceneObject

__all__ = ["GENERATOR_VERSION", "generate_house", "scene_name", "seed_of_scene"]

#: Bumped whenever the same seed would give a different house or episodes (invalidates caches).
GENERATOR_VERSION = 1

logger = logging.getLogger(__name__)

# furniture every room of a type gets first (placed if it fits), before optional pieces
_ESSENTIAL = {
    "bedroom": ("bed", "nightstand", "wardrobe"),
    "kitchen": ("counter", "refrigerator", "stove", "sink"),
    "living room": ("sofa", "coffee table", "tv"),
    "bathroom": ("toilet", "sink", "bathtub"),
    "office": ("desk", "chair", "shelf"),
    "dining room": ("table", "chair", "chair", "chair"),
    "hallway": ("bench",),
}


def scene_name(seed: int) -> str:
    """The scene id of the house generated from ``seed``."""
    return f"prochouse-s{seed}"


def seed_of_scene(scene_id: str) -> int | None:
    """The seed encoded in a ProcHouse scene id (``"prochouse-s12"``, also as a path) or ``None``."""
    m = re.search(r"prochouse-s(\d+)", scene_id)
    return int(m.group(1)) if m else None


def generate_house(seed: int, cfg: HouseConfig | None = None) -> House:
    """Generate the house of ``seed``; a pure function of ``(seed, cfg)``.

    Args:
        seed: non-negative integer; the scene id is ``"prochouse-s<seed>"``.
        cfg: generation limits and knobs (default ``HouseConfig()``).

    Returns:
        The house with its boxes and scene graph.

    Raises:
        SimulatorError: ``cfg`` admits no floor plan.
    """
    cfg = cfg or HouseConfig()
    if seed < 0:
        raise SimulatorError(f"house seed must be >= 0, got {seed}")
    rng = np.random.default_rng([seed, 0x9E3779B9])
    layout = generate_layout(rng, cfg)
    placer = Placer(rng, cfg, layout)
    rooms_of: dict[str, list[int]] = {}
    for i, kind in enumerate(layout.types):
        rooms_of.setdefault(kind, []).append(i)
    for i, kind in enumerate(layout.types):
        for name in _ESSENTIAL[kind]:
            placer.place_furniture(FURNITURE[name], i)
    # several look-alike instances of a few categories, spread over the rooms that allow them
    eligible = sorted(n for n, c in FURNITURE.items() if any(r in rooms_of for r in c.rooms))
    n_multi = min(cfg.multi_instance_categories, len(eligible))
    for name in rng.choice(eligible, size=n_multi, replace=False):
        cat = FURNITURE[str(name)]
        rooms = [i for r in cat.rooms for i in rooms_of.get(r, [])]
        have = sum(o.cat.name == cat.name for o in placer.objects)
        want = int(rng.integers(cfg.min_instances, cfg.max_instances + 1))
        for _ in range(max(0, want - have) * 2):
            if sum(o.cat.name == cat.name for o in placer.objects) >= want:
                break
            placer.place_furniture(cat, rooms[int(rng.integers(len(rooms)))])
    for i, kind in enumerate(layout.types):
        x0, y0, x1, y1 = placer.interiors[i]
        area = (x1 - x0) * (y1 - y0)
        options = sorted(n for n, c in FURNITURE.items() if kind in c.rooms)
        for _ in range(int(rng.integers(2, 6))):
            used = sum(
                (o.aabb[3] - o.aabb[0]) * (o.aabb[4] - o.aabb[1])
                for o in placer.objects
                if o.room == i and o.aabb[2] < 0.05
            )
            if used > cfg.furniture_coverage * area:
                break
            placer.place_furniture(FURNITURE[str(rng.choice(options))], i)
    furniture = list(placer.objects)
    small_names = sorted(SMALL)
    for name in rng.choice(
        small_names, size=min(cfg.multi_instance_small_categories, len(small_names)), replace=False
    ):
        for _ in range(
            int(rng.integers(cfg.min_instances, max(cfg.min_instances, cfg.max_instances - 1) + 1))
        ):
            placer.place_small(SMALL[str(name)])
    for host in furniture:
        if host.surface is None and host.under is None:
            continue
        fits = [n for n in small_names if host.cat.name in SMALL[n].rooms]
        if not fits:
            continue
        for _ in range(min(4, int(rng.poisson(cfg.small_object_density)))):
            placer.place_small(SMALL[str(rng.choice(fits))], support=host)
    return _assemble(seed, cfg, layout, placer.objects, structure_boxes(layout, cfg, rng))


def _assemble(seed: int, cfg: HouseConfig, layout: Layout, objs: list[PlacedObject], structure) -> House:
    """The house record: structure and object boxes, rooms, doorways and the scene graph."""
    rows = [(box, 0, col) for box, col in structure] + [
        (box, o.id, col) for o in objs for box, col in o.parts
    ]
    rooms = tuple(
        Room(i, kind, tuple(float(v) for v in r))  # type: ignore[arg-type]
        for i, (r, kind) in enumerate(zip(layout.rooms, layout.types, strict=True))
    )
    sg = SceneGraph(
        scene_id=scene_name(seed),
        objects=tuple(
            SceneObject(o.id, o.cat.name, dict(o.attrs), o.room, o.aabb[:3], o.aabb[3:], o.small)  # type: ignore[arg-type]
            for o in objs
        ),
        rooms=rooms,
        relations=tuple(spatial_relations(objs)),
        metadata={"generator": "prochouse", "seed": seed, "width": layout.width, "depth": layout.depth},
    )
    return House(
        scene_id=scene_name(seed),
        seed=seed,
        width=layout.width,
        depth=layout.depth,
        wall_height=cfg.wall_height,
        boxes=np.array([r[0] for r in rows], dtype=np.float64),
        box_ids=np.array([r[1] for r in rows], dtype=np.int32),
        box_colors=np.array([r[2] for r in rows], dtype=np.uint8),
        rooms=rooms,
        doors=layout.doors,
        scene_graph=sg,
        house_config=dataclasses.asdict(cfg),
    )
