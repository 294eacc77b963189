"""Agents: ProCompNav and the paper's baselines on one perception and navigation machinery.

``AGENTS`` maps the names of ``agent.name`` to their classes; :func:`make_agent` builds one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from procompnav.agents.config import AGENT_NAMES, AgentConfig
from procompnav.errors import ConfigError

if TYPE_CHECKING:
    from procompnav.agents.base import Agent

__all__ = ["AGENTS", "AgentConfig", "make_agent"]


def _registry() -> dict[str, type[Agent]]:
    from procompnav.agents.aiuta import AiutaAgent
    from procompnav.agents.first_detection import FirstDetectionAgent
    from procompnav.agents.pooled import PooledMatchingAgent
    from procompnav.agents.procompnav import ProCompNavAgent

    return {
        ProCompNavAgent.name: ProCompNavAgent,
        AiutaAgent.name: AiutaAgent,
        PooledMatchingAgent.name: PooledMatchingAgent,
        FirstDetectionAgent.name: FirstDetectionAgent,
    }


def __getattr__(name: str) -> Any:
    # AGENTS is built on first use so that ``import procompnav.agents`` (e.g. for AgentConfig from
    # procompnav.config) does not import the perception and navigation layers
    if name == "AGENTS":
        agents = _registry()
        assert tuple(agents) == AGENT_NAMES, (tuple(agents), AGENT_NAMES)
        globals()["AGENTS"] = agents
        return agents
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_agent(name: str, cfg: Any) -> Agent:
    """Build the agent called ``name`` (one of ``AGENTS``) for the run configuration ``cfg``.

    Raises:
        ConfigError: an unknown name; the message lists the known ones.
    """
    agents = __getattr__("AGENTS")
    if name not in agents:
        raise ConfigError(f"unknown agent {name!r}; choose one of {sorted(agents)}")
    return agents[name](cfg)
