"""The ProcHouse simulator: habitat-style discrete actions, collisions, rendering and ground-truth measures."""

from __future__ import annotations

import hashlib
import logging
import math
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.core import metrics
from procompnav.core.embodiment import Embodiment
from procompnav.errors import SimulatorError
from procompnav.sim.prochouse.config import ProcHouseConfig
from procompnav.sim.prochouse.generator import generate_house, seed_of_scene
from procompnav.sim.prochouse.house import House
from procompnav.sim.prochouse.navgrid import NavGrid, point_rect_distance
from procompnav.sim.prochouse.render import ModernGLRenderer, camera_to_world, check_renderer, make_renderer
from procompnav.sim.prochouse.scene_io import load_scene
from procompnav.sim.prochouse.topdown import TopDownMap, topdown_map
from procompnav.sim.scenegraph import SceneGraph
from procompnav.sim.types import (
    Action,
    AgentPose,
    CameraIntrinsics,
    DeferredRGBObservation,
    Episode,
    NavigationMeasures,
    Observation,
)

__all__ = ["ProcHouseSimulator", "build_prochouse_simulator", "scene_basename"]

logger = logging.getLogger(__name__)
_SAMPLE = 0.05  # metres between collision samples along a forward move


def scene_basename(scene_id: str) -> str:
    """``"prochouse/prochouse-s3.glb"`` -> ``"prochouse-s3"`` (the ProcHouse scene name)."""
    name = Path(scene_id).name
    for suffix in (".basis.glb", ".glb", ".house.json", ".scene.json"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


class _Scene:
    def __init__(self, house: House, cfg: ProcHouseConfig, body: Embodiment) -> None:
        self.house = house
        self.grid = NavGrid(house, body.agent_radius, body.agent_height, cfg.nav_grid_resolution)
        self.renderer = make_renderer(house, cfg.renderer, body.depth_max, cfg.lp_num_threads)
        self.view_points: dict[int, np.ndarray] = {}

    def object_view_points(self, instance_id: int, cfg: ProcHouseConfig) -> np.ndarray:
        vp = self.view_points.get(instance_id)
        if vp is None:
            vp, _ = self.grid.view_points(instance_id, cfg.view_point_radius, cfg.embodiment.camera_height)
            self.view_points[instance_id] = vp
        return vp


class ProcHouseSimulator:
    """The embedded world behind the ``Simulator`` and ``TargetImageRenderer`` protocols.

    Args:
        config: camera, agent, action and success settings.
        scenes_dir: directory with ``<scene>.house.json``/``.scene.json`` files; a scene missing
            there is a :class:`~procompnav.errors.DatasetError`. With ``None`` every scene is
            regenerated from the seed in its id (``"prochouse-s<seed>"``) with ``config.house``.
        cache_size: houses kept loaded (each with its grid and GPU buffers).

    Raises:
        SimulatorError: ``config.renderer`` is ``"moderngl"`` and no EGL context can be made.
    """

    def __init__(
        self, config: ProcHouseConfig | None = None, scenes_dir: str | Path | None = None, cache_size: int = 4
    ) -> None:
        self.config = config or ProcHouseConfig()
        #: the agent, camera and task; the explorer driving this agent reads the same object
        self.embodiment = self.config.embodiment
        self.scenes_dir = Path(scenes_dir) if scenes_dir is not None else None
        body = self.embodiment
        self.intrinsics = CameraIntrinsics.from_hfov(body.width, body.height, body.hfov_deg)
        # the GL context now, not at the first reset(): a renderer that cannot start fails the
        # worker's set-up (exit 2, nothing recorded) instead of every episode
        check_renderer(self.config.renderer, self.config.lp_num_threads)
        self._scenes: OrderedDict[str, _Scene] = OrderedDict()
        self._cache_size = cache_size
        self._scene: _Scene | None = None
        self._episode: Episode | None = None
        self._over = True
        # the last observation returned: whether its RGB frame was read decides this one's pass
        self._last_obs: DeferredRGBObservation | None = None

    # ---- scenes ------------------------------------------------------------------------------
    def _load(self, scene_id: str) -> _Scene:
        name = scene_basename(scene_id)
        scene = self._scenes.get(name)
        if scene is not None:
            self._scenes.move_to_end(name)
            return scene
        house = None
        if self.scenes_dir is not None:
            # the dataset's own files or an error: regenerating a missing scene with this run's
            # config.house could silently give another house than the episodes were made for
            house = load_scene(self.scenes_dir, name)
        else:
            seed = seed_of_scene(name)
            if seed is None:
                where = f" in {self.scenes_dir}" if self.scenes_dir else ""
                raise SimulatorError(
                    f"scene {scene_id!r} has no files{where} and is not a generated ProcHouse id ('prochouse-s<seed>'); "
                    "pass scenes_dir= the directory written by generate_dataset()"
                )
            house = generate_house(seed, self.config.house)
        scene = _Scene(house, self.config, self.embodiment)
        self._scenes[name] = scene
        while len(self._scenes) > self._cache_size:
            # least recently used first, but never the scene of the running episode: a target
            # image of another scene must not release the renderer that step() still uses
            victim = next((k for k, s in self._scenes.items() if s is not self._scene and k != name), None)
            if victim is None:
                break
            self._scenes.pop(victim).renderer.release()
        return scene

    def add_house(self, house: House) -> None:
        """Make ``house`` (hand-built or loaded elsewhere) playable under its ``scene_id``."""
        self._scenes[house.scene_id] = _Scene(house, self.config, self.embodiment)
        self._scenes.move_to_end(house.scene_id)

    @property
    def house(self) -> House:
        """The current house (after ``reset``)."""
        return self._require_scene().house

    @property
    def scene_graph(self) -> SceneGraph:
        """The current scene graph (after ``reset``)."""
        return self._require_scene().house.scene_graph

    @property
    def navgrid(self) -> NavGrid:
        """The navigable grid of the current house."""
        return self._require_scene().grid

    @property
    def pose(self) -> AgentPose:
        """The current agent pose."""
        return AgentPose(float(self._pos[0]), float(self._pos[1]), float(self._yaw))

    @property
    def episode_over(self) -> bool:
        """True after STOP or once the step limit is reached."""
        return self._over

    def _require_scene(self) -> _Scene:
        if self._scene is None:
            raise SimulatorError("no scene loaded: call reset(episode) first")
        return self._scene

    # ---- episode -----------------------------------------------------------------------------
    def reset(self, episode: Episode, seed: int | None = None) -> Observation:
        """Load the episode's house (cached), place the agent at the start, return the first frame.

        ``seed`` is accepted for the protocol; ProcHouse dynamics are deterministic.

        Raises:
            SimulatorError: the scene cannot be loaded or the start is not navigable.
        """
        scene = self._load(episode.scene_id)
        self._scene, self._episode = scene, episode
        self._last_obs = None
        grid, cfg = scene.grid, self.config
        vps = np.asarray(episode.goal.view_points, dtype=np.float64).reshape(-1, 2)
        if len(vps) == 0 and scene.house.scene_graph.get(episode.goal.object_id) is not None:
            vps = scene.object_view_points(episode.goal.object_id, cfg)
        if len(vps) == 0:
            vps = np.array([episode.goal.position[:2]])
        self._goal_field = grid.distance_field(vps)
        # distractor targets: each distractor's own view points, else its centre snapped to the grid
        sources = []
        for k, centre in enumerate(episode.goal.distractors):
            did = episode.goal.distractor_ids[k] if k < len(episode.goal.distractor_ids) else None
            pts = np.zeros((0, 2))
            if did is not None and scene.house.scene_graph.get(did) is not None:
                pts = scene.object_view_points(did, cfg)
            sources.append(pts if len(pts) else np.array([centre[:2]], dtype=np.float64))
        self._distractor_field = grid.distance_field(np.concatenate(sources)) if sources else None
        self._pos = np.array(episode.start_position, dtype=np.float64)
        self._yaw = float(episode.start_yaw)
        if not self._is_free(self._pos[None])[0]:
            raise SimulatorError(
                f"episode {episode.episode_id}: start {tuple(self._pos)} collides with the house"
            )
        self._d0 = float(grid.lookup(self._goal_field, self._pos)[0])
        self._path = 0.0
        self._steps = 0
        self._stop = False
        self._over = False
        self._collided = False
        return self.observe()

    def _is_free(self, xy: np.ndarray) -> np.ndarray:
        scene = self._require_scene()
        rects = scene.grid.obstacle_rects
        inside = (
            (xy[:, 0] > 0) & (xy[:, 1] > 0) & (xy[:, 0] < scene.house.width) & (xy[:, 1] < scene.house.depth)
        )
        if len(rects) == 0:
            return inside
        return inside & (point_rect_distance(xy, rects).min(axis=1) >= self.embodiment.agent_radius)

    def _path_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / _SAMPLE)))
        pts = a[None] + (b - a)[None] * (np.arange(1, n + 1) / n)[:, None]
        return bool(self._is_free(pts).all())

    def step(self, action: Action | int) -> Observation:
        """Apply ``stop``, ``move_forward`` (``forward_step`` m), ``turn_left``/``turn_right`` (``turn_angle``).

        A blocked forward move leaves the agent in place (``collided=True``); with
        ``allow_sliding`` it moves along whichever axis-aligned component of the step is free.

        Raises:
            SimulatorError: before ``reset``, after STOP or after the step limit.
        """
        if self._episode is None:
            raise SimulatorError("step() called before reset()")
        if self._over:
            raise SimulatorError("step() called after the episode ended (STOP or step limit); call reset()")
        action = Action(int(action))
        body = self.embodiment
        self._collided = False
        if action == Action.STOP:
            self._stop = True
        elif action == Action.TURN_LEFT:
            self._yaw = (self._yaw + math.radians(body.turn_angle)) % (2 * math.pi)
        elif action == Action.TURN_RIGHT:
            self._yaw = (self._yaw - math.radians(body.turn_angle)) % (2 * math.pi)
        else:
            delta = body.forward_step * np.array([math.cos(self._yaw), math.sin(self._yaw)])
            new = self._pos + delta
            if not self._path_free(self._pos, new):
                self._collided = True
                new = self._pos
                if body.allow_sliding:
                    for cand in sorted(
                        (self._pos + [delta[0], 0.0], self._pos + [0.0, delta[1]]),
                        key=lambda p: -float(np.abs(p - self._pos).sum()),
                    ):
                        if np.abs(cand - self._pos).sum() > 1e-9 and self._path_free(self._pos, cand):
                            new = cand
                            break
            self._path += float(np.linalg.norm(new - self._pos))
            self._pos = new
        self._steps += 1
        if self._stop or self._steps >= self._episode.max_steps:
            self._over = True
        return self.observe()

    #: the attributes that change during an episode (``reset`` sets them, ``step`` moves them)
    _MOVING = ("_pos", "_yaw", "_path", "_steps", "_stop", "_over", "_collided")

    def checkpoint(self) -> dict[str, Any]:
        """The episode's moving state (pose, path length, steps, flags), for :meth:`restore`.

        Raises:
            SimulatorError: before ``reset``.
        """
        if self._episode is None:
            raise SimulatorError("checkpoint() called before reset()")
        state = {name: getattr(self, name) for name in self._MOVING}
        state["_pos"] = np.array(self._pos, dtype=np.float64)
        return {"episode_id": str(self._episode.episode_id), "house": self._house_digest(), **state}

    def _house_digest(self) -> str:
        """A digest of the loaded house's geometry, colours and ids (the scene a checkpoint is of)."""
        house = self._require_scene().house
        h = hashlib.blake2b(digest_size=16)
        for arr in (house.boxes, house.box_ids, house.box_colors):
            h.update(np.ascontiguousarray(arr).tobytes())
        return h.hexdigest()

    def restore(self, checkpoint: dict[str, Any]) -> Observation:
        """Put the episode reset last back into a :meth:`checkpoint` of it; return that frame.

        The frame is rendered again: the same arrays as at the checkpoint (rendering is
        deterministic).

        Raises:
            SimulatorError: no episode was reset, or the checkpoint is of another episode or of
                another house with the same scene id.
        """
        if self._episode is None or checkpoint.get("episode_id") != str(self._episode.episode_id):
            raise SimulatorError(
                f"restore(): the checkpoint is of episode {checkpoint.get('episode_id')!r}, the "
                f"simulator was reset to {getattr(self._episode, 'episode_id', None)!r}"
            )
        if checkpoint.get("house") != self._house_digest():
            raise SimulatorError(
                f"restore(): the checkpoint of episode {checkpoint['episode_id']!r} is of another house "
                "(a scene of the same id with other contents: another dataset size or version)"
            )
        for name in self._MOVING:
            setattr(self, name, checkpoint[name])
        self._pos = np.array(checkpoint["_pos"], dtype=np.float64)
        self._last_obs = None
        return self.observe()

    def measure(self) -> NavigationMeasures:
        """Navigation measures of the episode so far (habitat-lab definitions, grid geodesics).

        * ``distance_to_goal``: geodesic distance from the agent to the nearest goal view point.
        * ``success``: STOP called and ``distance_to_goal < success_distance``.
        * ``spl``: success * d0 / max(d0, path length), path length the summed Euclidean steps.
        * ``distractor_success``: STOP called within ``success_distance + distractor_margin``
          (geodesic) of any distractor, measured to that distractor's own view points, or to its
          centre snapped to the nearest navigable cell when it has none (e.g. high on a wall).
        """
        if self._episode is None:
            raise SimulatorError("measure() called before reset()")
        grid, body = self._require_scene().grid, self.embodiment
        d = float(grid.lookup(self._goal_field, self._pos)[0])
        d_distractor = math.inf
        if self._stop and self._distractor_field is not None:
            d_distractor = float(grid.lookup(self._distractor_field, self._pos)[0])
        judged = metrics.outcome(
            d, d_distractor, self._stop, self._d0, self._path, body.success_distance, body.distractor_margin
        )
        return NavigationMeasures(
            d,
            judged.success,
            judged.spl,
            judged.distractor_success,
            self._path,
            self._d0,
            self._steps,
            self._stop,
        )

    # ---- rendering ---------------------------------------------------------------------------
    def render(
        self, c2w: np.ndarray, K: CameraIntrinsics | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB, z-depth and ids of the current house from any camera pose (OpenCV axes)."""
        return self._require_scene().renderer.render(c2w, K or self.intrinsics)

    def observe(self) -> Observation:
        """The observation at the current pose (no action).

        With the moderngl renderer the RGB frame is deferred (:class:`DeferredRGBObservation`):
        depth and ids are rasterised now, the RGB frame of the same pose on its first read (most
        frames are never looked at in colour), the same pixels as one render of all three. When
        the previous frame's RGB was read (a recorder reads every frame; detections come in runs
        of frames), all three are rendered now in one pass, as without deferral: the same arrays.
        """
        body = self.embodiment
        c2w = camera_to_world(
            (self._pos[0], self._pos[1], body.camera_height), self._yaw, math.radians(body.camera_pitch_deg)
        )
        renderer, K = self._require_scene().renderer, self.intrinsics
        if not isinstance(renderer, ModernGLRenderer):
            frame, depth, ids = renderer.render(c2w, K)
            return Observation(frame, depth, self.pose, c2w, K, self._steps, self._collided, ids)
        last = self._last_obs
        if last is not None and last.rgb_rendered:
            full, depth, ids = renderer.render(c2w, K)

            def rgb() -> np.ndarray:
                return full
        else:
            depth, ids = renderer.render_depth_ids(c2w, K)

            def rgb() -> np.ndarray:
                return renderer.render(c2w, K)[0]

        obs = DeferredRGBObservation(rgb, depth, self.pose, c2w, K, self._steps, self._collided, ids)
        self._last_obs = obs
        return obs

    def render_target_image(self, episode: Episode, width: int = 512, height: int = 512) -> np.ndarray:
        """The target image from ``episode.camera_spec`` (house of the episode), (H, W, 3) uint8.

        Raises:
            SimulatorError: the episode has no camera spec or its scene cannot be loaded.
        """
        spec = episode.camera_spec
        if spec is None:
            raise SimulatorError(f"episode {episode.episode_id} has no camera_spec for the target image")
        scene = self._load(episode.scene_id)
        K = CameraIntrinsics.from_hfov(width, height, spec.hfov_deg)
        rgb, _, _ = scene.renderer.render(camera_to_world(spec.position, spec.yaw, spec.pitch), K)
        return rgb

    def topdown(self, pixels_per_meter: float = 40.0) -> TopDownMap:
        """Top-down RGB map of the current house with its world <-> pixel transform."""
        return topdown_map(self.house, pixels_per_meter)

    def close(self) -> None:
        """Release the renderers of all cached houses."""
        for scene in self._scenes.values():
            scene.renderer.release()
        self._scenes.clear()
        self._scene = None


def build_prochouse_simulator(config: ProcHouseConfig | None, dataset: Any) -> ProcHouseSimulator:
    """The ``prochouse`` simulator (``plugins.SIMULATORS``) for ``dataset``'s episodes.

    Args:
        config: the ``sim`` config section (``None`` = defaults).
        dataset: the dataset; its scenes are read from ``dataset.scenes_dir``.
    """
    return ProcHouseSimulator(config, scenes_dir=getattr(dataset, "scenes_dir", None))
