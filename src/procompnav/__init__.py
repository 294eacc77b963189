"""ProCompNav: proactive instance navigation with comparative judgment for ambiguous user queries.

The names below are imported lazily, so ``import procompnav.core`` stays light (stdlib + numpy).

Example:
    >>> import procompnav
    >>> procompnav.load_config("tau_0.7").rcj.tau
    0.7
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# public name -> "module:attribute"
_EXPORTS = {
    "Config": "procompnav.config:Config",
    "load_config": "procompnav.config:load_config",
    "available_presets": "procompnav.config:available_presets",
    "load_dataset": "procompnav.sim.datasets:load_dataset",
    "build_models": "procompnav.agents.models:build_models",
    "run_episode": "procompnav.agents.episode:run_episode",
    "evaluate": "procompnav.eval.runner:evaluate",
    "RecursiveComparativeJudgment": "procompnav.core.rcj:RecursiveComparativeJudgment",
    "core_set": "procompnav.core.similarity:core_set",
    "entailment_score": "procompnav.core.entailment:entailment_score",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    target = _EXPORTS.get(name)
    if target is None:
        raise AttributeError(f"module 'procompnav' has no attribute {name!r}")
    module, attr = target.split(":")
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
