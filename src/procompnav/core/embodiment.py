"""The embodiment: the agent's body, its camera and the task's rules, shared by simulator and navigation.

One frozen :class:`Embodiment` is built from the simulator's config section
(``ProcHouseConfig.embodiment``, ``HabitatConfig.embodiment``); the simulator moves, renders and
judges with it, and the explorer reads its agent radius, step and turn angle from the same object
(``simulator.embodiment``), so the two cannot disagree. The defaults are ProcHouse's.
"""

from __future__ import annotations

from dataclasses import dataclass

from procompnav.cfg import positive, ranged, validate
from procompnav.errors import ConfigError

__all__ = ["Embodiment"]


@dataclass(frozen=True)
class Embodiment:
    """Agent body, actions, camera and task rules (metres, degrees, steps).

    Attributes:
        agent_radius: body radius for collisions and map inflation (habitat objectnav / VLFM:
            0.18 m; CoIN's navmesh agent, authors' code §3.11: 0.17 m).
        agent_height: body height for collisions (authors' code §3.11: 1.41 m).
        forward_step: ``move_forward`` distance (habitat default, authors' code §3.11: 0.25 m).
        turn_angle: ``turn_left`` / ``turn_right`` angle (CoIN, authors' code §3.11: 30°).
        allow_sliding: slide along obstacles instead of stopping (authors' code §3.11: on).
        camera_height: camera height above the floor (CoIN's sensor, authors' code §3.11: 1.31 m).
        camera_pitch_deg: camera pitch, negative looks down (0: level, as the paper's runs).
        hfov_deg: horizontal field of view (paper §3: a restricted 30° FOV).
        width: image width in pixels.
        height: image height in pixels.
        depth_min: depth returns closer than this read 0 (habitat's sensor: 0 m).
        depth_max: depth returns farther than this read 0 (CoIN depth sensor: 5 m).
        success_distance: STOP within this geodesic distance of a goal view point succeeds
            (paper §5.1: 1 m; CoIN's released evaluation 0.25 m).
        distractor_margin: a distractor counts within ``success_distance`` plus this
            (CoIN, authors' code §6.4: 0.1 m).
        max_steps: step limit of CoIN episodes (paper §5.1: 500).
        textnav_max_steps: step limit of TextNav episodes (paper §5.1: 1000).
    """

    agent_radius: float = ranged(0.18, 0.01, 1.0)
    agent_height: float = positive(1.41)
    forward_step: float = positive(0.25)
    turn_angle: float = ranged(30.0, 1.0, 180.0)
    allow_sliding: bool = True
    camera_height: float = positive(1.31)
    camera_pitch_deg: float = ranged(0.0, -90.0, 90.0)
    hfov_deg: float = ranged(30.0, 1.0, 179.0)
    width: int = ranged(256, 8, 8192)
    height: int = ranged(256, 8, 8192)
    depth_min: float = ranged(0.0, 0.0, None)
    depth_max: float = positive(5.0)
    success_distance: float = positive(1.0)
    distractor_margin: float = ranged(0.1, 0.0, None)
    max_steps: int = ranged(500, 1, None)
    textnav_max_steps: int = ranged(1000, 1, None)

    def __post_init__(self) -> None:
        validate(self, "embodiment")
        if self.depth_max <= self.depth_min:
            raise ConfigError(
                f"embodiment.depth_max={self.depth_max!r} must exceed embodiment.depth_min={self.depth_min!r}"
            )

    @property
    def distractor_distance(self) -> float:
        """Distance (m) within which a STOP counts as distractor success: ``success_distance + distractor_margin``."""
        return self.success_distance + self.distractor_margin
