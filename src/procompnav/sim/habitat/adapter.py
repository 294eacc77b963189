"""A habitat-sim adapter implementing the ``Simulator`` and ``TargetImageRenderer`` protocols."""

from __future__ import annotations

import hashlib
import logging
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.core import metrics
from procompnav.core.embodiment import Embodiment
from procompnav.errors import DependencyNotInstalled, SimulatorError
from procompnav.sim.habitat.config import HabitatConfig
from procompnav.sim.habitat.cuda import CudaDecision, prepare_habitat_env
from procompnav.sim.habitat.frames import (
    camera_to_world_from_habitat,
    habitat_quat_from_yaw_pitch,
    habitat_to_world,
    world_to_habitat,
    yaw_from_habitat_quat,
)
from procompnav.sim.types import (
    Action,
    AgentPose,
    CameraIntrinsics,
    CameraSpec,
    Episode,
    NavigationMeasures,
    Observation,
)

__all__ = [
    "HABITAT_INSTALL_HINT",
    "HabitatSimulator",
    "build_habitat_simulator",
    "degenerate_reset",
    "import_habitat_sim",
    "target_camera",
]

logger = logging.getLogger(__name__)

HABITAT_INSTALL_HINT = (
    "habitat-sim is not installed. With an NVIDIA GPU install it with conda: "
    "`conda install habitat-sim withbullet headless -c conda-forge -c aihabitat` "
    "(Python 3.9 for habitat-sim <= 0.3.3, 3.10-3.12 from 0.3.4); habitat-lab is not needed. "
    "On a CPU-only Linux machine docs/habitat.md describes a test rig (Python 3.13)."
)

_ACTION_NAMES = {
    Action.MOVE_FORWARD: "move_forward",
    Action.TURN_LEFT: "turn_left",
    Action.TURN_RIGHT: "turn_right",
}


def target_camera(spec: CameraSpec, config: HabitatConfig) -> tuple[np.ndarray, float, float, float]:
    """Camera (world position, yaw, pitch, hfov in degrees) of a target-image ``spec``.

    ``spec.position`` is already the camera position: the CoIN reader lifts ``from_viewpoint``
    agent poses to sensor height. A spec that still has ``hfov <= 0`` (CoIN's
    ``qyAac8rV8Zk``/``table_350`` outlier has hfov = -1; the reader normally substitutes it)
    gets ``outlier_hfov_deg`` (45) and ``outlier_pitch_deg`` (-6) here (authors' code §4.2).
    """
    position = np.asarray(spec.position, np.float64)
    hfov, pitch = float(spec.hfov_deg), float(spec.pitch)
    if hfov <= 0.0:
        hfov = config.outlier_hfov_deg
        pitch = math.radians(config.outlier_pitch_deg)
    return position, float(spec.yaw), pitch, hfov


def import_habitat_sim() -> tuple[Any, CudaDecision]:
    """Import ``habitat_sim`` after deciding whether it may look for CUDA (:mod:`~procompnav.sim.habitat.cuda`).

    ``HABITAT_SIM_LOG`` and ``MAGNUM_LOG`` default to ``quiet`` (set them to see habitat-sim's log).

    Returns:
        The module and the CUDA decision (its message is logged).

    Raises:
        DependencyNotInstalled: habitat_sim does not import (the message has the conda recipe).
    """
    decision = prepare_habitat_env()  # before habitat-sim exists: without CUDA it would exit(1)
    logger.info("habitat-sim: %s", decision.message)
    # habitat-sim logs every asset and Magnum every GL extension to stderr; unless asked for
    for name in ("HABITAT_SIM_LOG", "MAGNUM_LOG"):
        os.environ.setdefault(name, "quiet")
    try:
        import habitat_sim
    except ImportError as exc:
        raise DependencyNotInstalled(f"{HABITAT_INSTALL_HINT} ({type(exc).__name__}: {exc})") from exc
    return habitat_sim, decision


def degenerate_reset(raw_depth: np.ndarray, d0: float, start_navigable: bool, n_goals: int) -> str | None:
    """Why a reset's first frame or geometry cannot give a meaningful episode, or ``None``.

    Degenerate: the start is off the navmesh, the depth frame has no valid return (all 0, NaN or
    infinite: the camera sees no geometry at all, e.g. a house loaded on its side), or the
    geodesic distance to every goal view point is infinite or NaN (no navigable path).

    Args:
        raw_depth: the depth sensor's frame before the range clip.
        d0: geodesic distance from the start to the nearest goal view point.
        start_navigable: whether the pathfinder calls the start navigable.
        n_goals: number of goal view points.
    """
    if not start_navigable:
        return "the start position is off the navmesh"
    depth = np.asarray(raw_depth, dtype=np.float64)
    if not (np.isfinite(depth) & (depth > 0.0)).any():
        return (
            "the first depth frame has no valid return (all zero or not finite): the camera sees no "
            "geometry; a y-up glTF stage without its <scene>.stage_config.json (up [0, 1, 0]) loads on its side"
        )
    if not math.isfinite(d0):
        return f"the geodesic distance to every goal view point ({n_goals}) is {d0}: no navigable path"
    return None


class HabitatSimulator:
    """habitat-sim behind ProCompNav's ``Simulator`` protocol, yielding z-up world observations.

    One habitat ``Simulator`` is kept and reconfigured when the scene changes. 3-D habitat
    positions come from ``episode.info["habitat"]`` when the episode reader keeps them
    (keys ``start_position``, ``start_rotation`` ([x, y, z, w]), ``view_points``,
    ``distractors``, all y-up); otherwise they are rebuilt from the z-up episode fields with the
    start's floor height and snapped to the navmesh.

    Metrics follow habitat-lab: distance to goal = geodesic to the nearest view point; success =
    STOP within ``success_distance``; SPL = success * d0 / max(d0, path length) with the path
    summed from Euclidean step displacements; distractor success = STOP within
    ``success_distance + distractor_margin`` (geodesic) of a distractor centre (authors' code §6.4).

    A reset whose start is off the navmesh, whose first depth frame sees nothing or from which no
    goal view point can be reached raises :class:`SimulatorError` naming the scene
    (:func:`degenerate_reset`). With ``semantic=True`` a semantic sensor gives every observation
    its per-pixel ``instance_ids`` (the scene's semantic mesh must carry the ids).
    :meth:`checkpoint` / :meth:`restore` put an episode back into an earlier state (the shared pool
    stage of :mod:`procompnav.agents.prefix_cache`).

    Args:
        config: agent, camera and task settings.
        scenes_dir: directory that episode ``scene_id`` paths are relative to
            (habitat's ``data/scene_datasets``).
        embodiment: the agent, camera and task (default ``config.embodiment``).
        semantic: add a semantic sensor (observations carry ``instance_ids``).
    """

    def __init__(
        self,
        config: HabitatConfig | None = None,
        scenes_dir: str | Path = ".",
        embodiment: Embodiment | None = None,
        semantic: bool = False,
    ) -> None:
        self.hs, self.cuda = import_habitat_sim()
        self.config = config or HabitatConfig()
        # what the explorer driving this agent reads too
        self.embodiment = embodiment if embodiment is not None else self.config.embodiment
        self.scenes_dir = Path(scenes_dir)
        self.semantic = bool(semantic)
        self._sim: Any = None
        self._scene: str | None = None
        self._scene_digest: str | None = None
        self._target_sensors: set[str] = set()
        self._episode: Episode | None = None
        self._collided = False
        body = self.embodiment
        self._intrinsics = CameraIntrinsics.from_hfov(body.width, body.height, body.hfov_deg)

    # ----------------------------------------------------------------------------------- setup
    def _scene_path(self, scene_id: str) -> str:
        path = Path(scene_id)
        if not path.is_absolute():
            path = self.scenes_dir / path
        if not path.exists():
            raise SimulatorError(
                f"scene {path} does not exist; check --scenes-dir (habitat's data/scene_datasets)"
            )
        return str(path)

    def _configuration(self, scene_path: str) -> Any:
        hs, cfg, body = self.hs, self.config, self.embodiment
        sim_cfg = hs.SimulatorConfiguration()
        sim_cfg.scene_id = scene_path
        sim_cfg.scene_dataset_config_file = cfg.scene_dataset_config
        sim_cfg.gpu_device_id = cfg.gpu_device_id
        sim_cfg.enable_physics = False
        sim_cfg.allow_sliding = body.allow_sliding
        sensors = []
        kinds = [("rgb", hs.SensorType.COLOR), ("depth", hs.SensorType.DEPTH)]
        if self.semantic:
            kinds.append(("semantic", hs.SensorType.SEMANTIC))
        for uuid, kind in kinds:
            spec = hs.CameraSensorSpec()
            spec.uuid = uuid
            spec.sensor_type = kind
            spec.sensor_subtype = hs.SensorSubType.PINHOLE
            spec.resolution = [body.height, body.width]
            spec.hfov = float(body.hfov_deg)
            spec.position = [0.0, body.camera_height, 0.0]
            spec.orientation = [math.radians(body.camera_pitch_deg), 0.0, 0.0]  # about +X: up > 0
            sensors.append(spec)
        agent_cfg = hs.agent.AgentConfiguration()
        agent_cfg.height = body.agent_height
        agent_cfg.radius = body.agent_radius
        agent_cfg.sensor_specifications = sensors
        agent_cfg.action_space = {
            "move_forward": hs.agent.ActionSpec(
                "move_forward", hs.agent.ActuationSpec(amount=body.forward_step)
            ),
            "turn_left": hs.agent.ActionSpec("turn_left", hs.agent.ActuationSpec(amount=body.turn_angle)),
            "turn_right": hs.agent.ActionSpec("turn_right", hs.agent.ActuationSpec(amount=body.turn_angle)),
        }
        return hs.Configuration(sim_cfg, [agent_cfg])

    def _ensure_scene(self, scene_id: str) -> None:
        if self._scene == scene_id and self._sim is not None:
            return
        path = self._scene_path(scene_id)
        configuration = self._configuration(path)
        # the last line before habitat-sim starts its GL context: if the process dies there
        # (a C++ exit, no Python exception), the log says where and with which CUDA setting
        logger.info("habitat-sim: loading scene %s (%s)", path, self.cuda.message)
        try:
            if self._sim is None:
                self._sim = self.hs.Simulator(configuration)
            else:
                self._sim.reconfigure(configuration)
        except Exception as exc:  # habitat raises RuntimeError / plain Exception from C++
            raise SimulatorError(f"habitat-sim could not load scene {scene_id!r}: {exc}") from exc
        self._target_sensors.clear()
        self._scene = scene_id
        self._scene_digest = None
        if self.config.recompute_navmesh or not self._sim.pathfinder.is_loaded:
            self._recompute_navmesh()

    def _navmesh_settings(self, ns: Any) -> None:
        """Fill habitat's ``NavMeshSettings`` beyond its defaults: the agent's radius and height."""
        ns.agent_radius = self.embodiment.agent_radius
        ns.agent_height = self.embodiment.agent_height

    def _recompute_navmesh(self) -> None:
        ns = self.hs.NavMeshSettings()
        ns.set_defaults()
        self._navmesh_settings(ns)
        if hasattr(ns, "include_static_objects"):  # habitat-sim >= 0.3
            ns.include_static_objects = True
            ok = self._sim.recompute_navmesh(self._sim.pathfinder, ns)
        else:  # habitat-sim 0.2.x
            ok = self._sim.recompute_navmesh(self._sim.pathfinder, ns, include_static_objects=True)
        if not ok:
            raise SimulatorError(f"habitat-sim could not build a navmesh for scene {self._scene!r}")

    # ---------------------------------------------------------------------------- episode data
    def _habitat_info(self, episode: Episode) -> dict[str, Any]:
        raw = episode.info.get("habitat", {})
        return raw if isinstance(raw, dict) else {}

    def _episode_points(self, episode: Episode) -> None:
        info = self._habitat_info(episode)
        pf = self._sim.pathfinder
        if "start_position" in info:
            start = np.asarray(info["start_position"], np.float64)
        else:
            floor = float(episode.info.get("floor_height", 0.0))  # type: ignore[arg-type]
            start = np.asarray(pf.snap_point(world_to_habitat([*episode.start_position, floor])), np.float64)
        if "start_rotation" in info:
            rotation = np.asarray(info["start_rotation"], np.float64)
        else:
            rotation = habitat_quat_from_yaw_pitch(episode.start_yaw)
        if "view_points" in info:
            ends = np.asarray(info["view_points"], np.float64).reshape(-1, 3)
        else:
            floor_z = float(habitat_to_world(start)[2])
            ends = np.array([world_to_habitat([x, y, floor_z]) for x, y in episode.goal.view_points]).reshape(
                -1, 3
            )
        if len(ends) == 0:
            raise SimulatorError(
                f"episode {episode.episode_id} has no goal view points; success is undefined"
            )
        if "distractors" in info:
            distractors = np.asarray(info["distractors"], np.float64).reshape(-1, 3)
        else:
            distractors = world_to_habitat(np.asarray(episode.goal.distractors, np.float64).reshape(-1, 3))
        self._start, self._start_rotation = start, rotation
        self._view_points, self._distractors = ends, distractors

    def _geodesic(self, start: np.ndarray, ends: np.ndarray) -> float:
        if len(ends) == 0:
            return math.inf
        path = self.hs.MultiGoalShortestPath()
        path.requested_start = np.asarray(start, np.float32)
        path.requested_ends = np.asarray(ends, np.float32)
        self._sim.pathfinder.find_path(path)
        return float(path.geodesic_distance)

    # -------------------------------------------------------------------------------- protocol
    def reset(self, episode: Episode, seed: int | None = None) -> Observation:
        """Load the episode's scene, place the agent at its start and return the first frame."""
        self._ensure_scene(episode.scene_id)
        if seed is not None:
            self._sim.seed(int(seed))
        self._episode_points(episode)
        agent = self._sim.initialize_agent(0)
        state = self.hs.AgentState()
        state.position = self._start.astype(np.float32)
        state.rotation = self.hs.utils.common.quat_from_coeffs(self._start_rotation)
        agent.set_state(state)
        self._episode = episode
        self._steps = 0
        self._stop_called = False
        self._done = False
        self._collided = False
        self._path_length = 0.0
        self._position = np.asarray(agent.get_state().position, np.float64)
        self._d0 = self._geodesic(self._position, self._view_points)
        raw = self._sim.get_sensor_observations()
        why = degenerate_reset(
            raw["depth"],
            self._d0,
            bool(self._sim.pathfinder.is_navigable(self._position.astype(np.float32))),
            len(self._view_points),
        )
        if why is not None:
            self._episode = None  # nothing may step or measure this episode
            raise SimulatorError(
                f"scene {episode.scene_id!r} (episode {episode.episode_id}): {why}; start "
                f"{[round(float(v), 3) for v in self._position]} (habitat y-up)"
            )
        return self._observe(raw, collided=False)

    def step(self, action: Action) -> Observation:
        """Apply ``action``; STOP ends the episode (further calls raise ``SimulatorError``)."""
        if self._episode is None or self._done:
            raise SimulatorError("step() called before reset() or after the episode ended (STOP)")
        self._steps += 1
        if action == Action.STOP:
            self._stop_called = True
            self._done = True
            self._collided = False
            return self._observe(self._sim.get_sensor_observations(), collided=False)
        name = _ACTION_NAMES.get(Action(action))
        if name is None:
            raise SimulatorError(f"unsupported action {action!r}")
        obs = self._sim.step(name)
        new = np.asarray(self._sim.get_agent(0).get_state().position, np.float64)
        self._path_length += float(np.linalg.norm(new - self._position))
        self._position = new
        self._collided = bool(obs.get("collided", False))
        return self._observe(obs, collided=self._collided)

    # ----------------------------------------------------------------------- checkpoint/restore
    #: the episode's moving state besides the agent's pose
    _MOVING = ("_steps", "_stop_called", "_done", "_collided", "_path_length")

    def _digest(self) -> str:
        """A digest of the loaded scene file (the scene a checkpoint is of)."""
        if self._scene_digest is None:
            data = Path(self._scene_path(str(self._scene))).read_bytes()
            self._scene_digest = hashlib.blake2b(data, digest_size=16).hexdigest()
        return self._scene_digest

    def checkpoint(self) -> dict[str, Any]:
        """The episode's moving state (agent position and rotation, path length, steps, flags), for :meth:`restore`.

        Raises:
            SimulatorError: before ``reset``.
        """
        if self._episode is None:
            raise SimulatorError("checkpoint() called before reset()")
        state = self._sim.get_agent(0).get_state()
        coeffs = self.hs.utils.common.quat_to_coeffs(state.rotation)
        return {
            "episode_id": str(self._episode.episode_id),
            "scene": self._digest(),
            "position": [float(v) for v in state.position],
            "rotation": [float(v) for v in coeffs],
            **{name: getattr(self, name) for name in self._MOVING},
        }

    def restore(self, checkpoint: dict[str, Any]) -> Observation:
        """Put the episode reset last back into a :meth:`checkpoint` of it; return that frame (rendered again).

        Raises:
            SimulatorError: no episode was reset, or the checkpoint is of another episode or scene file.
        """
        if self._episode is None or checkpoint.get("episode_id") != str(self._episode.episode_id):
            raise SimulatorError(
                f"restore(): the checkpoint is of episode {checkpoint.get('episode_id')!r}, the "
                f"simulator was reset to {getattr(self._episode, 'episode_id', None)!r}"
            )
        if checkpoint.get("scene") != self._digest():
            raise SimulatorError(
                f"restore(): the checkpoint of episode {checkpoint['episode_id']!r} is of another scene "
                f"file than {self._scene!r} (a scene of the same name with other contents)"
            )
        state = self.hs.AgentState()
        state.position = np.asarray(checkpoint["position"], np.float64)  # habitat keeps float32: exact
        state.rotation = self.hs.utils.common.quat_from_coeffs(np.asarray(checkpoint["rotation"], np.float64))
        self._sim.get_agent(0).set_state(state, reset_sensors=True)
        for name in self._MOVING:
            setattr(self, name, checkpoint[name])
        self._position = np.asarray(self._sim.get_agent(0).get_state().position, np.float64)
        return self._observe(self._sim.get_sensor_observations(), collided=self._collided)

    def measure(self) -> NavigationMeasures:
        """habitat-lab metrics of the current episode so far."""
        if self._episode is None:
            raise SimulatorError("measure() called before reset()")
        dist = self._geodesic(self._position, self._view_points)
        d0 = self._d0 if math.isfinite(self._d0) else 0.0
        body = self.embodiment
        judged = metrics.outcome(
            dist,
            self._geodesic(self._position, self._distractors),
            self._stop_called,
            d0,
            self._path_length,
            body.success_distance,
            body.distractor_margin,
        )
        return NavigationMeasures(
            distance_to_goal=dist,
            success=judged.success,
            spl=judged.spl,
            distractor_success=judged.distractor_success,
            path_length=self._path_length,
            shortest_path=self._d0,
            steps=self._steps,
            stop_called=self._stop_called,
        )

    def _observe(self, obs: dict[str, Any], collided: bool) -> Observation:
        rgb = np.ascontiguousarray(np.asarray(obs["rgb"])[..., :3], dtype=np.uint8)
        body = self.embodiment
        depth = np.asarray(obs["depth"], np.float32).reshape(body.height, body.width).copy()
        depth[(depth > body.depth_max) | (depth < body.depth_min) | ~np.isfinite(depth)] = (
            0.0  # 0 = no return
        )
        state = self._sim.get_agent(0).get_state()
        coeffs = self.hs.utils.common.quat_to_coeffs(state.rotation)
        world = habitat_to_world(state.position)
        sensor = state.sensor_states["rgb"]
        c2w = camera_to_world_from_habitat(
            sensor.position, self.hs.utils.common.quat_to_coeffs(sensor.rotation)
        )
        ids = None
        if "semantic" in obs:
            ids = np.asarray(obs["semantic"]).reshape(body.height, body.width).astype(np.int32)
        return Observation(
            rgb=rgb,
            depth=depth,
            pose=AgentPose(float(world[0]), float(world[1]), yaw_from_habitat_quat(coeffs)),
            camera_to_world=c2w,
            intrinsics=self._intrinsics,
            step=self._steps,
            collided=collided,
            instance_ids=ids,
        )

    # ----------------------------------------------------------------------------- target image
    def render_target_image(self, episode: Episode, width: int = 512, height: int = 512) -> np.ndarray:
        """Render the episode's ``camera_spec`` view, (height, width, 3) uint8 (authors' code §4.2).

        A temporary colour sensor with zero offset is added to the agent, the agent body is put
        at the camera pose, the frame is read, and the agent state is restored.
        """
        if episode.camera_spec is None:
            raise SimulatorError(f"episode {episode.episode_id} has no camera_spec for a target image")
        self._ensure_scene(episode.scene_id)
        position, yaw, pitch, hfov = target_camera(episode.camera_spec, self.config)
        uuid = f"target_{width}x{height}_{hfov:.3f}"
        if uuid not in self._target_sensors:
            spec = self.hs.CameraSensorSpec()
            spec.uuid = uuid
            spec.sensor_type = self.hs.SensorType.COLOR
            spec.sensor_subtype = self.hs.SensorSubType.PINHOLE
            spec.resolution = [height, width]
            spec.hfov = hfov
            spec.position = [0.0, 0.0, 0.0]
            if not hasattr(self._sim, "add_sensor"):
                raise SimulatorError("this habitat-sim has no Simulator.add_sensor; use habitat-sim >= 0.2.2")
            self._sim.add_sensor(spec, 0)
            self._target_sensors.add(uuid)
        agent = self._sim.get_agent(0)
        saved = agent.get_state()
        state = self.hs.AgentState()
        state.position = world_to_habitat(position).astype(np.float32)
        state.rotation = self.hs.utils.common.quat_from_coeffs(habitat_quat_from_yaw_pitch(yaw, pitch))
        try:
            agent.set_state(state, reset_sensors=True)
            image = np.asarray(self._sim.get_sensor_observations()[uuid])[..., :3]
        finally:
            agent.set_state(saved, reset_sensors=True)
        return np.ascontiguousarray(image, dtype=np.uint8)

    def close(self) -> None:
        """Release the habitat simulator (GPU memory, GL context)."""
        if self._sim is not None:
            self._sim.close()
            self._sim = None
            self._scene = None


def build_habitat_simulator(config: Any, dataset: Any) -> HabitatSimulator:
    """The ``habitat`` simulator (``plugins.SIMULATORS``) for ``dataset``'s episodes.

    A ProcHouse dataset (one whose own simulator is ``prochouse``, played here because of
    ``sim.backend=habitat``) gets a :class:`~procompnav.sim.habitat.prochouse.ProcHouseHabitatSimulator`:
    the same houses and the same agent as the ProcHouse simulator, rendered and moved by habitat-sim.

    Args:
        config: the ``sim`` config section (its ``habitat`` block; ``None`` = defaults).
        dataset: the dataset; its ``scenes_dir`` is habitat's ``data/scene_datasets``
            (default ``data/scene_datasets``), or a ProcHouse dataset's scenes folder.
    """
    from procompnav.sim.habitat.datasets import DEFAULT_SCENES_DIR

    if getattr(dataset, "simulator", None) == "prochouse":
        from procompnav.sim.habitat.prochouse import ProcHouseHabitatSimulator

        return ProcHouseHabitatSimulator(config, dataset.scenes_dir)
    habitat = getattr(config, "habitat", None) or HabitatConfig()
    return HabitatSimulator(
        habitat, scenes_dir=getattr(dataset, "scenes_dir", None) or Path(DEFAULT_SCENES_DIR)
    )
