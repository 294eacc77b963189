"""Tiny fakes of the model seams for pool tests: colour-histogram embedder, step-listing captioner."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from procompnav.backends.protocols import Detection, View
from procompnav.sim.types import Observation


class HistogramEmbedder:
    """ImageEmbedder: normalised 4x4x4 colour histogram; counts calls and images."""

    def __init__(self) -> None:
        self.calls = 0
        self.images = 0

    def embed(self, images: Sequence[np.ndarray]) -> np.ndarray:
        self.calls += 1
        self.images += len(images)
        out = []
        for im in images:
            q = (np.asarray(im, np.int64) // 64).reshape(-1, 3)
            h = np.bincount(q[:, 0] * 16 + q[:, 1] * 4 + q[:, 2], minlength=64).astype(np.float32)
            out.append(h / max(np.linalg.norm(h), 1e-9))
        return np.stack(out)


class StepCaptioner:
    """Captioner: 'cabinet seen at steps 1, 4, 9'; records each call's views."""

    def __init__(self) -> None:
        self.calls: list[list[int]] = []

    def describe(self, collage: np.ndarray, views: Sequence[View], category: str) -> str:
        assert collage.ndim == 3 and collage.dtype == np.uint8
        steps = [v.step for v in views]
        self.calls.append(steps)
        return f"{category} seen at steps {', '.join(map(str, steps))}"


class HashTextEmbedder:
    """TextEmbedder: deterministic 8-d vector per text; counts texts."""

    def __init__(self) -> None:
        self.texts: list[str] = []

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        self.texts.extend(texts)
        out = []
        for t in texts:
            rng = np.random.default_rng(sum(ord(c) * (i + 1) for i, c in enumerate(t)))
            v = rng.normal(size=8).astype(np.float32)
            out.append(v / np.linalg.norm(v))
        return np.stack(out)


def gt_detections(
    obs: Observation, ids: Sequence[int], label: str = "cabinet", min_pixels: int = 20
) -> list[Detection]:
    """One detection per visible instance in ``ids`` (all its pixels), the ground-truth detector's way."""
    out = []
    assert obs.instance_ids is not None
    for iid in ids:
        mask = obs.instance_ids == iid
        n = int(mask.sum())
        if n < min_pixels:
            continue
        rows = np.flatnonzero(mask.any(1))
        cols = np.flatnonzero(mask.any(0))
        box = (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)
        out.append(Detection(box, mask, 1.0, label, int(iid)))
    return out
