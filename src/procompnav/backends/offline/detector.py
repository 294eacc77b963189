"""The embedded world's stand-in for GroundingDINO + SAM: instance masks of the queried category.

:class:`GroundTruthDetector` reads the simulator's per-pixel instance ids and the scene graph and
returns one detection per visible instance of the queried category (synonyms match: "cupboard"
finds cabinets). Speckles (components under ``min_component_px``) are removed, and an instance
counts only if it covers ``min_area_frac`` of the frame and its median depth is within
``max_range_m`` (the authors' depth range is 0-5 m, authors' code §3.11). Seeded noise knobs add
misses, false positives (another object's mask labelled as the target) and partial masks. The
realistic profile adds the errors an open-vocabulary detector makes: misses that grow as the
instance gets smaller in the frame (``small_miss_rate``), and look-alikes detected as the query
(``lookalike_rate``: a "cabinet" detector firing on a dresser,
:func:`~procompnav.backends.offline.confusion.confusable_categories`).
"""

from __future__ import annotations

import numpy as np

from procompnav.backends.offline.confusion import confusable_categories
from procompnav.backends.offline.seeding import stable_rng
from procompnav.backends.offline.vocabulary import Vocabulary, default_vocabulary
from procompnav.backends.protocols import Detection
from procompnav.errors import BackendError
from procompnav.sim.scenegraph import SceneGraph
from procompnav.sim.types import Observation

__all__ = ["LARGE_AREA_FRAC", "GroundTruthDetector", "mask_box"]

#: area (fraction of the frame) from which an instance is as easy to detect as any: detectors miss
#: small objects far more often (COCO's AP_small is well below AP_large for every detector)
LARGE_AREA_FRAC = 0.02


def mask_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of a non-empty (H, W) bool mask, x1/y1 exclusive."""
    y0, x0, y1, x1 = _bounds(mask)
    return x0, y0, x1, y1


def _despeckle(mask: np.ndarray, min_px: int) -> np.ndarray:
    """``mask`` without its connected pieces (8-connected) smaller than ``min_px``."""
    if min_px <= 1 or not mask.any():
        return mask
    from scipy import ndimage

    y0, x0, y1, x1 = _bounds(mask)
    crop = mask[y0:y1, x0:x1]  # label only the mask's bounding box: most of a frame is elsewhere
    labels, n = ndimage.label(crop, structure=np.ones((3, 3), dtype=bool))
    if n == 1:
        return mask if crop.sum() >= min_px else np.zeros_like(mask)
    keep = np.bincount(labels.ravel()) >= min_px
    keep[0] = False
    out = np.zeros_like(mask)
    out[y0:y1, x0:x1] = keep[labels]
    return out


def _id_counts(ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(ids, return_counts=True)`` of non-negative ids: by bincount when they are small.

    Instance ids are small integers, so counting into an array indexed by id (a linear pass) is
    cheaper than np.unique's sort; the nonzero counts, in id order, are the same arrays.
    """
    if ids.size == 0:
        return np.unique(ids, return_counts=True)
    top = int(ids.max())
    if top > 4 * ids.size + 4096:  # sparse large ids: the sort is cheaper
        return np.unique(ids, return_counts=True)
    counts = np.bincount(ids.ravel(), minlength=top + 1)
    vals = np.flatnonzero(counts)
    return vals.astype(ids.dtype), counts[vals]


def _bounds(mask: np.ndarray) -> tuple[int, int, int, int]:
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(cols[0]), int(rows[-1]) + 1, int(cols[-1]) + 1


class GroundTruthDetector:
    """Detections of a category from ground-truth instance ids.

    Args:
        seed: seed of the noise.
        min_area_frac: smallest instance area as a fraction of the frame (0.002 ≈ 130 px at 256²).
        max_range_m: farthest median depth of a detected instance, metres (authors' code §3.11: 5 m).
        min_component_px: connected pieces smaller than this are dropped from a mask.
        miss_rate: probability that a visible instance is not detected.
        false_positive_rate: probability per frame of one extra detection: the mask of another
            object in view, labelled as the queried category.
        partial_rate: probability that a detection's mask keeps only one half of the object.
        lookalike_rate: probability per frame that a visible instance of a look-alike category
            is detected as the queried one.
        small_miss_rate: miss probability at the smallest detectable area, falling linearly to
            ``miss_rate`` at :data:`LARGE_AREA_FRAC` of the frame (0 = size-independent misses).
        vocab: the word lists (category synonyms).
    """

    def __init__(
        self,
        seed: int = 0,
        min_area_frac: float = 0.002,
        max_range_m: float = 5.0,
        min_component_px: int = 4,
        miss_rate: float = 0.0,
        false_positive_rate: float = 0.0,
        partial_rate: float = 0.0,
        lookalike_rate: float = 0.0,
        small_miss_rate: float = 0.0,
        vocab: Vocabulary | None = None,
    ) -> None:
        self.seed = int(seed)
        self.min_area_frac = float(min_area_frac)
        self.max_range_m = float(max_range_m)
        self.min_component_px = int(min_component_px)
        self.miss_rate = float(miss_rate)
        self.false_positive_rate = float(false_positive_rate)
        self.partial_rate = float(partial_rate)
        self.lookalike_rate = float(lookalike_rate)
        self.small_miss_rate = float(small_miss_rate)
        self.vocab = vocab or default_vocabulary()
        self._scene: SceneGraph | None = None
        self._category_of: dict[int, str] = {}

    def set_scene(self, scene: SceneGraph) -> None:
        """Use ``scene`` as the ground truth for the coming episode."""
        self._scene = scene
        self._category_of = {o.id: self.vocab.category(o.category) for o in scene.objects}

    def _instance_mask(
        self, ids: np.ndarray, depth: np.ndarray, oid: int, min_px: float
    ) -> np.ndarray | None:
        mask = _despeckle(ids == oid, self.min_component_px)
        if mask.sum() < min_px:
            return None
        d = depth[mask]
        d = d[d > 0]
        if d.size == 0 or float(np.median(d)) > self.max_range_m:
            return None
        return mask

    def detect(self, observation: Observation, category: str) -> list[Detection]:
        """Return the detections of ``category`` in ``observation``, by ascending instance id.

        Raises:
            BackendError: no scene was set, or the observation has no instance ids.
        """
        if self._scene is None:
            raise BackendError("GroundTruthDetector.set_scene(scene) must be called before detect()")
        ids = observation.instance_ids
        if ids is None:
            raise BackendError(
                "GroundTruthDetector needs observation.instance_ids (ProcHouse gives them); for a simulator "
                "without them set models.detector='zero_shot'"
            )
        ids = np.asarray(ids)
        depth = np.asarray(observation.depth, dtype=np.float32)
        hw = ids.shape[0] * ids.shape[1]
        min_px = max(1.0, self.min_area_frac * hw)
        wanted = self.vocab.category(category)
        # instances only (id > 0): structure and background, often half the frame, are never
        # detected, and leaving them out of the sort halves np.unique's work
        vals, counts = _id_counts(ids[ids > 0])
        present = [v for v, c in zip(vals.tolist(), counts.tolist(), strict=True) if c >= min_px]
        p = observation.pose
        frame_key = (self._scene.scene_id, observation.step, round(p.x, 3), round(p.y, 3), round(p.yaw, 4))
        area = dict(zip(vals.tolist(), counts.tolist(), strict=True))
        lookalikes = set(confusable_categories(wanted, self.vocab)) if self.lookalike_rate > 0 else set()
        out: list[Detection] = []
        for oid in present:
            seen_as = self._category_of.get(oid)
            if seen_as != wanted:
                if seen_as in lookalikes:
                    self._lookalike(out, ids, depth, oid, seen_as, category, min_px, hw, frame_key)
                continue
            rng = stable_rng(self.seed, "detect", *frame_key, oid)
            if rng.random() < self.miss_probability(area[oid] / hw):
                continue
            mask = self._instance_mask(ids, depth, oid, min_px)
            if mask is None:
                continue
            if rng.random() < self.partial_rate:
                mask = _half(mask, rng)
            out.append(self._detection(mask, category, oid, hw))
        if self.false_positive_rate > 0:
            rng = stable_rng(self.seed, "false_positive", *frame_key)
            if rng.random() < self.false_positive_rate:
                others = [o for o in present if self._category_of.get(o, wanted) != wanted]
                for oid in rng.permutation(others).tolist() if others else []:
                    mask = self._instance_mask(ids, depth, int(oid), min_px)
                    if mask is not None:
                        out.append(self._detection(mask, category, int(oid), hw))
                        break
        return out

    def miss_probability(self, area_frac: float) -> float:
        """The probability that an instance covering ``area_frac`` of the frame is missed.

        ``miss_rate`` alone, or with ``small_miss_rate`` set, the linear ramp from
        ``small_miss_rate`` at ``min_area_frac`` down to ``miss_rate`` at :data:`LARGE_AREA_FRAC`.
        """
        if self.small_miss_rate <= self.miss_rate:
            return self.miss_rate
        span = max(LARGE_AREA_FRAC - self.min_area_frac, 1e-9)
        t = min(1.0, max(0.0, (area_frac - self.min_area_frac) / span))
        return self.small_miss_rate + t * (self.miss_rate - self.small_miss_rate)

    def _lookalike(
        self,
        out: list[Detection],
        ids: np.ndarray,
        depth: np.ndarray,
        oid: int,
        category: str | None,
        query: str,
        min_px: float,
        hw: int,
        frame_key: tuple[object, ...],
    ) -> None:
        """Add ``oid`` (a look-alike of the query) as a detection with probability ``lookalike_rate``."""
        rng = stable_rng(self.seed, "lookalike", *frame_key, oid, category)
        if rng.random() >= self.lookalike_rate:
            return
        mask = self._instance_mask(ids, depth, oid, min_px)
        if mask is not None:
            out.append(self._detection(mask, query, oid, hw))

    @staticmethod
    def _detection(mask: np.ndarray, category: str, oid: int, hw: int) -> Detection:
        # a pseudo-confidence growing with the visible area: 0.5 for a sliver, 1.0 from 5 % of the frame
        score = 0.5 + 0.5 * min(1.0, float(mask.sum()) / (0.05 * hw))
        return Detection(mask_box(mask), mask, score, category, oid)


def _half(mask: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Keep one side (left/right/top/bottom, at the mask's centre) of ``mask``."""
    rows, cols = np.nonzero(mask)
    axis = int(rng.integers(2))
    coord = cols if axis == 0 else rows
    cut = int(np.median(coord))
    keep_low = bool(rng.integers(2))
    grid = np.arange(mask.shape[1 - axis])
    side = grid <= cut if keep_low else grid > cut
    half = mask & (side[None, :] if axis == 0 else side[:, None])
    return half if half.any() else mask
