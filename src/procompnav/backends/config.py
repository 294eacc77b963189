"""Configuration: Which model back-end fills each seam, and their settings."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ModelsConfig"]


@dataclass(frozen=True)
class ModelsConfig:
    """Which model back-end fills each seam, and their settings. Owner: the backends package. Add validated fields with comments citing the paper."""
