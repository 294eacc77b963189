"""One candidate of the pool: its point cloud P_i, views V_i and cached description (paper Sec. 4.2)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from procompnav.backends.protocols import View
from procompnav.perception.association import CloudIndex
from procompnav.perception.views import ViewInfo

__all__ = ["PoolCandidate"]


@dataclass(eq=False)
class PoolCandidate:
    """One accumulated instance: point cloud P_i, views V_i, cached description/embeddings.

    Attributes:
        id: 1, 2, ... in creation order.
        cloud: the accumulated point cloud P_i with its cached KD-tree, as the assignment rule
            uses it; the pool replaces its points as detections merge in.
        views: stored views, chronological, at most ``PoolConfig.max_views`` (downscaled copies).
        first_seen_step: step of the first detection.
        detections: detections assigned so far.
        description: d_i; ``None`` until built and again whenever the views change.
        text_embedding: embedding of ``description``.
        image_embedding: normalised mean of the selected views' image embeddings.
        collage: (H, W, 3) uint8 multi-view collage I_i.
        selected_views: indices into ``views`` the collage was made of.
        view_info: per stored view: mask area, detection centroid, cached embedding.
        instance_counts: ground-truth instance id -> detections (ground-truth detectors only; for
            evaluation of the pool, never for decisions).
        last_seen_step: step of the latest detection.
    """

    id: int
    cloud: CloudIndex = field(repr=False)
    views: list[View]
    first_seen_step: int
    detections: int = 0
    description: str | None = None
    text_embedding: np.ndarray | None = None
    image_embedding: np.ndarray | None = None
    collage: np.ndarray | None = None
    selected_views: list[int] = field(default_factory=list)
    view_info: list[ViewInfo] = field(default_factory=list)
    instance_counts: dict[int, int] = field(default_factory=dict)
    last_seen_step: int = 0
    # (selection key, collage, description, text embedding) of the last caption, reused when the
    # same views are selected again
    _caption_cache: tuple[tuple[object, ...], np.ndarray, str, np.ndarray] | None = field(
        default=None, repr=False
    )

    @property
    def points(self) -> np.ndarray:
        """(M, 3) float32 world points (voxel-down-sampled, at most ``max_points``), read-only.

        A read-only view of ``cloud.points``: the candidate holds no copy of its own, so the
        points the agent approaches are always the ones the assignment rule compares against.
        """
        view = self.cloud.points.view()
        view.flags.writeable = False
        return view

    @property
    def centroid(self) -> np.ndarray:
        """(3,) float64 mean of ``points`` (m); zeros when there are none."""
        return self.cloud.centroid.copy()

    @property
    def instance_id(self) -> int:
        """Most frequent ground-truth id of its detections (ties: lowest id); 0 if unknown."""
        if not self.instance_counts:
            return 0
        return min(self.instance_counts.items(), key=lambda kv: (-kv[1], kv[0]))[0]

    def _views_changed(self) -> None:
        self.description = None
        self.text_embedding = None
        self.image_embedding = None
        self.collage = None
        self.selected_views = []
