"""Configuration: The agent: which strategy, and when its stages switch (paper Sec. 5.1)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["AgentConfig"]


@dataclass(frozen=True)
class AgentConfig:
    """The agent: which strategy, and when its stages switch (paper Sec. 5.1). Owner: the agents package. Add validated fields with comments citing the paper."""
