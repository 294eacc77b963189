"""Configuration: Pool construction (paper Sec. 4.2, App. B)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PoolConfig"]


@dataclass(frozen=True)
class PoolConfig:
    """Pool construction (paper Sec. 4.2, App. B). Owner: the perception package. Add validated fields with comments citing the paper."""
