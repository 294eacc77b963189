"""Configuration of the embedded ProcHouse world: house generation and the simulator."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

from procompnav.cfg import check_range, one_of, positive, ranged, validate
from procompnav.core.embodiment import Embodiment
from procompnav.errors import ConfigError
from procompnav.sim.habitat.config import HabitatConfig  # plain dataclass: no habitat_sim import

__all__ = ["HouseConfig", "ProcHouseConfig"]

#: Renderers ProcHouse can use: moderngl on headless EGL (main) or the numpy ray caster (fallback).
RENDERERS: tuple[str, ...] = ("moderngl", "raycast")
#: ``sim.backend``: what plays a dataset's episodes. ``dataset``: the dataset's own simulator
#: (ProcHouse for ``prochouse:``, habitat-sim for ``coin:``/``textnav:``); ``habitat``: habitat-sim,
#: for any dataset (docs/habitat.md); ``prochouse``: the embedded simulator (ProcHouse datasets only).
BACKENDS: tuple[str, ...] = ("dataset", "prochouse", "habitat")


@dataclass(frozen=True)
class HouseConfig:
    """Procedural house generation. Owner: sim/prochouse.

    Attributes:
        min_rooms: fewest rooms (docs/prochouse.md "Houses": 4–10 rooms).
        max_rooms: most rooms.
        min_area_m2: smallest house floor area in m² (docs/prochouse.md: 60–250 m²).
        max_area_m2: largest house floor area in m².
        min_room_side: shortest room side in metres (a room narrower than this holds no furniture).
        wall_height: wall height in metres (docs/prochouse.md: 2.5 m).
        wall_thickness: wall thickness in metres.
        door_width: doorway width in metres (a common interior door leaf is 0.8–0.9 m).
        door_height: doorway height in metres; a lintel closes the wall above.
        extra_door_prob: probability of a doorway between adjacent rooms beyond a spanning tree
            (more loops, fewer dead ends).
        lookalike_strength: probability that a further instance of a category copies the first
            one's attributes and differs in one or two of them; 0 draws every instance independently.
        multi_instance_categories: how many furniture categories per house get several instances.
        min_instances: fewest instances of such a category (CoIN condition: at least 2).
        max_instances: most instances of such a category.
        multi_instance_small_categories: how many small-object categories get several instances.
        small_object_density: mean number of small objects per supporting furniture surface.
        furniture_coverage: the largest fraction of a room's floor that furniture may cover
            (keeps rooms walkable).
    """

    min_rooms: int = ranged(4, 2, 20)
    max_rooms: int = 10
    min_area_m2: float = ranged(60.0, 10.0, 1000.0)
    max_area_m2: float = 250.0
    min_room_side: float = ranged(2.2, 1.5, 10.0)
    wall_height: float = ranged(2.5, 2.0, 5.0)
    wall_thickness: float = ranged(0.1, 0.02, 0.5)
    door_width: float = ranged(0.9, 0.6, 2.0)
    door_height: float = 2.05
    extra_door_prob: float = ranged(0.35, 0.0, 1.0)
    lookalike_strength: float = ranged(0.8, 0.0, 1.0)
    multi_instance_categories: int = ranged(4, 0, 12)
    min_instances: int = ranged(2, 1, 10)
    max_instances: int = 6
    multi_instance_small_categories: int = ranged(2, 0, 8)
    small_object_density: float = ranged(1.2, 0.0, 5.0)
    furniture_coverage: float = ranged(0.4, 0.05, 0.8)

    def __post_init__(self) -> None:
        validate(self, "sim.house")
        check_range("sim.house.max_rooms", self.max_rooms, self.min_rooms, 20)
        check_range("sim.house.max_area_m2", self.max_area_m2, self.min_area_m2, 1000.0)
        check_range("sim.house.door_height", self.door_height, 1.5, self.wall_height)
        check_range("sim.house.max_instances", self.max_instances, self.min_instances, 12)
        if self.min_room_side * self.min_room_side * self.min_rooms > self.max_area_m2:
            raise ConfigError(
                f"sim.house: {self.min_rooms} rooms of side >= {self.min_room_side} m do not fit in "
                f"max_area_m2={self.max_area_m2}; lower min_rooms/min_room_side or raise max_area_m2"
            )


@dataclass(frozen=True)
class ProcHouseConfig:
    """The ProcHouse simulator: camera, agent, actions, success. Owner: sim/prochouse.

    The agent, camera and task fields below are gathered into one :class:`Embodiment`
    (:attr:`embodiment`), which the simulator and the explorer both read.

    Attributes:
        house: procedural house generation.
        width: image width in pixels (256 keeps CPU runs fast; 640x480 is habitat's objectnav size).
        height: image height in pixels.
        hfov_deg: horizontal field of view (paper §3: a restricted 30° FOV).
        camera_height: camera height above the floor in metres (authors' code §3.11: CoIN's sensor
            height 1.31 m).
        camera_pitch_deg: camera pitch in degrees, negative looks down; 0 = level, as the paper and
            the authors' runs (docs/results/navigation.md: a downward pitch sees low furniture).
        agent_height: agent body height in metres for collisions (authors' code §3.11: 1.41 m).
        agent_radius: agent radius in metres (habitat objectnav / VLFM: 0.18 m; CoIN: 0.17 m).
        forward_step: ``move_forward`` distance in metres (habitat default 0.25 m).
        turn_angle: ``turn_left``/``turn_right`` angle in degrees (CoIN, authors' code §3.11: 30°).
        allow_sliding: slide along obstacles instead of stopping (CoIN, authors' code §3.11: sliding on).
        success_distance: STOP within this geodesic distance (m) of a goal view point succeeds
            (paper §5.1: 1 m; CoIN's released evaluation uses 0.25 m).
        distractor_margin: distractor success radius is ``success_distance`` plus this (m)
            (CoIN distractor_success: +0.1 m because wall objects are unreachable).
        view_point_radius: goal view points lie within this distance (m) of the object's
            footprint and see it.
        max_steps: step limit of CoIN episodes (paper §5.1: 500, following CoIN-Bench).
        textnav_max_steps: step limit of TextNav episodes (paper §5.1: 1000).
        depth_max: depth sensor range in metres; farther returns read 0 (CoIN depth sensor: 5 m).
        renderer: ``"moderngl"`` (headless EGL) or ``"raycast"`` (numpy, no system packages).
        nav_grid_resolution: cell size of the navigable grid in metres.
        min_start_distance: episodes start at least this geodesic distance (m) from the goal.
        episodes_per_house: episodes drawn from one generated house when building a split.
        target_image_hfov_deg: field of view of the target image camera (CoIN target views).
        lp_num_threads: llvmpipe render threads; 0 leaves Mesa's default (renderer-study: set 1 when
            several simulator processes share the cores).
        habitat: the habitat-sim adapter's settings, used instead of the fields above when the
            dataset is a habitat one (``coin:``/``textnav:``; paper Sec. 5.1 configuration). A
            ProcHouse dataset played by habitat-sim keeps the agent of the fields above and takes
            only ``gpu_device_id``, ``scene_dataset_config`` and the target-image fields from here.
            ``None`` (the default) = habitat-sim's defaults (:class:`HabitatConfig`); a run's config
            holds the block exactly when habitat-sim plays it (:meth:`for_simulator`).
        backend: what plays the episodes: ``dataset`` (the dataset's own simulator), ``habitat``
            (habitat-sim, also for ProcHouse datasets: docs/habitat.md) or ``prochouse``.
    """

    house: HouseConfig = field(default_factory=HouseConfig)
    width: int = ranged(256, 8, 4096)
    height: int = ranged(256, 8, 4096)
    hfov_deg: float = ranged(30.0, 5.0, 170.0)
    camera_height: float = 1.31
    camera_pitch_deg: float = ranged(0.0, -60.0, 30.0)
    agent_height: float = 1.41
    agent_radius: float = ranged(0.18, 0.05, 0.5)
    forward_step: float = positive(0.25)
    turn_angle: float = ranged(30.0, 1.0, 180.0)
    allow_sliding: bool = True
    success_distance: float = positive(1.0)
    distractor_margin: float = ranged(0.1, 0.0, 5.0)
    view_point_radius: float = positive(1.0)
    max_steps: int = ranged(500, 1, 100_000)
    textnav_max_steps: int = ranged(1000, 1, 100_000)
    depth_max: float = positive(5.0)
    renderer: str = one_of("moderngl", RENDERERS)
    nav_grid_resolution: float = ranged(0.05, 0.01, 0.25)
    min_start_distance: float = ranged(2.0, 0.0, 100.0)
    episodes_per_house: int = ranged(5, 1, 1000)
    target_image_hfov_deg: float = ranged(60.0, 5.0, 170.0)
    lp_num_threads: int = ranged(0, 0, 256)
    habitat: HabitatConfig | None = None
    backend: str = one_of("dataset", BACKENDS)

    def __post_init__(self) -> None:
        validate(self, "sim")
        check_range("sim.camera_height", self.camera_height, 0.1, self.house.wall_height - 0.05)
        check_range("sim.agent_height", self.agent_height, 0.1, self.house.wall_height)
        if self.view_point_radius <= self.agent_radius:
            raise ConfigError(
                f"sim.view_point_radius={self.view_point_radius} must exceed "
                f"sim.agent_radius={self.agent_radius}, or no view point is navigable"
            )

    def for_simulator(self, simulator: str) -> ProcHouseConfig:
        """This section as a run played by ``simulator`` holds it (``Dataset.plays``).

        ``habitat``: with the ``habitat`` block (its defaults where none was set); ``prochouse``:
        without it (ProcHouse reads none of it); another (a plug-in) simulator: as it is. The eval
        runner applies it before the run's config is written and its identity taken, and
        ``Dataset.make_simulator`` before a simulator is built, so both agree.
        """
        if simulator == "habitat" and self.habitat is None:
            return replace(self, habitat=HabitatConfig())
        if simulator == "prochouse" and self.habitat is not None:
            return replace(self, habitat=None)
        return self

    @cached_property
    def embodiment(self) -> Embodiment:
        """The agent, camera and task of this simulator, as one spec (the explorer reads the same one)."""
        return Embodiment(
            agent_radius=self.agent_radius,
            agent_height=self.agent_height,
            forward_step=self.forward_step,
            turn_angle=self.turn_angle,
            allow_sliding=self.allow_sliding,
            camera_height=self.camera_height,
            camera_pitch_deg=self.camera_pitch_deg,
            hfov_deg=self.hfov_deg,
            width=self.width,
            height=self.height,
            depth_min=0.0,  # the renderer returns every depth up to depth_max
            depth_max=self.depth_max,
            success_distance=self.success_distance,
            distractor_margin=self.distractor_margin,
            max_steps=self.max_steps,
            textnav_max_steps=self.textnav_max_steps,
        )
