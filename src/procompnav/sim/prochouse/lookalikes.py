"""Object attributes: a category's first instance is drawn fresh, later ones are look-alikes of it."""

from __future__ import annotations

import numpy as np

from procompnav.sim.prochouse.catalog import Category

__all__ = ["SCALES", "LookalikeSampler", "RawAttributes"]

#: Size classes, a uniform scale of the category's nominal dims: small / medium / large.
SCALES: tuple[float, ...] = (0.8, 1.0, 1.25)
_SCALE_P = (0.25, 0.5, 0.25)  # P(small, medium, large) of a freshly drawn instance
_N_VARY_P = (0.3, 0.5, 0.2)  # P(a look-alike changes 0, 1, 2 of colour / size / material)

#: (colour name, material name, scale, base (w, d, h) in metres) before scaling.
RawAttributes = tuple[str, str, float, tuple[float, float, float]]


class LookalikeSampler:
    """Draws each placed object's colour, material, size and base dims from one seeded stream.

    The first instance of a category is its prototype; with probability ``lookalike_strength``
    a later instance copies it and changes 0-2 intrinsic attributes (docs/prochouse.md "Houses": look-alikes that
    share most attributes), otherwise it is drawn independently.
    """

    def __init__(self, rng: np.random.Generator, lookalike_strength: float) -> None:
        self.rng = rng
        self.lookalike_strength = lookalike_strength
        self.protos: dict[str, RawAttributes] = {}

    def _fresh(self, cat: Category) -> RawAttributes:
        rng = self.rng
        dims = tuple(float(v * (1 + cat.jitter * rng.uniform(-1, 1))) for v in cat.dims)
        scale = float(rng.choice(SCALES, p=_SCALE_P))
        return str(rng.choice(cat.colors)), str(rng.choice(cat.materials)), scale, dims  # type: ignore[return-value]

    def draw(self, cat: Category) -> RawAttributes:
        """Colour, material, scale and base dims; later instances are look-alikes of the first."""
        rng = self.rng
        proto = self.protos.get(cat.name)
        if proto is None:
            self.protos[cat.name] = proto = self._fresh(cat)
            return proto
        if rng.random() >= self.lookalike_strength:
            return self._fresh(cat)
        color, material, scale, dims = proto
        # a look-alike differs in 0-2 intrinsic attributes; its nearby objects and room differ anyway
        n_vary = int(rng.choice(3, p=_N_VARY_P))
        for axis in rng.permutation(["color", "size", "material"])[:n_vary]:
            if axis == "color" and len(cat.colors) > 1:
                color = str(rng.choice([c for c in cat.colors if c != color]))
            elif axis == "size":
                scale = float(rng.choice([s for s in SCALES if s != scale]))
            elif axis == "material" and len(cat.materials) > 1:
                material = str(rng.choice([m for m in cat.materials if m != material]))
        return color, material, scale, dims
