"""House floor plans: rooms by recursive rectangle splitting, walls, doorways, room types."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from procompnav.errors import SimulatorError
from procompnav.sim.prochouse.catalog import ROOM_TYPES
from procompnav.sim.prochouse.config import HouseConfig

__all__ = ["Door", "Layout", "generate_layout", "structure_boxes"]

_DM = 10  # layout coordinates are integer decimetres, so shared walls compare exactly
_DOOR_MARGIN = 0.25  # metres of wall kept between a doorway and a room corner


_FLOOR = {
    "kitchen": (196, 196, 188),
    "bathroom": (206, 214, 218),
    "living room": (170, 128, 86),
    "bedroom": (182, 142, 100),
    "office": (150, 118, 86),
    "dining room": (176, 136, 96),
    "hallway": (160, 150, 135),
}
_WALL_TINTS = ((226, 222, 212), (214, 220, 226), (228, 218, 206), (220, 226, 214))
_CEILING = (244, 244, 242)


@dataclass(frozen=True)
class Door:
    """A doorway in the wall line ``axis`` = coordinate ``c`` (m), spanning ``[a, b]`` along it.

    ``axis == "x"``: the wall is the vertical line x = c and the doorway spans y in [a, b];
    ``axis == "y"``: the wall is the horizontal line y = c and the doorway spans x in [a, b].
    """

    axis: str
    c: float
    a: float
    b: float
    rooms: tuple[int, int]


@dataclass(frozen=True)
class Layout:
    """A floor plan: room rectangles (m), their types, wall segments, doorways."""

    width: float
    depth: float
    rooms: tuple[tuple[float, float, float, float], ...]
    types: tuple[str, ...]
    walls: tuple[tuple[str, float, float, float], ...]  # (axis, c, a, b) like Door
    doors: tuple[Door, ...]


def _split(rng: np.random.Generator, w: int, d: int, n: int, min_side: int):
    rects = [(0, 0, w, d)]
    lines: list[tuple[str, int, int, int]] = []
    while len(rects) < n:
        order = sorted(
            range(len(rects)), key=lambda i: -(rects[i][2] - rects[i][0]) * (rects[i][3] - rects[i][1])
        )
        for i in order:
            x0, y0, x1, y1 = rects[i]
            along_x = (x1 - x0) >= (y1 - y0)
            length = (x1 - x0) if along_x else (y1 - y0)
            if length < 2 * min_side:
                continue
            lo, hi = max(min_side, int(0.3 * length)), min(length - min_side, int(0.7 * length))
            if hi < lo:
                continue
            cut = int(rng.integers(lo, hi + 1))
            if along_x:
                rects[i : i + 1] = [(x0, y0, x0 + cut, y1), (x0 + cut, y0, x1, y1)]
                lines.append(("x", x0 + cut, y0, y1))
            else:
                rects[i : i + 1] = [(x0, y0, x1, y0 + cut), (x0, y0 + cut, x1, y1)]
                lines.append(("y", y0 + cut, x0, x1))
            break
        else:
            break
    return rects, lines


def _adjacency(
    rects: list[tuple[int, int, int, int]], need: int
) -> list[tuple[int, int, str, int, int, int]]:
    """Pairs of rooms sharing a wall piece of at least ``need`` decimetres: (i, j, axis, c, lo, hi)."""
    out = []
    for i, (ax0, ay0, ax1, ay1) in enumerate(rects):
        for j in range(i + 1, len(rects)):
            bx0, by0, bx1, by1 = rects[j]
            for c_a, c_b, axis, lo, hi in (
                (ax1, bx0, "x", max(ay0, by0), min(ay1, by1)),
                (ax0, bx1, "x", max(ay0, by0), min(ay1, by1)),
                (ay1, by0, "y", max(ax0, bx0), min(ax1, bx1)),
                (ay0, by1, "y", max(ax0, bx0), min(ax1, bx1)),
            ):
                if c_a == c_b and hi - lo >= need:
                    out.append((i, j, axis, c_a, lo, hi))
    return out


def _find(parent: list[int], i: int) -> int:
    """Union-find root of ``i`` (with path halving)."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def _assign_types(rng: np.random.Generator, rects: list[tuple[int, int, int, int]]) -> list[str]:
    n = len(rects)
    area = [(r[2] - r[0]) * (r[3] - r[1]) for r in rects]
    elong = [max(r[2] - r[0], r[3] - r[1]) / min(r[2] - r[0], r[3] - r[1]) for r in rects]
    types = [""] * n
    free = set(range(n))

    def take(kind: str, key) -> None:
        if not free:
            return
        i = min(sorted(free), key=key)  # sorted: ties go to the lowest index, not to set order
        types[i] = kind
        free.discard(i)

    take("living room", lambda i: -area[i])
    take("bathroom", lambda i: area[i])
    if n >= 6 and free and max(elong[i] for i in free) >= 2.2:
        take("hallway", lambda i: -elong[i])
    take("kitchen", lambda i: (abs(area[i] - 1200), i))
    take("bedroom", lambda i: -area[i])
    extra = ["bedroom", "office", "dining room", "bathroom", "bedroom", "office", "dining room"]
    for k, i in enumerate(sorted(sorted(free), key=lambda i: -area[i])):
        types[i] = extra[(k + int(rng.integers(0, 2))) % len(extra)]
    assert all(t in ROOM_TYPES for t in types)
    return types


def generate_layout(rng: np.random.Generator, cfg: HouseConfig) -> Layout:
    """Draw a connected floor plan.

    Args:
        rng: the house's random generator.
        cfg: house limits (rooms, area, door width).

    Returns:
        A layout whose rooms tile a rectangle, every room reachable through doorways.

    Raises:
        SimulatorError: no plan satisfying ``cfg`` was found (limits contradict each other).
    """
    min_side = int(round(cfg.min_room_side * _DM))
    door = int(round(cfg.door_width * _DM))
    margin = int(round(_DOOR_MARGIN * _DM))
    for _attempt in range(50):
        n = int(rng.integers(cfg.min_rooms, cfg.max_rooms + 1))
        lo_area = max(cfg.min_area_m2, n * cfg.min_room_side**2 * 1.6)
        area = (
            float(rng.uniform(min(lo_area, cfg.max_area_m2), cfg.max_area_m2))
            if lo_area < cfg.max_area_m2
            else cfg.max_area_m2
        )
        aspect = float(rng.uniform(1.0, 1.6))
        w = int(round(np.sqrt(area * aspect) * _DM))
        d = int(round(area * _DM * _DM / w))
        real = w * d / (_DM * _DM)
        if not cfg.min_area_m2 <= real <= cfg.max_area_m2:
            continue
        rects, lines = _split(rng, w, d, n, min_side)
        if len(rects) < cfg.min_rooms:
            continue
        adj = _adjacency(rects, door + 2 * margin)
        # doorways: a random spanning tree over the adjacency graph, plus a few extra loops
        parent = list(range(len(rects)))

        chosen = []
        for k in rng.permutation(len(adj)):
            i, j = adj[k][0], adj[k][1]
            if _find(parent, i) != _find(parent, j):
                parent[_find(parent, i)] = _find(parent, j)
                chosen.append(adj[k])
            elif rng.random() < cfg.extra_door_prob:
                chosen.append(adj[k])
        if len({_find(parent, i) for i in range(len(rects))}) != 1:
            continue
        doors = []
        for i, j, axis, c, lo, hi in sorted(chosen, key=lambda t: (t[0], t[1], t[2], t[3], t[4])):
            start = int(rng.integers(lo + margin, hi - margin - door + 1))
            doors.append(Door(axis, c / _DM, start / _DM, (start + door) / _DM, (i, j)))
        outer = [("y", 0, 0, w), ("y", d, 0, w), ("x", 0, 0, d), ("x", w, 0, d)]
        walls = tuple((a, c / _DM, lo / _DM, hi / _DM) for a, c, lo, hi in outer + lines)
        return Layout(
            width=w / _DM,
            depth=d / _DM,
            rooms=tuple(tuple(v / _DM for v in r) for r in rects),  # type: ignore[misc]
            types=tuple(_assign_types(rng, rects)),
            walls=walls,
            doors=tuple(doors),
        )
    raise SimulatorError(
        f"no floor plan with {cfg.min_rooms}-{cfg.max_rooms} rooms of side >= {cfg.min_room_side} m in "
        f"{cfg.min_area_m2}-{cfg.max_area_m2} m² after 50 attempts; widen the HouseConfig limits"
    )


def structure_boxes(
    layout: Layout, cfg: HouseConfig, rng: np.random.Generator
) -> list[tuple[tuple[float, ...], tuple[int, int, int]]]:
    """Floor slabs (per room), ceiling, wall pieces between doorways and lintels, with colours."""
    t, hgt = cfg.wall_thickness / 2, cfg.wall_height
    out = [
        ((r[0], r[1], -0.05, r[2], r[3], 0.0), _FLOOR[kind])
        for r, kind in zip(layout.rooms, layout.types, strict=True)
    ]
    out.append(((-t, -t, hgt, layout.width + t, layout.depth + t, hgt + 0.05), _CEILING))
    wall = _WALL_TINTS[int(rng.integers(len(_WALL_TINTS)))]
    for axis, c, a, b in layout.walls:
        cuts = sorted((d.a, d.b) for d in layout.doors if d.axis == axis and d.c == c and d.a < b and d.b > a)
        pieces, lo = [], a - t
        for da, db in cuts:
            pieces.append((lo, da))
            lo = db
        pieces.append((lo, b + t))
        for p0, p1 in pieces:
            if p1 - p0 > 1e-6:
                out.append(
                    (
                        (c - t, p0, 0.0, c + t, p1, hgt) if axis == "x" else (p0, c - t, 0.0, p1, c + t, hgt),
                        wall,
                    )
                )
        for da, db in cuts:
            lint = (
                (c - t, da, cfg.door_height, c + t, db, hgt)
                if axis == "x"
                else (da, c - t, cfg.door_height, db, c + t, hgt)
            )
            out.append((lint, wall))
    return [(tuple(round(float(v), 4) for v in b), col) for b, col in out]
