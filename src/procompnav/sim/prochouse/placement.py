"""Furniture and small-object placement in the rooms of a floor plan, clear of doorways and each other."""

from __future__ import annotations

import numpy as np

from procompnav.sim.prochouse.catalog import Category
from procompnav.sim.prochouse.config import HouseConfig
from procompnav.sim.prochouse.layout import Layout
from procompnav.sim.prochouse.lookalikes import LookalikeSampler
from procompnav.sim.prochouse.objects import PlacedObject, build_object, footprint

__all__ = ["Placer"]

# metres: gap kept to walls and neighbours, around free-standing (center) furniture, and the
# depth of the keep-out zone on each side of a doorway
_WALL_GAP, _CENTER_CLEAR, _DOOR_CLEAR = 0.03, 0.55, 1.0
_DOOR_SIDE = 0.1  # metres the doorway keep-out zone extends past the doorway's ends
_CENTER_MARGIN = 0.7  # metres between a free-standing piece and the walls
_CHAIR_GAP = 0.06  # metres between a chair and its table, or a floor object and its host
_EDGE = 0.02  # metres a small object keeps from the edge of its support surface
_CEILING_GAP = 0.05  # metres kept below the ceiling
_FURNITURE_TRIES, _SMALL_TRIES = 40, 12  # random positions tried before giving up
_TABLES = ("table", "desk", "coffee table")  # hosts of "table_side" furniture (chairs)


class Placer:
    """Places objects one at a time; each draw comes from one seeded stream, so a house is reproducible.

    Attributes:
        objects: the placed objects, in placement order (ids 1, 2, ...).
        interiors: per room, its floor inside the walls ``(x0, y0, x1, y1)`` (m).
        door_zones: per doorway, the floor rectangle kept free of furniture ``(x0, y0, x1, y1)`` (m).
        attributes: the look-alike attribute sampler (shares ``rng``).
    """

    def __init__(self, rng: np.random.Generator, cfg: HouseConfig, layout: Layout) -> None:
        self.rng, self.cfg, self.layout = rng, cfg, layout
        self.objects: list[PlacedObject] = []
        self.attributes = LookalikeSampler(rng, cfg.lookalike_strength)
        t = cfg.wall_thickness / 2
        self.interiors = [(r[0] + t, r[1] + t, r[2] - t, r[3] - t) for r in layout.rooms]
        self.door_zones = []
        for d in layout.doors:
            s = _DOOR_SIDE
            if d.axis == "x":
                self.door_zones.append((d.c - _DOOR_CLEAR, d.a - s, d.c + _DOOR_CLEAR, d.b + s))
            else:
                self.door_zones.append((d.a - s, d.c - _DOOR_CLEAR, d.b + s, d.c + _DOOR_CLEAR))

    def _conflicts(self, aabb: tuple[float, ...], clear: float, skip: int = -1, door: bool = True) -> bool:
        """Whether ``aabb`` blocks a doorway (if ``door``) or comes within ``clear`` of an object."""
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

    def place_furniture(self, cat: Category, room: int) -> PlacedObject | None:
        """Place one piece of ``cat`` in ``room`` by its placement mode; ``None`` if nothing fits."""
        rng = self.rng
        rx0, ry0, rx1, ry1 = self.interiors[room]
        raw = self.attributes.draw(cat)
        mode = cat.placement[0]
        if mode == "table_side":
            tables = [o for o in self.objects if o.room == room and o.cat.name in _TABLES]
            mode = "table_side" if tables else cat.placement[-1]
        for _ in range(_FURNITURE_TRIES):
            if mode == "table_side":
                t = tables[int(rng.integers(len(tables)))].aabb
                k = int(rng.integers(4))  # side of the table; the chair faces it
                ex, ey = footprint(cat, raw, k)
                gap = _CHAIR_GAP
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
                ex, ey = footprint(cat, raw, k)
                m = _CENTER_MARGIN
                if rx1 - rx0 - 2 * m < ex or ry1 - ry0 - 2 * m < ey:
                    return None
                o = (rng.uniform(rx0 + m, rx1 - m - ex), rng.uniform(ry0 + m, ry1 - m - ey))
                z0, clear = 0.0, _CENTER_CLEAR
            else:
                # 0 south, 1 east, 2 north, 3 west; k makes the front face the room
                side = int(rng.integers(4))
                k = side
                ex, ey = footprint(cat, raw, k)
                if ex > rx1 - rx0 or ey > ry1 - ry0:
                    continue
                ax, ay = rng.uniform(rx0, rx1 - ex), rng.uniform(ry0, ry1 - ey)
                o = [(ax, ry0), (rx1 - ex, ay), (ax, ry1 - ey), (rx0, ay)][side]
                z0 = cat.mount_z if mode == "mounted" else 0.0
                clear = 0.0 if mode == "mounted" else _WALL_GAP
            o = (float(o[0]), float(o[1]))
            if o[0] < rx0 - 1e-9 or o[1] < ry0 - 1e-9 or o[0] + ex > rx1 + 1e-9 or o[1] + ey > ry1 + 1e-9:
                continue
            obj = build_object(len(self.objects) + 1, cat, room, False, k, (o[0], o[1], z0), raw, clear)
            skip = -1
            if mode == "table_side":
                skip = next(x.id for x in self.objects if x.aabb == t)
            if obj.aabb[5] > self.cfg.wall_height - _CEILING_GAP:
                return None  # too tall for the ceiling at any position
            if not self._conflicts(obj.aabb, clear, skip=skip):
                self.objects.append(obj)
                return obj
        return None

    def place_small(self, cat: Category, support: PlacedObject | None = None) -> PlacedObject | None:
        """Place one small object on top of, under or next to ``support`` (default: a random host).

        The host's relation is recorded in ``support`` of the returned object; ``None`` if
        nothing fits.
        """
        rng = self.rng
        raw = self.attributes.draw(cat)
        hosts = [o for o in self.objects if not o.small and o.cat.name in cat.rooms]
        modes = [m for m in cat.placement if m != "floor" or hosts]
        for _ in range(_SMALL_TRIES):
            host = support or (hosts[int(rng.integers(len(hosts)))] if hosts else None)
            if host is None:
                return None
            mode = str(rng.choice(modes))
            k = int(rng.integers(4))
            ex, ey = footprint(cat, raw, k)
            if mode in ("top", "under"):
                rect = host.surface if mode == "top" else host.under
                e = _EDGE
                if rect is None or rect[2] - rect[0] < ex + 2 * e or rect[3] - rect[1] < ey + 2 * e:
                    continue
                o = (
                    rng.uniform(rect[0] + e, rect[2] - ex - e),
                    rng.uniform(rect[1] + e, rect[3] - ey - e),
                    0.0 if mode == "under" else rect[4],
                )
                kind = "on_top_of" if mode == "top" else "under"
            else:
                a = host.aabb
                if a[2] > 0.05:  # a host off the floor (wall-mounted) has no floor beside it
                    continue
                side = int(rng.integers(4))
                g = _CHAIR_GAP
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
            origin = (float(o[0]), float(o[1]), float(o[2]))
            obj = build_object(len(self.objects) + 1, cat, host.room, True, k, origin, raw, 0.0)
            if mode == "under" and obj.aabb[5] > host.under[4] - 0.02:  # type: ignore[index]
                continue
            if obj.aabb[5] > self.cfg.wall_height - _CEILING_GAP:
                continue
            if not self._conflicts(
                obj.aabb, 0.01 if mode != "floor" else _WALL_GAP, skip=host.id, door=mode == "floor"
            ):
                obj.support = (kind, host.id)
                self.objects.append(obj)
                return obj
        return None
