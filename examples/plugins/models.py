"""A new model for one seam: an entailment (NLI) model that looks for the hypothesis' last word.

Run it with ``procompnav eval ... --set models.entailment=examples.plugins.models:KeywordNLI``.
A model plug-in is a class with its seam's Protocol method (here
:class:`procompnav.core.protocols.EntailmentModel`'s ``logits``), built in the worker with
``Class.from_models_config(models_cfg, seed)`` when it has that classmethod, else ``Class()``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from procompnav.backends.config import ModelsConfig


class KeywordNLI:
    """Entailment when the premise contains the hypothesis' last word, else neutral."""

    def __init__(self, margin: float = 3.0) -> None:
        self.margin = margin

    @classmethod
    def from_models_config(cls, cfg: ModelsConfig, seed: int) -> KeywordNLI:
        return cls(margin=cfg.offline.entailment_margin)

    def logits(self, premises: Sequence[str], hypotheses: Sequence[str]) -> np.ndarray:
        """(B, 3) logits, columns (entailment, neutral, contradiction)."""
        rows = []
        for premise, hypothesis in zip(premises, hypotheses, strict=True):
            words = hypothesis.lower().rstrip(".").split()
            hit = bool(words) and words[-1] in premise.lower()
            rows.append([self.margin, 0.0, 0.0] if hit else [0.0, self.margin, 0.0])
        return np.asarray(rows, dtype=np.float64).reshape(-1, 3)
