"""Agents: ProCompNav and the paper's baselines on one perception and navigation machinery.

``AGENTS`` maps the built-in names of ``agent.name`` to their classes; :func:`make_agent` builds
one by name or ``"package.module:Class"`` through the plug-in table :data:`procompnav.plugins.AGENTS`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from procompnav import plugins
from procompnav.agents.config import AGENT_NAMES, AgentConfig

if TYPE_CHECKING:
    from procompnav.agents.base import Agent
    from procompnav.config import Config

__all__ = ["AGENTS", "AgentConfig", "make_agent"]


def __getattr__(name: str) -> Any:
    # AGENTS (name -> class of the built-in agents) is built on first use so that
    # ``import procompnav.agents`` (e.g. for AgentConfig) does not import perception and navigation
    if name == "AGENTS":
        agents = {n: plugins.load("agent", n) for n in AGENT_NAMES}
        globals()["AGENTS"] = agents
        return agents
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_agent(name: str, cfg: Config) -> Agent:
    """Build the agent ``name`` (a name of ``procompnav.plugins.AGENTS`` or ``"package.module:Class"``).

    The class is imported here, in the process that runs the episode, and built as ``Class(cfg)``.

    Raises:
        UnknownPlugin: an unknown name; the message lists the known ones.
        PluginImportError: a ``"module:Class"`` that does not import.
    """
    return plugins.load("agent", name)(cfg)  # type: ignore[no-any-return]
