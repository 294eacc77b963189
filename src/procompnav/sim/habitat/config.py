"""Settings of the habitat-sim adapter: camera, agent, actions, success (CoIN-Bench / TextNav)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from procompnav.cfg import check_positive, check_range, positive, ranged, validate
from procompnav.core.embodiment import Embodiment

__all__ = ["HabitatConfig"]


@dataclass(frozen=True)
class HabitatConfig:
    """The habitat-sim agent and task settings.

    Attributes:
        scene_dataset_config: habitat scene dataset config (``"default"`` loads bare GLBs, e.g.
            ProcHouse stages; HM3D: ``.../hm3d_annotated_basis.scene_dataset_config.json``).
        hfov_deg: RGB-D horizontal FOV (paper Sec. 3: 30 deg; the authors' runs inherit 79 deg,
            authors' code §3.11; CoIN's RGB uses 42 deg).
        width, height: sensor resolution (authors' code §3.11: 512 x 512).
        camera_height: sensor height above the floor, m (authors' code §3.11: 1.31).
        agent_height, agent_radius: navmesh agent cylinder, m (authors' code §3.11: 1.41 / 0.17).
        forward_step: ``move_forward`` distance, m (authors' code §3.11: 0.25).
        turn_angle_deg: ``turn_left``/``turn_right`` angle (authors' code §3.11: 30).
        depth_min, depth_max: depth range, m (authors' code §3.11: 0-5); farther returns become 0.
        allow_sliding: slide along walls on collision (authors' code §3.11: True).
        success_distance: STOP within this geodesic distance of a goal view point (paper
            Sec. 5.1 / authors' code §3.12: 1.0 m; CoIN's release: 0.25 m).
        distractor_margin: extra radius for distractor success (authors' code §6.4: 0.1 m).
        target_image_size: side of the user simulator's target image (authors' code §4.2: 1024).
        outlier_hfov_deg, outlier_pitch_deg: substitutes for ``hfov = -1`` camera specs
            (authors' code §4.2: 45 deg and -6 deg).
        recompute_navmesh: rebuild the navmesh for the agent size (always for bare GLBs).
        gpu_device_id: CUDA device for habitat-sim's renderer.
    """

    scene_dataset_config: str = "default"
    hfov_deg: float = ranged(30.0, 1.0, 179.0)  # paper Sec. 3: "restricted 30 deg field of view"
    width: int = ranged(512, 8, 8192)  # authors' code §3.11
    height: int = ranged(512, 8, 8192)  # authors' code §3.11
    camera_height: float = 1.31  # authors' code §3.11
    agent_height: float = 1.41  # authors' code §3.11
    agent_radius: float = 0.17  # authors' code §3.11
    forward_step: float = 0.25  # authors' code §3.11
    turn_angle_deg: float = 30.0  # authors' code §3.11
    depth_min: float = ranged(0.0, 0.0)  # authors' code §3.11
    depth_max: float = 5.0  # authors' code §3.11
    allow_sliding: bool = True  # authors' code §3.11
    success_distance: float = positive(1.0)  # paper Sec. 5.1, authors' code §3.12
    distractor_margin: float = ranged(0.1, 0.0)  # authors' code §6.4
    target_image_size: int = ranged(1024, 8, 8192)  # authors' code §4.2
    outlier_hfov_deg: float = ranged(45.0, 1.0, 179.0)  # authors' code §4.2
    outlier_pitch_deg: float = ranged(-6.0, -90.0, 90.0)  # authors' code §4.2
    recompute_navmesh: bool = False
    gpu_device_id: int = ranged(0, 0)

    def __post_init__(self) -> None:
        validate(self, "")
        for name in ("camera_height", "agent_height", "agent_radius", "forward_step", "turn_angle_deg"):
            check_positive(name, getattr(self, name))
        check_range("depth_max", self.depth_max, self.depth_min, None)

    @cached_property
    def embodiment(self) -> Embodiment:
        """The agent, camera and task of the habitat-sim agent, as one spec (the explorer reads the same one).

        Step limits are not set here: habitat episodes carry their own (``info.max_steps``,
        CoIN 500, TextNav 1000), which the defaults match.
        """
        return Embodiment(
            agent_radius=self.agent_radius,
            agent_height=self.agent_height,
            forward_step=self.forward_step,
            turn_angle=self.turn_angle_deg,
            allow_sliding=self.allow_sliding,
            camera_height=self.camera_height,
            camera_pitch_deg=0.0,  # the adapter's sensor is level
            hfov_deg=self.hfov_deg,
            width=self.width,
            height=self.height,
            depth_min=self.depth_min,
            depth_max=self.depth_max,
            success_distance=self.success_distance,
            distractor_margin=self.distractor_margin,
        )
