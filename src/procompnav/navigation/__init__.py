"""Exploration and navigation from RGB-D + pose: maps, frontiers, value map, planner, the paper's heuristics (App. E)."""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["ExplorationConfig", "ExplorationTrace", "Explorer"]

# Lazy, so that importing the configuration (procompnav.config) does not import scipy.
_WHERE = {"ExplorationConfig": "config", "ExplorationTrace": "explorer", "Explorer": "explorer"}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f"procompnav.navigation.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'procompnav.navigation' has no attribute {name!r}")
