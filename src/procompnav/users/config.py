"""Configuration: The user (simulator) that answers the agent's questions."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["UserConfig"]


@dataclass(frozen=True)
class UserConfig:
    """The user (simulator) that answers the agent's questions. Owner: the users package. Add validated fields with comments citing the paper."""
