"""Box meshes and flat Lambert shading shared by the rasteriser, the ray caster and the glTF writer."""

from __future__ import annotations

import numpy as np

__all__ = ["AMBIENT", "LIGHT_DIR", "box_mesh", "shade"]

#: Flat Lambert lighting: ambient term and one directional light (world frame, towards the light).
AMBIENT = 0.5
LIGHT_DIR = np.array([0.4, 0.25, 0.88]) / np.linalg.norm([0.4, 0.25, 0.88])

# the 6 faces of a unit box: outward normal and 4 corners (counter-clockwise seen from outside)
_FACES = [
    ((1, 0, 0), [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]),
    ((-1, 0, 0), [(0, 1, 0), (0, 0, 0), (0, 0, 1), (0, 1, 1)]),
    ((0, 1, 0), [(1, 1, 0), (0, 1, 0), (0, 1, 1), (1, 1, 1)]),
    ((0, -1, 0), [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)]),
    ((0, 0, 1), [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]),
    ((0, 0, -1), [(0, 1, 0), (1, 1, 0), (1, 0, 0), (0, 0, 0)]),
]
_UNIT_CORNERS = np.array([c for _, cs in _FACES for c in cs], dtype=np.float64)  # (24, 3)
_UNIT_NORMALS = np.repeat(np.array([n for n, _ in _FACES], dtype=np.float64), 4, axis=0)  # (24, 3)
_QUAD = np.array([0, 1, 2, 0, 2, 3], dtype=np.uint32)
_UNIT_INDICES = (np.arange(6, dtype=np.uint32)[:, None] * 4 + _QUAD[None, :]).reshape(-1)  # (36,)


def shade(colors: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Flat Lambert shading: ``color * (AMBIENT + (1 - AMBIENT) * max(0, n . l))``.

    Args:
        colors: (..., 3) uint8 base colours.
        normals: (..., 3) unit normals (world frame).

    Returns:
        (..., 3) uint8 shaded colours (rounded to nearest).
    """
    k = AMBIENT + (1.0 - AMBIENT) * np.clip(normals @ LIGHT_DIR, 0.0, None)
    return np.clip(np.rint(colors.astype(np.float64) * k[..., None]), 0, 255).astype(np.uint8)


def box_mesh(boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangle mesh of axis-aligned boxes: 24 vertices (flat normals) and 12 triangles per box.

    Args:
        boxes: (N, 6) ``[xmin, ymin, zmin, xmax, ymax, zmax]``.

    Returns:
        ``positions`` (24N, 3) float64, ``normals`` (24N, 3) float64, ``indices`` (36N,) uint32;
        triangles wind counter-clockwise seen from outside.
    """
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 6)
    lo, hi = boxes[:, None, :3], boxes[:, None, 3:]
    pos = (lo + _UNIT_CORNERS[None] * (hi - lo)).reshape(-1, 3)
    nrm = np.broadcast_to(_UNIT_NORMALS, (len(boxes), 24, 3)).reshape(-1, 3).copy()
    idx = (_UNIT_INDICES[None, :] + 24 * np.arange(len(boxes), dtype=np.uint32)[:, None]).reshape(-1)
    return pos, nrm, idx
