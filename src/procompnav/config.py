"""The whole run configuration: one frozen object composed of each package's section.

Load it with :func:`load_config` from a preset name (``paper``, ``tau_0.7``, ...) or a YAML file,
then apply ``--set section.field=value`` overrides. It is saved with every evaluation run.

A run's config holds the settings of what the run uses only. A section that comes in variants is
chosen by name and brings its own fields: ``rcj.policy`` (``paper`` | ``belief``),
``agent.trigger`` (``paper`` | ``early``), ``pool.verification`` (``paper`` | ``verified``) and
each model seam, ``models.<seam>`` (its implementation: ``models.entailment: nli`` holds the NLI
model's ``model``, ``batch_size``, ...; a plug-in ``"package.module:Class"`` holds its name).
Setting a field of a variant that is not chosen fails and names it. ``sim.habitat`` is ``null``
until one of its fields is set; the eval runner gives a run the block exactly when habitat-sim
plays it (``ProcHouseConfig.for_simulator``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from procompnav.agents.config import AgentConfig
from procompnav.backends.config import ModelsConfig
from procompnav.cfg import from_dict, load_yaml, merge, override, to_dict
from procompnav.core.config import RCJConfig
from procompnav.errors import ConfigError
from procompnav.eval.config import EvalConfig
from procompnav.navigation.config import ExplorationConfig
from procompnav.perception.config import PoolConfig
from procompnav.sim.prochouse.config import ProcHouseConfig
from procompnav.users.config import UserConfig

__all__ = ["Config", "available_presets", "load_config", "preset_summary"]


@dataclass(frozen=True)
class Config:
    """Everything one run needs; each section is owned and validated by its package.

    ``procompnav config show`` prints it; docs/configuration.md lists every field, and every
    variant's fields under ``path: name`` (``models.entailment: nli``).
    """

    seed: int = 0  # master seed; every stochastic component derives its own Generator from it
    agent: AgentConfig = field(default_factory=AgentConfig)
    rcj: RCJConfig = field(default_factory=RCJConfig)
    pool: PoolConfig = field(default_factory=PoolConfig)
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    sim: ProcHouseConfig = field(default_factory=ProcHouseConfig)
    models: ModelsConfig = field(default_factory=ModelsConfig)
    user: UserConfig = field(default_factory=UserConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain data, e.g. for ``summary.json``."""
        return to_dict(self)


def _preset_dir() -> Path:
    return Path(str(resources.files("procompnav") / "presets"))


def available_presets() -> list[str]:
    """Names of the shipped presets (the paper's defaults and each ablation)."""
    return sorted(p.stem for p in _preset_dir().glob("*.yaml"))


def preset_summary(name: str) -> str:
    """The first sentence of a shipped preset's leading comment (what it sets and where the paper says so)."""
    lines = []
    for line in (_preset_dir() / f"{name}.yaml").read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    text = " ".join(lines)
    # a sentence ends at ". " unless the dot closes an abbreviation (App. G, Sec. 5.1, Fig. 4)
    end = re.search(r"(?<!\bApp)(?<!\bSec)(?<!\bFig)(?<!\be\.g)(?<!\bi\.e)\.\s", text)
    return text if end is None else text[: end.start() + 1]


def load_config(preset: str | Path | None = None, overrides: list[str] | None = None) -> Config:
    """Build a :class:`Config` from a preset name or YAML path, then apply dotted overrides.

    Args:
        preset: ``None`` (paper defaults), a shipped preset name, or a path to a YAML file;
            ``"a+b"`` merges presets left to right (``"tau_0.7+realistic"``: later ones win).
        overrides: ``["rcj.tau=0.7", "agent.n_min=6"]``.

    Raises:
        ConfigError: unknown preset, unknown field or invalid value.
    """
    data: dict[str, Any] = {}
    if preset is not None:
        parts = [str(preset)] if Path(str(preset)).exists() else str(preset).split("+")
        for part in parts:
            path = Path(part)
            if path.suffix not in (".yaml", ".yml"):
                # A bare name ("paper", "tau_0.7") is a shipped preset; anything else is a file path.
                path = _preset_dir() / f"{part}.yaml"
                if not path.exists():
                    raise ConfigError(f"unknown preset {part!r}; available: {available_presets()}")
            data = merge(data, load_yaml(path, Config), Config)
    cfg = from_dict(Config, data)
    if overrides:
        cfg = override(cfg, overrides)
    return cfg
