"""The ProcHouse object catalog: categories, their box parts, palettes, materials and room types."""

from __future__ import annotations

from dataclasses import dataclass

from procompnav.sim.prochouse.parts import BUILDERS, Built, Part

__all__ = [
    "COLORS",
    "SYNONYMS",
    "FURNITURE",
    "MATERIALS",
    "ROOM_TYPES",
    "SMALL",
    "Category",
    "Part",
    "build_parts",
    "material_color",
    "shape_of",
]

#: Named colour palette (sRGB 0..255), far apart so an image embedder or captioner tells them apart.
COLORS: dict[str, tuple[int, int, int]] = {
    "red": (200, 40, 40),
    "orange": (235, 130, 30),
    "yellow": (235, 205, 40),
    "green": (60, 160, 60),
    "dark green": (30, 90, 45),
    "teal": (30, 150, 150),
    "light blue": (120, 180, 230),
    "blue": (40, 80, 200),
    "navy": (25, 35, 95),
    "purple": (125, 60, 170),
    "pink": (235, 130, 180),
    "brown": (120, 75, 40),
    "beige": (215, 195, 150),
    "white": (240, 240, 236),
    "gray": (128, 128, 128),
    "black": (30, 30, 30),
}

#: Materials and the colour of the parts they make (legs, frames, tops); ``None`` = the main colour darkened.
MATERIALS: dict[str, tuple[int, int, int] | None] = {
    "wood": (150, 105, 60),
    "metal": (165, 168, 175),
    "plastic": None,
    "fabric": None,
    "leather": (70, 45, 30),
    "glass": (175, 205, 215),
    "ceramic": (235, 235, 228),
    "marble": (222, 222, 215),
    "wicker": (190, 150, 90),
    "stone": (110, 110, 105),
}

_FIXED: dict[str, tuple[int, int, int]] = {
    "white_part": (238, 238, 232),
    "dark": (25, 25, 28),
    "foliage": (50, 130, 45),
    "mirror": (190, 215, 225),
}

#: Room types (docs/prochouse.md "Houses").
ROOM_TYPES: tuple[str, ...] = (
    "living room",
    "kitchen",
    "bedroom",
    "bathroom",
    "office",
    "dining room",
    "hallway",
)


@dataclass(frozen=True)
class Category:
    """A catalog entry.

    Attributes:
        name: category name as the agent is told it.
        dims: nominal (width, depth, height) in metres.
        builder: name of the part builder.
        placement: ``"wall"``, ``"center"``, ``"mounted"`` (on a wall at ``mount_z``), ``"table_side"``
            (chairs) for furniture; ``"top"``/``"under"``/``"floor"`` choices for small objects.
        rooms: room types it appears in (furniture) or categories it sits on (small objects).
        colors: allowed colour names.
        materials: allowed material names.
        mount_z: bottom height of wall-mounted objects (m).
        jitter: relative random spread of each dimension.
    """

    name: str
    dims: tuple[float, float, float]
    builder: str
    placement: tuple[str, ...]
    rooms: tuple[str, ...]
    colors: tuple[str, ...]
    materials: tuple[str, ...]
    mount_z: float = 0.0
    jitter: float = 0.12


_WOODY = ("wood", "metal", "plastic")
_SOFT = ("fabric", "leather")
_ALL_C = tuple(COLORS)
_WARM = ("brown", "beige", "white", "black", "gray", "red", "navy", "dark green")
_BRIGHT = (
    "red",
    "orange",
    "yellow",
    "green",
    "teal",
    "light blue",
    "blue",
    "purple",
    "pink",
    "white",
    "black",
)
LR, KI, BE, BA, OF, DI, HA = ROOM_TYPES

# fmt: off
FURNITURE: dict[str, Category] = {c.name: c for c in [
    Category("cabinet", (0.8, 0.45, 0.9), "cabinet", ("wall",), (KI, BA, LR, OF, DI, HA, BE), _WARM, _WOODY),
    Category("bed", (1.5, 2.0, 0.95), "bed", ("wall",), (BE,), _WARM, ("wood", "metal", "fabric")),
    Category("chair", (0.45, 0.45, 0.9), "chair", ("table_side", "wall"), (DI, KI, OF, LR, BE), _ALL_C, ("wood", "metal", "plastic", "fabric")),
    Category("sofa", (2.0, 0.9, 0.85), "sofa", ("wall",), (LR, OF), _ALL_C, _SOFT),
    Category("table", (1.4, 0.85, 0.75), "table", ("center",), (DI, KI, LR), _WARM, ("wood", "metal", "glass", "marble")),
    Category("dresser", (1.1, 0.5, 0.85), "cabinet", ("wall",), (BE, DI, HA), _WARM, ("wood", "plastic")),
    Category("nightstand", (0.45, 0.4, 0.55), "cabinet", ("wall",), (BE,), _WARM, ("wood", "plastic")),
    Category("desk", (1.2, 0.6, 0.75), "desk", ("wall",), (OF, BE), _WARM, ("wood", "metal", "glass")),
    Category("shelf", (0.9, 0.35, 1.8), "shelf", ("wall",), (LR, OF, BE, KI, BA, HA), _WARM, ("wood", "metal")),
    Category("toilet", (0.4, 0.65, 0.75), "toilet", ("wall",), (BA,), ("white", "beige", "black", "gray"), ("ceramic",)),
    Category("sink", (0.6, 0.5, 0.85), "sink", ("wall",), (BA, KI), ("white", "gray", "black", "beige"), ("ceramic", "metal", "stone")),
    Category("bathtub", (1.6, 0.75, 0.55), "bathtub", ("wall",), (BA,), ("white", "beige", "light blue"), ("ceramic", "stone")),
    Category("tv", (1.1, 0.06, 0.65), "panel_screen", ("mounted",), (LR, BE, OF), ("black", "gray", "white"), ("plastic", "metal"), mount_z=1.0),
    Category("plant", (0.45, 0.45, 1.1), "plant", ("wall",), (LR, OF, HA, DI, BE, KI), _BRIGHT, ("ceramic", "plastic", "wicker", "stone")),
    Category("picture", (0.7, 0.03, 0.5), "panel_picture", ("mounted",), (LR, BE, OF, DI, HA, KI), _ALL_C, _WOODY, mount_z=1.35),
    Category("lamp", (0.35, 0.35, 1.6), "lamp", ("wall",), (LR, BE, OF, HA), _BRIGHT, ("metal", "wood", "plastic")),
    Category("armchair", (0.85, 0.85, 0.85), "sofa", ("wall",), (LR, BE, OF), _ALL_C, _SOFT),
    Category("stool", (0.4, 0.4, 0.65), "stool", ("wall",), (KI, BA, HA), _ALL_C, _WOODY),
    Category("counter", (1.6, 0.6, 0.9), "counter", ("wall",), (KI,), _WARM, ("marble", "stone", "wood")),
    Category("wardrobe", (1.2, 0.6, 2.0), "wardrobe", ("wall",), (BE, HA), _WARM, ("wood", "plastic")),
    Category("bench", (1.2, 0.4, 0.45), "bench", ("wall",), (HA, DI, BE), _WARM, ("wood", "metal", "stone")),
    Category("refrigerator", (0.7, 0.7, 1.8), "wardrobe", ("wall",), (KI,), ("white", "gray", "black", "red", "light blue"), ("metal", "plastic")),
    Category("stove", (0.6, 0.6, 0.9), "stove", ("wall",), (KI,), ("white", "gray", "black"), ("metal",)),
    Category("coffee table", (1.0, 0.6, 0.42), "table", ("center",), (LR,), _WARM, ("wood", "glass", "metal", "marble")),
    Category("tv stand", (1.4, 0.45, 0.5), "cabinet", ("wall",), (LR,), _WARM, ("wood", "metal")),
    Category("mirror", (0.6, 0.03, 0.9), "panel_mirror", ("mounted",), (BA, BE, HA), _WARM, _WOODY, mount_z=1.0),
    Category("ottoman", (0.6, 0.6, 0.42), "block", ("center",), (LR, BE), _ALL_C, _SOFT),
    Category("washing machine", (0.6, 0.6, 0.85), "cabinet", ("wall",), (BA, KI), ("white", "gray"), ("metal", "plastic")),
]}
# fmt: on

_TOPS = (
    "table",
    "desk",
    "counter",
    "dresser",
    "nightstand",
    "cabinet",
    "shelf",
    "coffee table",
    "tv stand",
    "bench",
)
# fmt: off
SMALL: dict[str, Category] = {c.name: c for c in [
    Category("box", (0.3, 0.25, 0.2), "block", ("top", "under", "floor"), _TOPS + ("bed",), _ALL_C, ("plastic", "wood", "fabric")),
    Category("vase", (0.14, 0.14, 0.3), "vase", ("top",), ("table", "dresser", "shelf", "coffee table", "nightstand", "tv stand", "cabinet"), _BRIGHT, ("ceramic", "glass")),
    Category("book", (0.16, 0.24, 0.04), "block", ("top",), ("shelf", "desk", "nightstand", "coffee table", "table", "bed"), _ALL_C, ("plastic",), jitter=0.2),
    Category("bowl", (0.22, 0.22, 0.08), "bowl", ("top",), ("table", "counter", "coffee table", "dresser"), _BRIGHT, ("ceramic", "glass", "wood")),
    Category("clock", (0.22, 0.08, 0.22), "block_face", ("top",), ("shelf", "nightstand", "dresser", "desk", "tv stand", "cabinet"), _ALL_C, _WOODY),
    Category("towel", (0.35, 0.25, 0.08), "block", ("top",), ("counter", "cabinet", "bench", "washing machine", "bed"), _BRIGHT, ("fabric",)),
    Category("laptop", (0.34, 0.24, 0.22), "laptop", ("top",), ("desk", "table", "coffee table", "bed"), ("black", "gray", "white"), ("metal", "plastic")),
    Category("bottle", (0.08, 0.08, 0.28), "bottle", ("top",), ("counter", "table", "shelf", "cabinet", "desk"), _BRIGHT, ("glass", "plastic")),
    Category("basket", (0.4, 0.3, 0.25), "bowl", ("floor", "top", "under"), ("shelf", "bench", "table", "cabinet", "desk"), _WARM, ("wicker", "plastic", "fabric")),
    Category("pillow", (0.45, 0.3, 0.14), "block", ("top",), ("bed", "sofa", "armchair", "bench"), _ALL_C, _SOFT),
    Category("cup", (0.09, 0.09, 0.11), "block", ("top",), ("table", "desk", "counter", "coffee table", "nightstand"), _BRIGHT, ("ceramic", "glass", "plastic")),
    Category("candle", (0.08, 0.08, 0.18), "candle", ("top",), ("table", "dresser", "coffee table", "shelf", "nightstand"), _BRIGHT, ("plastic",)),
    Category("jar", (0.12, 0.12, 0.18), "jar", ("top",), ("counter", "shelf", "table", "cabinet"), _BRIGHT, ("glass", "ceramic")),
    Category("speaker", (0.18, 0.18, 0.32), "block_face", ("top", "floor"), ("tv stand", "shelf", "desk", "cabinet"), ("black", "gray", "white", "brown"), ("wood", "plastic")),
    Category("toy", (0.22, 0.18, 0.2), "toy", ("floor", "top"), ("bed", "bench", "shelf", "coffee table"), _BRIGHT, ("plastic", "fabric", "wood")),
    Category("shoe", (0.12, 0.3, 0.1), "block", ("floor", "under"), ("bench", "bed", "table", "desk"), _WARM, ("leather", "fabric")),
    Category("bag", (0.38, 0.18, 0.3), "bag", ("floor", "top"), ("bench", "bed", "sofa"), _ALL_C, ("leather", "fabric")),
    Category("plate", (0.25, 0.25, 0.025), "block", ("top",), ("table", "counter", "coffee table"), _BRIGHT, ("ceramic", "glass")),
]}
# fmt: on


def material_color(material: str, main: tuple[int, int, int]) -> tuple[int, int, int]:
    """Colour of the parts made of ``material`` for an object whose main colour is ``main``."""
    fixed = MATERIALS.get(material)
    if fixed is not None:
        return fixed
    return tuple(int(round(c * 0.65)) for c in main)  # type: ignore[return-value]


def shape_of(category: Category, w: float, d: float, h: float) -> str:
    """The shape word a person would use, read off the proportions (uniform scaling keeps it)."""
    if category.placement[0] == "mounted":
        return "square" if 0.8 <= w / h <= 1.25 else ("wide" if w > h else "tall")
    if h > 1.6 * max(w, d):
        return "tall"
    ratio = max(w, d) / min(w, d)
    if ratio < 1.2:
        return "square" if h < 1.2 * max(w, d) else "cubic"
    return "long" if ratio > 2.4 else "rectangular"


def build_parts(category: Category, w: float, d: float, h: float) -> Built:
    """The parts, support surface (for small objects on top) and under space of one object.

    Args:
        category: the catalog entry.
        w: width (m), along local x.
        d: depth (m), along local y; y = 0 is the back (against the wall), y = d the front.
        h: height (m).

    Returns:
        ``(parts, surface, under)``; ``surface``/``under`` are ``(x0, y0, x1, y1, z)`` or ``None``.
    """
    return BUILDERS[category.builder](w, d, h)


def role_color(role: str, main: tuple[int, int, int], material: str) -> tuple[int, int, int]:
    """The sRGB colour of a part with ``role`` of an object of colour ``main`` and ``material``."""
    if role == "main":
        return main
    if role == "second":
        return material_color(material, main)
    if role == "metal":
        return MATERIALS["metal"]  # type: ignore[return-value]
    return _FIXED[role]


#: The query word of each category on the val_seen_synonyms split (CoIN-Bench uses synonyms of
#: seen categories); the offline models read it so a synonym query finds the generator's name.
SYNONYMS: dict[str, str] = {
    "bed": "bedstead",
    "book": "volume",
    "box": "carton",
    "cabinet": "cupboard",
    "chair": "seat",
    "counter": "countertop",
    "desk": "writing table",
    "lamp": "floor light",
    "nightstand": "bedside table",
    "picture": "painting",
    "pillow": "cushion",
    "plant": "houseplant",
    "shelf": "bookcase",
    "sink": "basin",
    "sofa": "couch",
    "table": "dining table",
    "toilet": "lavatory",
    "towel": "hand towel",
    "tv": "television",
    "vase": "flower vase",
    "bag": "handbag",
}
