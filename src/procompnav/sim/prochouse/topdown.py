"""Top-down RGB maps of a house with a world <-> pixel transform (north up)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from procompnav.sim.prochouse.house import House

__all__ = ["TopDownMap", "topdown_map"]

_WALL = np.array([60, 60, 66], dtype=np.uint8)
_OUTSIDE = np.array([255, 255, 255], dtype=np.uint8)


@dataclass(frozen=True, eq=False)
class TopDownMap:
    """An RGB top-down image of a house.

    Attributes:
        image: (H, W, 3) uint8; row 0 is the north edge (largest y).
        meters_per_pixel: pixel size (m).
        x0: world x of the left image edge (m).
        y1: world y of the top image edge (m).
    """

    image: np.ndarray
    meters_per_pixel: float
    x0: float
    y1: float

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """World points (M, 2) -> pixel coordinates (M, 2) as (column, row) floats."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.stack(
            [(xy[:, 0] - self.x0) / self.meters_per_pixel, (self.y1 - xy[:, 1]) / self.meters_per_pixel],
            axis=1,
        )

    def pixel_to_world(self, px: np.ndarray) -> np.ndarray:
        """Pixel coordinates (M, 2) (column, row) -> world points (M, 2)."""
        px = np.asarray(px, dtype=np.float64).reshape(-1, 2)
        return np.stack(
            [self.x0 + px[:, 0] * self.meters_per_pixel, self.y1 - px[:, 1] * self.meters_per_pixel], axis=1
        )


def topdown_map(house: House, pixels_per_meter: float = 40.0, margin: float = 0.3) -> TopDownMap:
    """Rasterise floors (room colours), furniture and small objects (their colours), walls (dark).

    Boxes are painted in order of their top height, so what is seen from above ends up on top.
    """
    mpp = 1.0 / pixels_per_meter
    x0, y1 = -margin, house.depth + margin
    w = int(np.ceil((house.width + 2 * margin) / mpp))
    h = int(np.ceil((house.depth + 2 * margin) / mpp))
    img = np.empty((h, w, 3), dtype=np.uint8)
    img[:] = _OUTSIDE
    b = house.boxes
    ceiling = (house.box_ids == 0) & (b[:, 2] >= house.wall_height - 1e-6)
    order = np.argsort(b[:, 5], kind="stable")
    for i in order:
        bx0, by0, bz0, bx1, by1, bz1 = b[i]
        if ceiling[i] or (house.box_ids[i] == 0 and bz0 > 0.5):  # ceiling and door lintels
            continue
        c0, c1 = int(np.floor((bx0 - x0) / mpp)), int(np.ceil((bx1 - x0) / mpp))
        r0, r1 = int(np.floor((y1 - by1) / mpp)), int(np.ceil((y1 - by0) / mpp))
        c0, r0 = max(c0, 0), max(r0, 0)
        if c1 <= c0 or r1 <= r0:
            continue
        structure = house.box_ids[i] == 0
        if structure and bz1 > 0.5:
            color = _WALL
        elif structure:
            color = (0.55 * house.box_colors[i] + 0.45 * 255).astype(np.uint8)  # floors: pale
        else:
            color = house.box_colors[i]
        img[r0:r1, c0:c1] = color
    return TopDownMap(img, mpp, x0, y1)
