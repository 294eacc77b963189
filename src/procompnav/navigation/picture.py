"""A picture of the agent's own map (free, obstacles, unexplored, frontiers, path, agent) for episode records."""

from __future__ import annotations

import numpy as np

from procompnav.navigation.maps import GridMap

__all__ = ["draw_map"]

UNEXPLORED = (128, 128, 128)
FREE = (255, 255, 255)
NEAR_OBSTACLE = (200, 200, 200)
OBSTACLE = (0, 0, 0)
FRONTIER = (40, 90, 255)
PATH = (0, 170, 0)
TARGET = (220, 0, 220)
AGENT = (230, 0, 0)


def draw_map(
    gmap: GridMap,
    frontier_cells: tuple[np.ndarray, tuple[int, int]] | None = None,
    path: np.ndarray | None = None,
    target: np.ndarray | None = None,
    agent_xy: tuple[float, float] | None = None,
) -> tuple[np.ndarray, tuple[float, float], float]:
    """Draw the touched part of ``gmap``.

    Args:
        gmap: the agent's map.
        frontier_cells: (mask, (r0, c0)): a boolean frontier mask of a crop and the crop's corner.
        path: (N, 2) world points of the current path.
        target: (2,) world point of the current goal.
        agent_xy: the agent's world position.

    Returns:
        (H, W, 3) uint8 image, world (x0, y0) of pixel (0, 0), metres per pixel. Row index grows
        with y (``np.flipud`` shows y up).
    """
    m = gmap
    r0, r1, c0, c1 = m.crop(4)
    img = np.full((r1 - r0, c1 - c0, 3), UNEXPLORED, dtype=np.uint8)
    explored = m.explored[r0:r1, c0:c1]
    img[explored] = FREE
    img[m.inflated[r0:r1, c0:c1] & explored] = NEAR_OBSTACLE
    img[m.obstacle[r0:r1, c0:c1]] = OBSTACLE
    if frontier_cells is not None:
        mask, (fr0, fc0) = frontier_cells
        rr, cc = np.nonzero(mask)
        rr, cc = rr + fr0 - r0, cc + fc0 - c0
        ok = (rr >= 0) & (rr < img.shape[0]) & (cc >= 0) & (cc < img.shape[1])
        img[rr[ok], cc[ok]] = FRONTIER

    def paint(xy: np.ndarray, colour: tuple[int, int, int], rad: int) -> None:
        cell = m.world_to_cell(np.asarray(xy)) - np.array([r0, c0])
        img[max(cell[0] - rad, 0) : cell[0] + rad + 1, max(cell[1] - rad, 0) : cell[1] + rad + 1] = colour

    if path is not None:
        for p in path:
            paint(p, PATH, 0)
    if target is not None:
        paint(target, TARGET, 2)
    if agent_xy is not None:
        paint(np.asarray(agent_xy, dtype=np.float64), AGENT, 2)
    return img, (m.origin[0] + c0 * m.resolution, m.origin[1] + r0 * m.resolution), m.resolution
