"""Box part builders: how each object shape is made of axis-aligned boxes in its local frame."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["BUILDERS", "Built", "Part", "Surface"]


@dataclass(frozen=True)
class Part:
    """One box of an object in its local frame (x along the width, y from back (0) to front, z up)."""

    box: tuple[float, float, float, float, float, float]
    role: str  # "main" (the object's colour), "second" (its material), or a fixed-colour name


# ---- part builders: (w, d, h) -> parts, support surface, under space ---------------------------
Surface = tuple[float, float, float, float, float]  # x0, y0, x1, y1, z in the local frame
Built = tuple[list[Part], Surface | None, Surface | None]
Builder = Callable[[float, float, float], Built]


def _b(x0: float, y0: float, z0: float, x1: float, y1: float, z1: float, role: str = "main") -> Part:
    return Part((x0, y0, z0, x1, y1, z1), role)


def _legs(w: float, d: float, z1: float, t: float, role: str) -> list[Part]:
    return [_b(x, y, 0.0, x + t, y + t, z1, role) for x in (0.0, w - t) for y in (0.0, d - t)]


def _block(w: float, d: float, h: float) -> Built:
    return [_b(0, 0, 0, w, d, h)], (0, 0, w, d, h), None


def _cabinet(w: float, d: float, h: float) -> Built:
    # body plus a front door panel in the material colour; the front is y = d
    return (
        [_b(0, 0, 0, w, d, h), _b(0.04, d, 0.05, w - 0.04, d + 0.015, h - 0.05, "second")],
        (0, 0, w, d, h),
        None,
    )


def _wardrobe(w: float, d: float, h: float) -> Built:
    m = w / 2.0
    return (
        [
            _b(0, 0, 0, w, d, h),
            _b(0.03, d, 0.05, m - 0.01, d + 0.015, h - 0.05, "second"),
            _b(m + 0.01, d, 0.05, w - 0.03, d + 0.015, h - 0.05, "second"),
        ],
        None,
        None,
    )


def _table(w: float, d: float, h: float) -> Built:
    t = 0.04
    return (
        [_b(0, 0, h - t, w, d, h, "main")] + _legs(w, d, h - t, 0.05, "second"),
        (0, 0, w, d, h),
        (0.05, 0.05, w - 0.05, d - 0.05, h - t),
    )


def _desk(w: float, d: float, h: float) -> Built:
    t = 0.04
    return (
        [
            _b(0, 0, h - t, w, d, h),
            _b(0, 0, 0, 0.04, d, h - t, "second"),
            _b(w - 0.04, 0, 0, w, d, h - t, "second"),
        ],
        (0, 0, w, d, h),
        (0.04, 0.0, w - 0.04, d, h - t),
    )


def _chair(w: float, d: float, h: float) -> Built:
    s = 0.45 * h / 0.9
    return (
        [_b(0, 0, s - 0.05, w, d, s), _b(0, 0, s, w, 0.05, h)] + _legs(w, d, s - 0.05, 0.04, "second"),
        (0, 0.05, w, d, s),
        None,
    )


def _stool(w: float, d: float, h: float) -> Built:
    return [_b(0, 0, h - 0.05, w, d, h)] + _legs(w, d, h - 0.05, 0.04, "second"), (0, 0, w, d, h), None


def _bench(w: float, d: float, h: float) -> Built:
    return (
        [
            _b(0, 0, h - 0.06, w, d, h),
            _b(0.03, 0, 0, 0.08, d, h - 0.06, "second"),
            _b(w - 0.08, 0, 0, w - 0.03, d, h - 0.06, "second"),
        ],
        (0, 0, w, d, h),
        (0.08, 0.0, w - 0.08, d, h - 0.06),
    )


def _bed(w: float, d: float, h: float) -> Built:
    return (
        [
            _b(0, 0, 0, w, d, 0.3, "second"),
            _b(0.03, 0.06, 0.3, w - 0.03, d - 0.03, 0.5, "white_part"),
            _b(0, 0, 0, w, 0.06, h, "main"),
            _b(0.05, d - 0.7, 0.5, w - 0.05, d - 0.05, 0.54, "main"),
        ],
        (0.05, 0.1, w - 0.05, d - 0.8, 0.5),
        None,
    )


def _sofa(w: float, d: float, h: float) -> Built:
    a = 0.18 * min(1.0, w / 1.2)
    return (
        [
            _b(0, 0, 0, w, d, 0.42),
            _b(0, 0, 0.42, w, 0.2, h),
            _b(0, 0.2, 0.42, a, d, 0.62),
            _b(w - a, 0.2, 0.42, w, d, 0.62),
            _b(a, 0.2, 0.0, w - a, d, 0.05, "second"),
        ],
        (a, 0.2, w - a, d, 0.42),
        None,
    )


def _shelf(w: float, d: float, h: float) -> Built:
    t = 0.03
    parts = [_b(0, 0, 0, t, d, h), _b(w - t, 0, 0, w, d, h), _b(t, 0, 0, w - t, 0.02, h, "second")]
    parts += [_b(t, 0.02, z, w - t, d, z + t) for z in (0.0, h * 0.33, h * 0.66, h - t)]
    return parts, (0, 0, w, d, h), None


def _toilet(w: float, d: float, h: float) -> Built:
    return (
        [
            _b(0.05, 0.2, 0, w - 0.05, d, 0.4),
            _b(0, 0, 0, w, 0.2, h),
            _b(0.03, 0.2, 0.4, w - 0.03, d, 0.43, "white_part"),
        ],
        None,
        None,
    )


def _sink(w: float, d: float, h: float) -> Built:
    return (
        [
            _b(0, 0, 0, w, d, h - 0.12, "second"),
            _b(0, 0, h - 0.12, w, d, h, "main"),
            _b(w / 2 - 0.02, 0.02, h, w / 2 + 0.02, 0.1, h + 0.2, "metal"),
        ],
        None,
        None,
    )


def _bathtub(w: float, d: float, h: float) -> Built:
    t = 0.07
    return (
        [
            _b(0, 0, 0, w, d, 0.12),
            _b(0, 0, 0.12, t, d, h),
            _b(w - t, 0, 0.12, w, d, h),
            _b(t, 0, 0.12, w - t, t, h),
            _b(t, d - t, 0.12, w - t, d, h),
        ],
        None,
        None,
    )


def _counter(w: float, d: float, h: float) -> Built:
    return (
        [_b(0, 0, 0, w, d - 0.02, h - 0.04, "main"), _b(0, 0, h - 0.04, w, d, h, "second")],
        (0, 0, w, d, h),
        None,
    )


def _stove(w: float, d: float, h: float) -> Built:
    return (
        [
            _b(0, 0, 0, w, d, h - 0.02),
            _b(0.03, 0.03, h - 0.02, w - 0.03, d - 0.03, h, "dark"),
            _b(0.05, d, 0.1, w - 0.05, d + 0.015, h * 0.6, "dark"),
        ],
        None,
        None,
    )


def _panel(w: float, d: float, h: float, inner: str) -> Built:
    m = min(w, h) * 0.08
    return (
        [
            _b(0, 0, 0, w, d, h, "second" if inner == "main" else "main"),
            _b(m, d, m, w - m, d + 0.008, h - m, inner),
        ],
        None,
        None,
    )


def _plant(w: float, d: float, h: float) -> Built:
    p = 0.35 * h
    return (
        [_b(w * 0.15, d * 0.15, 0, w * 0.85, d * 0.85, p, "main"), _b(0, 0, p, w, d, h, "foliage")],
        None,
        None,
    )


def _lamp(w: float, d: float, h: float) -> Built:
    c = w / 2
    return (
        [
            _b(c - 0.12, c - 0.12, 0, c + 0.12, c + 0.12, 0.03, "second"),
            _b(c - 0.02, c - 0.02, 0.03, c + 0.02, c + 0.02, h - 0.3, "second"),
            _b(0, 0, h - 0.3, w, d, h, "main"),
        ],
        None,
        None,
    )


def _stacked(split: float, lo: tuple[float, float], hi: tuple[float, float], top_role: str) -> Builder:
    """A builder of a body (floor to ``split`` x height) with a smaller top part (neck, wick, handle).

    ``lo``/``hi`` are the top part's (x, y) extent as fractions of the width and depth.
    """

    def build(w: float, d: float, h: float) -> Built:
        body = _b(0, 0, 0, w, d, split * h)
        top = _b(w * lo[0], d * lo[1], split * h, w * hi[0], d * hi[1], h, top_role)
        return [body, top], None, None

    return build


def _bowl(w: float, d: float, h: float) -> Built:
    t = min(w, d) * 0.1
    return (
        [
            _b(0, 0, 0, w, d, t),
            _b(0, 0, t, t, d, h),
            _b(w - t, 0, t, w, d, h),
            _b(t, 0, t, w - t, t, h),
            _b(t, d - t, t, w - t, d, h),
        ],
        None,
        None,
    )


def _laptop(w: float, d: float, h: float) -> Built:
    return (
        [
            _b(0, 0, 0, w, d, 0.02),
            _b(0, 0, 0.02, w, 0.015, h, "main"),
            _b(0.02, 0.015, 0.04, w - 0.02, 0.02, h - 0.02, "dark"),
        ],
        None,
        None,
    )


def _block_face(w: float, d: float, h: float) -> Built:
    m = min(w, h) * 0.15
    return [_b(0, 0, 0, w, d, h), _b(m, d, m, w - m, d + 0.005, h - m, "white_part")], None, None


BUILDERS: dict[str, Builder] = {
    "block": _block,
    "cabinet": _cabinet,
    "wardrobe": _wardrobe,
    "table": _table,
    "desk": _desk,
    "chair": _chair,
    "stool": _stool,
    "bench": _bench,
    "bed": _bed,
    "sofa": _sofa,
    "shelf": _shelf,
    "toilet": _toilet,
    "sink": _sink,
    "bathtub": _bathtub,
    "counter": _counter,
    "stove": _stove,
    "plant": _plant,
    "lamp": _lamp,
    "vase": _stacked(0.65, (0.3, 0.3), (0.7, 0.7), "main"),
    "bottle": _stacked(0.7, (0.32, 0.32), (0.68, 0.68), "second"),
    "jar": _stacked(0.82, (0.05, 0.05), (0.95, 0.95), "second"),
    "bowl": _bowl,
    "laptop": _laptop,
    "candle": _stacked(0.85, (0.4, 0.4), (0.6, 0.6), "dark"),
    "block_face": _block_face,
    "toy": _stacked(0.6, (0.25, 0.25), (0.75, 0.75), "second"),
    "bag": _stacked(0.75, (0.3, 0.4), (0.7, 0.6), "second"),
    "panel_screen": lambda w, d, h: _panel(w, d, h, "dark"),
    "panel_picture": lambda w, d, h: _panel(w, d, h, "main"),
    "panel_mirror": lambda w, d, h: _panel(w, d, h, "mirror"),
}
