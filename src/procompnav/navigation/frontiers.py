"""Frontiers: boundaries between explored navigable space and unexplored space, one waypoint each."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

__all__ = ["FrontierCache", "Frontiers", "extract_frontiers"]

_CROSS = ndimage.generate_binary_structure(2, 1)
_SQUARE = ndimage.generate_binary_structure(2, 2)


@dataclass(frozen=True)
class Frontiers:
    """Frontiers of one map crop, in crop cell coordinates.

    Attributes:
        waypoints: (K, 2) int (row, col) of each frontier's waypoint cell: the frontier cell closest
            to the frontier's mean cell position.
        sizes: (K,) int, number of cells of each frontier.
        labels: (h, w) int32, frontier id + 1 per cell (0 = not a frontier cell).
        unexplored: (h, w) bool, unexplored after absorbing small pockets (for information gain).
    """

    waypoints: np.ndarray
    sizes: np.ndarray
    labels: np.ndarray
    unexplored: np.ndarray

    def __len__(self) -> int:
        return int(self.waypoints.shape[0])


def extract_frontiers(
    explored: np.ndarray,
    navigable: np.ndarray,
    min_area_cells: float,
    min_length_cells: float,
) -> Frontiers:
    """Find frontiers on a (cropped) grid.

    A frontier cell is explored, navigable and 4-adjacent to an unexplored navigable cell (unknown
    space within the agent radius of an obstacle is no goal, as in VLFM). Unexplored pockets smaller than ``min_area_cells`` that do not touch the crop border
    are absorbed first (authors' code §3.3: 0.5 m² threshold), so gaps between rays or under furniture
    do not make frontiers. Frontier cells are grouped by 8-connectivity; groups with fewer than
    ``min_length_cells`` cells are dropped.

    Args:
        explored: (h, w) bool, cells revealed by the fog of war.
        navigable: (h, w) bool, cells not within the agent radius of an obstacle (same crop).
        min_area_cells: pocket area threshold in cells.
        min_length_cells: minimum frontier size in cells.

    Returns:
        The frontiers, waypoints in crop (row, col) cells.
    """
    unexplored = ~explored
    # intp labels: bincount and the gathers below take them without a converting copy
    pockets, n = ndimage.label(unexplored, structure=_CROSS, output=np.intp)
    if n:
        sizes = np.bincount(pockets.ravel(), minlength=n + 1)
        small = sizes < min_area_cells
        small[0] = False
        if small.any():  # most frames have no small pocket: skip the border scan and the gather
            border = np.unique(np.concatenate([pockets[0], pockets[-1], pockets[:, 0], pockets[:, -1]]))
            small[border] = False
            if small.any():
                unexplored &= ~small[pockets]
    open_unknown = unexplored & navigable
    # 4-neighbour dilation by shifted ORs (outside the crop counts as empty, as in binary_dilation)
    near_unknown = open_unknown.copy()
    near_unknown[1:] |= open_unknown[:-1]
    near_unknown[:-1] |= open_unknown[1:]
    near_unknown[:, 1:] |= open_unknown[:, :-1]
    near_unknown[:, :-1] |= open_unknown[:, 1:]
    cells = near_unknown & ~unexplored & navigable
    labels, k = ndimage.label(cells, structure=_SQUARE, output=np.intp)
    if k == 0:
        empty = np.zeros((0, 2), dtype=np.int64)
        return Frontiers(empty, np.zeros(0, dtype=np.int64), labels.astype(np.int32), unexplored)
    # the labelled cells, in the same row-major order (2-D np.nonzero is ~7x slower than this)
    rr, cc = np.divmod(np.flatnonzero(cells), cells.shape[1])
    lab = labels[rr, cc]
    counts = np.bincount(lab, minlength=k + 1)
    mean_r = np.bincount(lab, weights=rr, minlength=k + 1) / np.maximum(counts, 1)
    mean_c = np.bincount(lab, weights=cc, minlength=k + 1) / np.maximum(counts, 1)
    dist2 = (rr - mean_r[lab]) ** 2 + (cc - mean_c[lab]) ** 2
    # Per label, the cell with the smallest distance to the label mean.
    order = np.lexsort((dist2, lab))
    first = np.ones(order.size, dtype=bool)
    first[1:] = lab[order][1:] != lab[order][:-1]
    best = order[first]
    keep_labels = lab[best]
    keep = counts[keep_labels] >= max(min_length_cells, 1)
    best, keep_labels = best[keep], keep_labels[keep]
    remap = np.zeros(k + 1, dtype=np.int32)
    remap[keep_labels] = np.arange(1, keep_labels.size + 1, dtype=np.int32)
    waypoints = np.stack([rr[best], cc[best]], axis=1).astype(np.int64)
    return Frontiers(waypoints, counts[keep_labels].astype(np.int64), remap[labels], unexplored)


class FrontierCache:
    """:func:`extract_frontiers` that returns its last result again when its inputs did not change.

    About a third of an episode's frames (turns in place over known space, blocked moves) leave
    the explored and navigable crops as they were; comparing two crops costs a small fraction of
    extracting their frontiers. The result is the same object as before (treat it as read-only).
    """

    def __init__(self) -> None:
        self._key: tuple[object, ...] | None = None
        self._explored = np.zeros((0, 0), dtype=bool)
        self._navigable = np.zeros((0, 0), dtype=bool)
        self._result: Frontiers | None = None

    def __call__(
        self, explored: np.ndarray, navigable: np.ndarray, min_area_cells: float, min_length_cells: float
    ) -> Frontiers:
        """:func:`extract_frontiers` of the arguments, reused when they equal the last call's."""
        key = (explored.shape, float(min_area_cells), float(min_length_cells))
        if (
            self._result is not None
            and key == self._key
            and np.array_equal(explored, self._explored)
            and np.array_equal(navigable, self._navigable)
        ):
            return self._result
        self._result = extract_frontiers(explored, navigable, min_area_cells, min_length_cells)
        self._key, self._explored, self._navigable = key, explored.copy(), navigable.copy()
        return self._result
