"""Pool construction: detections to 3-D candidates with views, collages and descriptions (paper Sec. 4.2)."""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["CandidatePool", "PoolCandidate", "PoolConfig"]

# lazy, so that importing the configuration (procompnav.config) does not import scipy and Pillow
_WHERE = {"CandidatePool": "pool", "PoolCandidate": "pool", "PoolConfig": "config"}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f"procompnav.perception.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'procompnav.perception' has no attribute {name!r}")
