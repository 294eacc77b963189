"""Configuration: Exploration and navigation (paper App. E; VLFM)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ExplorationConfig"]


@dataclass(frozen=True)
class ExplorationConfig:
    """Exploration and navigation (paper App. E; VLFM). Owner: the navigation package. Add validated fields with comments citing the paper."""
