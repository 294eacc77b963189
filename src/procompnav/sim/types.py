"""Simulator-agnostic types: actions, poses, observations, episodes, and the ``Simulator`` protocol.

Frames and units (every simulator adapter converts to these):

* World frame: right-handed, metres, **z up**, floor at z = 0. Habitat and glTF are y-up; the
  readers and writers convert with :mod:`procompnav.sim.frames`.
* Agent pose: ground position (x, y) and heading ``yaw`` in radians, counter-clockwise from +x.
* Camera: ``camera_to_world`` is a 4x4 matrix with OpenCV camera axes (x right, y down,
  z forward). Pixel (u, v) with depth z back-projects to
  ``camera_to_world @ [(u + 0.5 - cx) z / fx, (v + 0.5 - cy) z / fy, z, 1]``.
* Depth: metric z-depth (along the optical axis), float32; 0 means "no valid return".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, Protocol, runtime_checkable

import numpy as np

from procompnav.core.embodiment import Embodiment

__all__ = [
    "Action",
    "AgentPose",
    "CameraIntrinsics",
    "CameraSpec",
    "DeferredRGBObservation",
    "Episode",
    "Goal",
    "NavigationMeasures",
    "Observation",
    "Simulator",
    "TargetImageRenderer",
    "TextGoal",
]


class Action(IntEnum):
    """Discrete actions with habitat's ids."""

    STOP = 0
    MOVE_FORWARD = 1
    TURN_LEFT = 2
    TURN_RIGHT = 3


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float) -> CameraIntrinsics:
        """Square pixels, principal point at the image centre, horizontal FOV in degrees."""
        fx = width / (2.0 * math.tan(math.radians(hfov_deg) / 2.0))
        return cls(width, height, fx, fx, width / 2.0, height / 2.0)

    @property
    def hfov_deg(self) -> float:
        """Horizontal field of view in degrees."""
        return math.degrees(2.0 * math.atan(self.width / (2.0 * self.fx)))


@dataclass(frozen=True)
class AgentPose:
    """Agent ground position (metres, world frame) and heading (radians, CCW from +x)."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        """Position as a float64 array of shape (2,)."""
        return np.array([self.x, self.y], dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Observation:
    """What the agent senses after a reset or a step.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W) float32 metric z-depth; 0 = no valid return.
        pose: the agent pose at which the frame was taken.
        camera_to_world: (4, 4) float64, OpenCV camera axes (see module docstring).
        intrinsics: pinhole intrinsics of ``rgb`` and ``depth`` (same camera).
        step: number of actions taken so far in the episode.
        collided: whether the last ``move_forward`` was blocked.
        instance_ids: (H, W) int32 ground-truth instance ids, 0 = background/structure.
            Simulators that have them provide them; agents must use them only through the
            ground-truth detector and the offline captioner (the embedded world's stand-ins for
            models), never for navigation decisions.
    """

    rgb: np.ndarray
    depth: np.ndarray
    pose: AgentPose
    camera_to_world: np.ndarray
    intrinsics: CameraIntrinsics
    step: int = 0
    collided: bool = False
    instance_ids: np.ndarray | None = None


class DeferredRGBObservation(Observation):
    """An :class:`Observation` whose ``rgb`` is rendered only when something reads it.

    Mapping and the ground-truth detector use only depth and instance ids; the RGB frame is read
    on the few frames with a detection (candidate views), by recorders and by image models.
    A callable ``rgb`` is called at most once, on the first read, and must give the frame of the
    same camera pose as an eager render would have (the simulator renders it again from that
    pose). Pickling gives a plain :class:`Observation` with the frame rendered;
    :func:`dataclasses.replace` renders it too.

    Args:
        rgb: the (H, W, 3) uint8 frame, or a zero-argument callable that renders it.
        depth, pose, camera_to_world, intrinsics, step, collided, instance_ids: as in
            :class:`Observation`.
    """

    def __init__(
        self,
        rgb: np.ndarray | Callable[[], np.ndarray],
        depth: np.ndarray,
        pose: AgentPose,
        camera_to_world: np.ndarray,
        intrinsics: CameraIntrinsics,
        step: int = 0,
        collided: bool = False,
        instance_ids: np.ndarray | None = None,
    ) -> None:
        # the dataclass is frozen: fields are set like its own __init__ does
        values = (depth, pose, camera_to_world, intrinsics, step, collided, instance_ids)
        names = ("depth", "pose", "camera_to_world", "intrinsics", "step", "collided", "instance_ids")
        for name, value in zip(names, values, strict=True):
            object.__setattr__(self, name, value)
        deferred = callable(rgb)
        object.__setattr__(self, "_render_rgb", rgb if deferred else None)
        object.__setattr__(self, "_rgb", None if deferred else rgb)

    @property
    def rgb(self) -> np.ndarray:
        """(H, W, 3) uint8, rendered on the first read."""
        frame: np.ndarray | None = self.__dict__["_rgb"]
        if frame is None:
            frame = self.__dict__["_render_rgb"]()
            object.__setattr__(self, "_rgb", frame)
            object.__setattr__(self, "_render_rgb", None)  # release the renderer reference
        return frame

    @property
    def rgb_rendered(self) -> bool:
        """Whether ``rgb`` was read (and so rendered) already."""
        return self.__dict__["_rgb"] is not None

    def __reduce__(self) -> tuple[Any, ...]:
        return (
            Observation,
            (
                self.rgb,
                self.depth,
                self.pose,
                self.camera_to_world,
                self.intrinsics,
                self.step,
                self.collided,
                self.instance_ids,
            ),
        )


@dataclass(frozen=True)
class CameraSpec:
    """The camera from which the target image for the user simulator is rendered (CoIN-Bench).

    ``position`` is the camera position (world frame, z up), ``yaw``/``pitch`` in radians,
    ``hfov_deg`` the field of view. ``from_viewpoint`` mirrors CoIN's flag (an agent pose).
    """

    position: tuple[float, float, float]
    yaw: float
    pitch: float = 0.0
    hfov_deg: float = 60.0
    from_viewpoint: bool = False


@dataclass(frozen=True)
class Goal:
    """The target instance and what success is measured against.

    Attributes:
        object_id: instance id of the target in its scene.
        position: target object centre (x, y, z), world frame.
        view_points: navigable ground points (x, y) from which the target is visible, within the
            view-point radius of its surface; success is measured to the nearest of these.
        distractors: centres (x, y, z) of the other instances of the same category.
        distractor_ids: their instance ids, in the same order.
        room: room name of the target, if known.
    """

    object_id: int
    position: tuple[float, float, float]
    view_points: tuple[tuple[float, float], ...]
    distractors: tuple[tuple[float, float, float], ...] = ()
    distractor_ids: tuple[int, ...] = ()
    room: str = ""


@dataclass(frozen=True)
class TextGoal:
    """A TextNav goal: intrinsic (shape, colour, material) and extrinsic (surroundings) text."""

    intrinsic: str
    extrinsic: str

    @property
    def text(self) -> str:
        """The goal text as TextNav methods see it: intrinsic + " " + extrinsic."""
        return f"{self.intrinsic} {self.extrinsic}".strip()


@dataclass(frozen=True)
class Episode:
    """One navigation episode, simulator-agnostic (CoIN-Bench / TextNav fields, z-up world frame).

    Attributes:
        episode_id: unique within its dataset.
        scene_id: the scene the episode plays in (a ProcHouse scene name or a habitat scene path).
        object_category: the category the agent is told ("cabinet"); a synonym on synonym splits.
        goal: the target and its view points and distractors.
        start_position: agent start (x, y) on the floor.
        start_yaw: agent start heading in radians.
        instruction: the full, detailed target description (description-input baselines only).
        instruction_input: the minimal query the agent gets ("Find the cabinet").
        camera_spec: the camera of the target image for the user simulator.
        text_goal: set on TextNav episodes.
        benchmark: ``"coin"`` or ``"textnav"``.
        split: the split name.
        canonical_category: the category in the scene's own vocabulary (differs from
            ``object_category`` on synonym splits).
        geodesic_distance: start to nearest view point, metres, if precomputed.
        max_steps: the step limit (500 CoIN, 1000 TextNav).
        info: anything else the dataset carried.
    """

    episode_id: str
    scene_id: str
    object_category: str
    goal: Goal
    start_position: tuple[float, float]
    start_yaw: float
    instruction: str = ""
    instruction_input: str = ""
    camera_spec: CameraSpec | None = None
    text_goal: TextGoal | None = None
    benchmark: str = "coin"
    split: str = ""
    canonical_category: str = ""
    geodesic_distance: float | None = None
    max_steps: int = 500
    info: dict[str, object] = field(default_factory=dict)


@dataclass(frozen=True)
class NavigationMeasures:
    """The navigation metrics of one finished (or running) episode (habitat-lab definitions).

    Attributes:
        distance_to_goal: geodesic distance from the agent to the nearest goal view point (m).
        success: STOP was called within ``success_distance`` of a view point.
        spl: success x d0 / max(d0, path_length) (Anderson et al. 2018).
        distractor_success: STOP within ``success_distance + distractor_margin`` (geodesic) of a
            distractor (:func:`procompnav.core.metrics.outcome` judges all three).
        path_length: summed Euclidean displacement of the agent (m).
        shortest_path: d0, geodesic start to nearest view point (m).
        steps: actions taken.
        stop_called: whether the agent called STOP (vs running out of steps).
    """

    distance_to_goal: float
    success: bool
    spl: float
    distractor_success: bool
    path_length: float
    shortest_path: float
    steps: int
    stop_called: bool


@runtime_checkable
class Simulator(Protocol):
    """A world an agent can be reset into and stepped through (ProcHouse, habitat-sim, a robot).

    ``embodiment`` is the agent, camera and task the simulator moves, renders and judges with;
    the explorer that drives the agent takes its radius, step and turn angle from this object.
    """

    embodiment: Embodiment

    def reset(self, episode: Episode, seed: int | None = None) -> Observation:
        """Place the agent at the episode start and return the first observation.

        Raises:
            SimulatorError: the episode's scene cannot be loaded.
        """
        ...

    def step(self, action: Action) -> Observation:
        """Apply one discrete action and return the next observation.

        Raises:
            SimulatorError: called before ``reset`` or after the episode ended.
        """
        ...

    def measure(self) -> NavigationMeasures:
        """Return the navigation metrics of the current episode so far."""
        ...


@runtime_checkable
class CheckpointableSimulator(Protocol):
    """A simulator whose episode can be put back into an earlier state (the shared pool stage).

    ``checkpoint()`` returns plain, picklable data; ``restore(checkpoint)``, called after a
    ``reset`` to the same episode in any process with the same scene, moves the simulator there
    and returns that step's observation: afterwards every ``step`` and ``measure`` gives what it
    would have given at the checkpoint.
    """

    def checkpoint(self) -> dict[str, Any]:
        """The episode's moving state (plain data)."""
        ...

    def restore(self, checkpoint: dict[str, Any]) -> Observation:
        """Move the episode reset last into ``checkpoint``; raise ``SimulatorError`` if it is another's."""
        ...


@runtime_checkable
class TargetImageRenderer(Protocol):
    """A simulator that can render the target image a simulated user looks at (CoIN-Bench)."""

    def render_target_image(self, episode: Episode, width: int = 512, height: int = 512) -> np.ndarray:
        """Render the episode's ``camera_spec`` view of the target, (H, W, 3) uint8."""
        ...
