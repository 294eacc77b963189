"""Placed objects: a catalog category turned into world-frame boxes, footprint, surfaces and attributes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from procompnav.sim.prochouse.catalog import COLORS, Category, build_parts, role_color, shape_of
from procompnav.sim.prochouse.lookalikes import RawAttributes

__all__ = ["PlacedObject", "build_object", "footprint", "rotate_rect"]

# scale thresholds of the size words (between the small 0.8 / medium 1.0 / large 1.25 classes)
_SMALL_BELOW, _LARGE_ABOVE = 0.9, 1.12


@dataclass
class PlacedObject:
    """One object of the house under construction (world frame, metres).

    Attributes:
        id: instance id, 1, 2, ... in placement order.
        cat: its catalog entry.
        room: index of its room.
        attrs: ``color``, ``material``, ``size``, ``shape`` words.
        parts: (box (x0, y0, z0, x1, y1, z1), sRGB colour) per part.
        aabb: xmin, ymin, zmin, xmax, ymax, zmax over its parts.
        clear: free gap it keeps to other objects (m).
        surface: top support ``(x0, y0, x1, y1, z)`` for small objects, or ``None``.
        under: space under it ``(x0, y0, x1, y1, z)`` (z = its ceiling), or ``None``.
        small: a small object (on, under or next to furniture).
        support: ``(relation kind, host object id)`` of a small object.
    """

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


def rotate_rect(rect: tuple[float, float, float, float], k: int) -> tuple[float, float, float, float]:
    """Rotate a local rectangle ``(x0, y0, x1, y1)`` by k * 90° counter-clockwise about the origin."""
    xs = np.array([rect[0], rect[2]])
    ys = np.array([rect[1], rect[3]])
    px, py = [(xs, ys), (-ys, xs), (-xs, -ys), (ys, -xs)][k % 4]
    return float(px.min()), float(py.min()), float(px.max()), float(py.max())


def footprint(cat: Category, raw: RawAttributes, k: int) -> tuple[float, float]:
    """Extent (x, y) in metres of the object's parts rotated by k * 90°."""
    w, d, h = (v * raw[2] for v in raw[3])
    parts, _, _ = build_parts(cat, w, d, h)
    r = rotate_rect(
        (
            min(p.box[0] for p in parts),
            min(p.box[1] for p in parts),
            max(p.box[3] for p in parts),
            max(p.box[4] for p in parts),
        ),
        k,
    )
    return r[2] - r[0], r[3] - r[1]


def build_object(
    obj_id: int,
    cat: Category,
    room: int,
    small: bool,
    k: int,
    origin: tuple[float, float, float],
    raw: RawAttributes,
    clear: float,
) -> PlacedObject:
    """The world-frame object, its local frame rotated by k * 90° and its AABB minimum at ``origin``."""
    color, material, scale, dims = raw
    w, d, h = (v * scale for v in dims)
    parts, surface, under = build_parts(cat, w, d, h)
    lx0 = min(p.box[0] for p in parts)
    ly0 = min(p.box[1] for p in parts)
    lx1 = max(p.box[3] for p in parts)
    ly1 = max(p.box[4] for p in parts)
    ext = rotate_rect((lx0, ly0, lx1, ly1), k)
    ox, oy = origin[0] - ext[0], origin[1] - ext[1]
    main = COLORS[color]

    def world(rect: tuple[float, ...], z0: float, z1: float) -> tuple[float, ...]:
        r = rotate_rect(rect[:4], k)  # type: ignore[arg-type]
        return tuple(
            round(v, 4) for v in (r[0] + ox, r[1] + oy, origin[2] + z0, r[2] + ox, r[3] + oy, origin[2] + z1)
        )

    wparts = [
        (world((b[0], b[1], b[3], b[4]), b[2], b[5]), role_color(p.role, main, material))
        for p in parts
        for b in [p.box]
    ]
    boxes = np.array([b for b, _ in wparts])
    aabb = tuple(float(v) for v in (*boxes[:, :3].min(0), *boxes[:, 3:].max(0)))
    size = "small" if scale < _SMALL_BELOW else ("large" if scale > _LARGE_ABOVE else "medium")
    attrs = {"color": color, "material": material, "size": size, "shape": shape_of(cat, w, d, h)}
    obj = PlacedObject(obj_id, cat, room, attrs, wparts, aabb, clear, small=small)
    if surface is not None:
        ws = world(surface, surface[4], surface[4])
        obj.surface = (ws[0], ws[1], ws[3], ws[4], ws[2])
    if under is not None:
        wu = world(under, under[4], under[4])
        obj.under = (wu[0], wu[1], wu[3], wu[4], wu[2])
    return obj
