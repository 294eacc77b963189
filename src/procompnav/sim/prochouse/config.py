"""Configuration of the embedded ProcHouse world: house generation and the simulator."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["HouseConfig", "ProcHouseConfig"]


@dataclass(frozen=True)
class HouseConfig:
    """Procedural house generation. Owner: sim/prochouse."""


@dataclass(frozen=True)
class ProcHouseConfig:
    """The ProcHouse simulator: camera, agent, actions, success. Owner: sim/prochouse."""

    house: HouseConfig = HouseConfig()
