"""Configuration: Evaluation runs: workers, output, resume."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["EvalConfig"]


@dataclass(frozen=True)
class EvalConfig:
    """Evaluation runs: workers, output, resume. Owner: the eval package. Add validated fields with comments citing the paper."""
