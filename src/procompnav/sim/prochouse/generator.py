"""Seeded house generator: floor plan, structure, furniture, small objects, look-alikes, relations."""

from __future__ import annotations

import dataclasses
import logging
import re
from dataclasses import dataclass, field

import numpy as np

from procompnav.errors import SimulatorError
from procompnav.sim.prochouse.catalog import (
    COLORS,
    FURNITURE,
    SMALL,
    Category,
    build_parts,
    role_color,
    shape_of,
)
from procompnav.sim.prochouse.config import HouseConfig
from procompnav.sim.prochouse.house import House
from procompnav.sim.prochouse.layout import Layout, generate_layout, structure_boxes
from procompnav.sim.scenegraph import Relation, Room, SceneGraph, SceneObject

__all__ = ["GENERATOR_VERSION", "generate_house", "scene_name", "seed_of_scene"]

#: Bumped whenever the same seed would give a different house or episodes (invalidates caches).
GENERATOR_VERSION = 1

logger = logging.getLogger(__name__)

_ESSENTIAL = {
    "bedroom": ("bed", "nightstand", "wardrobe"),
    "kitchen": ("counter", "refrigerator", "stove", "sink"),
    "living room": ("sofa", "coffee table", "tv"),
    "bathroom": ("toilet", "sink", "bathtub"),
    "office": ("desk", "chair", "shelf"),
    "dining room": ("table", "chair", "chair", "chair"),
    "hallway": ("bench",),
}
_SCALES = (0.8, 1.0, 1.25)  # small / medium / large
_WALL_GAP, _CENTER_CLEAR, _DOOR_CLEAR = 0.03, 0.55, 1.0  # metres


def scene_name(seed: int) -> str:
    """The scene id of the house generated from ``seed``."""
    return f"prochouse-s{seed}"


def seed_of_scene(scene_id: str) -> int | None:
    """The seed encoded in a ProcHouse scene id (``"prochouse-s12"``, also as a path) or ``None``."""
    m = re.search(r"prochouse-s(\d+)", scene_id)
    return int(m.group(1)) if m else None


@dataclass
class _Obj:
    id: int
    cat: Category
    room: int
    attrs: dict[str, str]
    parts: list[tuple[tuple[float, ...], tuple[int, int, int]]]
    aabb: tuple[float, ...]  # xmin, ymin, zmin, xmax, ymax, zmax
    clear: float
    surface: tuple[float, ...] | None = None
    under: tuple[float, ...] | None = None
    small: bool = False
    support: tuple[str, int] | None = None  # (relation kind, object id)
    smalls: list[tuple[float, ...]] = field(default_factory=list)


def _rot(rect: tuple[float, float, float, float], k: int) -> tuple[float, float, float, float]:
    """Rotate a local rectangle by k * 90° counter-clockwise about the origin."""
    xs = np.array([rect[0], rect[2]])
    ys = np.array([rect[1], rect[3]])
    px, py = [(xs, ys), (-ys, xs), (-xs, -ys), (ys, -xs)][k % 4]
    return float(px.min()), float(py.min()), float(px.max()), float(py.max())


class _Builder:
    def __init__(self, rng: np.random.Generator, cfg: HouseConfig, layout: Layout) -> None:
        self.rng, self.cfg, self.layout = rng, cfg, layout
        self.objects: list[_Obj] = []
        self.protos: dict[str, tuple[str, str, float, tuple[float, float, float]]] = {}
        t = cfg.wall_thickness / 2
        self.interiors = [(r[0] + t, r[1] + t, r[2] - t, r[3] - t) for r in layout.rooms]
        self.door_zones = []
        for d in layout.doors:
            if d.axis == "x":
                self.door_zones.append((d.c - _DOOR_CLEAR, d.a - 0.1, d.c + _DOOR_CLEAR, d.b + 0.1))
            else:
                self.door_zones.append((d.a - 0.1, d.c - _DOOR_CLEAR, d.b + 0.1, d.c + _DOOR_CLEAR))

    # ---- attributes and look-alikes --------------------------------------------------------
    def _fresh(self, cat: Category) -> tuple[str, str, float, tuple[float, float, float]]:
        rng = self.rng
        dims = tuple(float(v * (1 + cat.jitter * rng.uniform(-1, 1))) for v in cat.dims)
        scale = float(rng.choice(_SCALES, p=(0.25, 0.5, 0.25)))
        return str(rng.choice(cat.colors)), str(rng.choice(cat.materials)), scale, dims  # type: ignore[return-value]

    def attributes(self, cat: Category) -> tuple[str, str, float, tuple[float, float, float]]:
        """Colour, material, scale and base dims; later instances are look-alikes of the first."""
        rng = self.rng
        proto = self.protos.get(cat.name)
        if proto is None:
            self.protos[cat.name] = proto = self._fresh(cat)
            return proto
        if rng.random() >= self.cfg.lookalike_strength:
            return self._fresh(cat)
        color, material, scale, dims = proto
        # a look-alike differs in 0-2 intrinsic attributes; its nearby objects and room differ anyway
        n_vary = int(rng.choice(3, p=(0.3, 0.5, 0.2)))
        for axis in rng.permutation(["color", "size", "material"])[:n_vary]:
            if axis == "color" and len(cat.colors) > 1:
                color = str(rng.choice([c for c in cat.colors if c != color]))
            elif axis == "size":
                scale = float(rng.choice([s for s in _SCALES if s != scale]))
            elif axis == "material" and len(cat.materials) > 1:
                material = str(rng.choice([m for m in cat.materials if m != material]))
        return color, material, scale, dims

    # ---- geometry ---------------------------------------------------------------------------
    def _conflicts(self, aabb: tuple[float, ...], clear: float, skip: int = -1, door: bool = True) -> bool:
        x0, y0, z0, x1, y1, z1 = aabb
        if door:
            for zx0, zy0, zx1, zy1 in self.door_zones:
                if x0 < zx1 and zx0 < x1 and y0 < zy1 and zy0 < y1 and z0 < self.cfg.door_height:
                    return True
        for o in self.objects:
            if o.id == skip:
                continue
            c = max(clear, o.clear)
            a = o.aabb
            if (
                x0 - c < a[3]
                and a[0] < x1 + c
                and y0 - c < a[4]
                and a[1] < y1 + c
                and z0 < a[5]
                and a[2] < z1
            ):
                return True
        return False

    def _make(
        self,
        cat: Category,
        room: int,
        small: bool,
        k: int,
        origin: tuple[float, float, float],
        attrs_raw: tuple[str, str, float, tuple[float, float, float]],
        clear: float,
    ) -> _Obj:
        """Build the world-frame object with local frame rotated by k*90° and its AABB min at origin."""
        color, material, scale, dims = attrs_raw
        w, d, h = (v * scale for v in dims)
        parts, surface, under = build_parts(cat, w, d, h)
        lx0 = min(p.box[0] for p in parts)
        ly0 = min(p.box[1] for p in parts)
        lx1 = max(p.box[3] for p in parts)
        ly1 = max(p.box[4] for p in parts)
        ext = _rot((lx0, ly0, lx1, ly1), k)
        ox, oy = origin[0] - ext[0], origin[1] - ext[1]
        main = COLORS[color]

        def world(rect: tuple[float, ...], z0: float, z1: float) -> tuple[float, ...]:
            r = _rot(rect[:4], k)  # type: ignore[arg-type]
            return tuple(
                round(v, 4)
                for v in (r[0] + ox, r[1] + oy, origin[2] + z0, r[2] + ox, r[3] + oy, origin[2] + z1)
            )

        wparts = [
            (world((b[0], b[1], b[3], b[4]), b[2], b[5]), role_color(p.role, main, material))
            for p in parts
            for b in [p.box]
        ]
        boxes = np.array([b for b, _ in wparts])
        aabb = tuple(float(v) for v in (*boxes[:, :3].min(0), *boxes[:, 3:].max(0)))
        size = "small" if scale < 0.9 else ("large" if scale > 1.12 else "medium")
        attrs = {"color": color, "material": material, "size": size, "shape": shape_of(cat, w, d, h)}
        obj = _Obj(len(self.objects) + 1, cat, room, attrs, wparts, aabb, clear, small=small)
        if surface is not None:
            ws = world(surface, surface[4], surface[4])
            obj.surface = (ws[0], ws[1], ws[3], ws[4], ws[2])
        if under is not None:
            wu = world(under, under[4], under[4])
            obj.under = (wu[0], wu[1], wu[3], wu[4], wu[2])
        return obj

    def _ext(
        self, cat: Category, raw: tuple[str, str, float, tuple[float, float, float]], k: int
    ) -> tuple[float, float]:
        w, d, h = (v * raw[2] for v in raw[3])
        parts, _, _ = build_parts(cat, w, d, h)
        r = _rot(
            (
                min(p.box[0] for p in parts),
                min(p.box[1] for p in parts),
                max(p.box[3] for p in parts),
                max(p.box[4] for p in parts),
            ),
            k,
        )
        return r[2] - r[0], r[3] - r[1]

    def place_furniture(self, cat: Category, room: int) -> _Obj | None:
        rng = self.rng
        rx0, ry0, rx1, ry1 = self.interiors[room]
        raw = self.attributes(cat)
        mode = cat.placement[0]
        if mode == "table_side":
            tables = [
                o for o in self.objects if o.room == room and o.cat.name in ("table", "desk", "coffee table")
            ]
            mode = "table_side" if tables else cat.placement[-1]
        for _ in range(40):
            if mode == "table_side":
                t = tables[int(rng.integers(len(tables)))].aabb
                k = int(rng.integers(4))  # side of the table; the chair faces it
                ex, ey = self._ext(cat, raw, k)
                gap = 0.06
                if k == 0:
                    o = (rng.uniform(t[0], max(t[0], t[3] - ex)), t[1] - gap - ey)
                elif k == 2:
                    o = (rng.uniform(t[0], max(t[0], t[3] - ex)), t[4] + gap)
                elif k == 1:
                    o = (t[3] + gap, rng.uniform(t[1], max(t[1], t[4] - ey)))
                else:
                    o = (t[0] - gap - ex, rng.uniform(t[1], max(t[1], t[4] - ey)))
                z0, clear = 0.0, _WALL_GAP
            elif mode == "center":
                k = int(rng.integers(2))
                ex, ey = self._ext(cat, raw, k)
                m = 0.7
                if rx1 - rx0 - 2 * m < ex or ry1 - ry0 - 2 * m < ey:
                    return None
                o = (rng.uniform(rx0 + m, rx1 - m - ex), rng.uniform(ry0 + m, ry1 - m - ey))
                z0, clear = 0.0, _CENTER_CLEAR
            else:
                side = int(
                    rng.integers(4)
                )  # 0 south, 1 east, 2 north, 3 west; k makes the front face the room
                k = side
                ex, ey = self._ext(cat, raw, k)
                if ex > rx1 - rx0 or ey > ry1 - ry0:
                    continue
                ax, ay = rng.uniform(rx0, rx1 - ex), rng.uniform(ry0, ry1 - ey)
                o = [(ax, ry0), (rx1 - ex, ay), (ax, ry1 - ey), (rx0, ay)][side]
                z0 = cat.mount_z if mode == "mounted" else 0.0
                clear = 0.0 if mode == "mounted" else _WALL_GAP
            o = (float(o[0]), float(o[1]))
            if o[0] < rx0 - 1e-9 or o[1] < ry0 - 1e-9 or o[0] + ex > rx1 + 1e-9 or o[1] + ey > ry1 + 1e-9:
                continue
            obj = self._make(cat, room, False, k, (o[0], o[1], z0), raw, clear)
            skip = -1
            if mode == "table_side":
                skip = next(x.id for x in self.objects if x.aabb == t)
            if obj.aabb[5] > self.cfg.wall_height - 0.05:
                return None  # too tall for the ceiling at any position
            if not self._conflicts(obj.aabb, clear, skip=skip):
                self.objects.append(obj)
                return obj
        return None

    def place_small(self, cat: Category, support: _Obj | None = None) -> _Obj | None:
        rng = self.rng
        raw = self.attributes(cat)
        hosts = [o for o in self.objects if not o.small and o.cat.name in cat.rooms]
        modes = [m for m in cat.placement if m != "floor" or hosts]
        for _ in range(12):
            host = support or (hosts[int(rng.integers(len(hosts)))] if hosts else None)
            if host is None:
                return None
            mode = str(rng.choice(modes))
            k = int(rng.integers(4))
            ex, ey = self._ext(cat, raw, k)
            if mode in ("top", "under"):
                rect = host.surface if mode == "top" else host.under
                if rect is None or rect[2] - rect[0] < ex + 0.04 or rect[3] - rect[1] < ey + 0.04:
                    continue
                o = (
                    rng.uniform(rect[0] + 0.02, rect[2] - ex - 0.02),
                    rng.uniform(rect[1] + 0.02, rect[3] - ey - 0.02),
                    0.0 if mode == "under" else rect[4],
                )
                kind = "on_top_of" if mode == "top" else "under"
            else:
                a = host.aabb
                if a[2] > 0.05:
                    continue
                side = int(rng.integers(4))
                g = 0.06
                o = [
                    (rng.uniform(a[0], a[3]), a[1] - g - ey),
                    (a[3] + g, rng.uniform(a[1], a[4])),
                    (rng.uniform(a[0], a[3]), a[4] + g),
                    (a[0] - g - ex, rng.uniform(a[1], a[4])),
                ][side] + (0.0,)
                rx0, ry0, rx1, ry1 = self.interiors[host.room]
                if o[0] < rx0 or o[1] < ry0 or o[0] + ex > rx1 or o[1] + ey > ry1:
                    continue
                kind = "next_to"
            obj = self._make(cat, host.room, True, k, (float(o[0]), float(o[1]), float(o[2])), raw, 0.0)
            if mode == "under" and obj.aabb[5] > host.under[4] - 0.02:  # type: ignore[index]
                continue
            if obj.aabb[5] > self.cfg.wall_height - 0.05:
                continue
            if not self._conflicts(
                obj.aabb, 0.01 if mode != "floor" else _WALL_GAP, skip=host.id, door=mode == "floor"
            ):
                obj.support = (kind, host.id)
                self.objects.append(obj)
                return obj
        return None


def _relations(objs: list[_Obj]) -> list[Relation]:
    rels = [Relation(o.support[0], o.id, o.support[1]) for o in objs if o.support]
    floor = [o for o in objs if not o.small]
    for i, a in enumerate(floor):
        for b in floor[i + 1 :]:
            if a.room != b.room:
                continue
            gx = max(a.aabb[0] - b.aabb[3], b.aabb[0] - a.aabb[3])
            gy = max(a.aabb[1] - b.aabb[4], b.aabb[1] - a.aabb[4])
            if max(gx, gy) < 0.35:
                rels.append(Relation("next_to", a.id, b.id))
    tops: dict[int, list[_Obj]] = {}
    for o in objs:
        if o.support and o.support[0] == "on_top_of":
            tops.setdefault(o.support[1], []).append(o)
    for group in tops.values():
        for i, a in enumerate(group):
            for b in group[i + 1 :]:
                gx = max(a.aabb[0] - b.aabb[3], b.aabb[0] - a.aabb[3])
                gy = max(a.aabb[1] - b.aabb[4], b.aabb[1] - a.aabb[4])
                if max(gx, gy) < 0.25:
                    rels.append(Relation("next_to", a.id, b.id))
    return rels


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
    b = _Builder(rng, cfg, layout)
    rooms_of: dict[str, list[int]] = {}
    for i, kind in enumerate(layout.types):
        rooms_of.setdefault(kind, []).append(i)
    for i, kind in enumerate(layout.types):
        for name in _ESSENTIAL[kind]:
            b.place_furniture(FURNITURE[name], i)
    # several look-alike instances of a few categories, spread over the rooms that allow them
    eligible = sorted(n for n, c in FURNITURE.items() if any(r in rooms_of for r in c.rooms))
    n_multi = min(cfg.multi_instance_categories, len(eligible))
    for name in rng.choice(eligible, size=n_multi, replace=False):
        cat = FURNITURE[str(name)]
        rooms = [i for r in cat.rooms for i in rooms_of.get(r, [])]
        have = sum(o.cat.name == cat.name for o in b.objects)
        want = int(rng.integers(cfg.min_instances, cfg.max_instances + 1))
        for _ in range(max(0, want - have) * 2):
            if sum(o.cat.name == cat.name for o in b.objects) >= want:
                break
            b.place_furniture(cat, rooms[int(rng.integers(len(rooms)))])
    for i, kind in enumerate(layout.types):
        x0, y0, x1, y1 = b.interiors[i]
        area = (x1 - x0) * (y1 - y0)
        options = sorted(n for n, c in FURNITURE.items() if kind in c.rooms)
        for _ in range(int(rng.integers(2, 6))):
            used = sum(
                (o.aabb[3] - o.aabb[0]) * (o.aabb[4] - o.aabb[1])
                for o in b.objects
                if o.room == i and o.aabb[2] < 0.05
            )
            if used > cfg.furniture_coverage * area:
                break
            b.place_furniture(FURNITURE[str(rng.choice(options))], i)
    furniture = list(b.objects)
    small_names = sorted(SMALL)
    for name in rng.choice(
        small_names, size=min(cfg.multi_instance_small_categories, len(small_names)), replace=False
    ):
        for _ in range(
            int(rng.integers(cfg.min_instances, max(cfg.min_instances, cfg.max_instances - 1) + 1))
        ):
            b.place_small(SMALL[str(name)])
    for host in furniture:
        if host.surface is None and host.under is None:
            continue
        fits = [n for n in small_names if host.cat.name in SMALL[n].rooms]
        if not fits:
            continue
        for _ in range(min(4, int(rng.poisson(cfg.small_object_density)))):
            b.place_small(SMALL[str(rng.choice(fits))], support=host)
    return _assemble(seed, cfg, layout, b.objects, structure_boxes(layout, cfg, rng))


def _assemble(seed: int, cfg: HouseConfig, layout: Layout, objs: list[_Obj], structure) -> House:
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
        relations=tuple(_relations(objs)),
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
