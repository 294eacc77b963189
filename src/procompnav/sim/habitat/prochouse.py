"""ProcHouse datasets played by habitat-sim: the same houses and agent, habitat-sim's renderer and navmesh.

``sim.backend=habitat`` on any ProcHouse dataset (``prochouse:val_seen``, a directory written by
``procompnav dataset generate``) builds a :class:`ProcHouseHabitatSimulator`. It loads each
house's ``.glb`` as a habitat-sim stage through the ``<scene>.stage_config.json`` written beside
it (:mod:`procompnav.sim.prochouse.habitat_stage`), with the ProcHouse agent
(``sim.width``, ``sim.hfov_deg``, ``sim.agent_radius``, ...; the ``sim.habitat`` block gives only
``gpu_device_id`` and ``scene_dataset_config``), so the same agents and commands run unchanged.
What differs from the ProcHouse simulator is habitat-sim's: the renderer (its own shading), the
geodesics (a Recast navmesh instead of an 8-connected grid) and the movement (navmesh-constrained
steps with habitat's sliding instead of axis-aligned sliding on the grid). The ground truth the
embedded models read stays the dataset's: the scene graph from ``<scene>.scene.json`` and the
per-pixel instance ids from habitat-sim's semantic sensor on ``<scene>.semantic.glb``.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.errors import SimulatorError
from procompnav.sim.habitat.adapter import HabitatSimulator
from procompnav.sim.habitat.config import HabitatConfig
from procompnav.sim.prochouse.config import ProcHouseConfig
from procompnav.sim.prochouse.habitat_stage import stage_files_problem, write_stage_files
from procompnav.sim.prochouse.house import House
from procompnav.sim.prochouse.navgrid import FLOOR_CLEARANCE
from procompnav.sim.prochouse.scene_io import load_scene
from procompnav.sim.prochouse.simulator import scene_basename
from procompnav.sim.prochouse.topdown import TopDownMap, topdown_map
from procompnav.sim.scenegraph import SceneGraph

__all__ = [
    "NAVMESH_CELL_HEIGHT",
    "START_SNAP_CELLS",
    "ProcHouseHabitatSimulator",
    "habitat_config_of",
    "navmesh_cell_size",
]

logger = logging.getLogger(__name__)

#: Recast's vertical voxel size (m) for ProcHouse houses: fine enough that a climb limit of
#: FLOOR_CLEARANCE (2 cm) is two voxels (habitat's default, 0.2 m, would make it zero)
NAVMESH_CELL_HEIGHT = 0.01
#: a ProcHouse start off the navmesh by at most this many navmesh cells is moved onto it
START_SNAP_CELLS = 1.5


def navmesh_cell_size(agent_radius: float, grid_resolution: float) -> float:
    """The navmesh cell: the largest size <= the grid's that divides the agent radius.

    Recast erodes the walkable area by the radius rounded up to whole cells (0.18 m on 5 cm cells
    erodes 0.20 m); a cell that divides the radius erodes it exactly.
    """
    return agent_radius / math.ceil(agent_radius / grid_resolution - 1e-9)


def habitat_config_of(cfg: ProcHouseConfig) -> HabitatConfig:
    """The habitat-sim settings that play a ProcHouse dataset with the agent of ``cfg``.

    Every agent, camera and task field comes from the ProcHouse section; ``cfg.habitat`` gives
    ``gpu_device_id``, ``scene_dataset_config`` and the target-image fields. The navmesh is
    always rebuilt for the agent (ProcHouse stages carry none).
    """
    h = cfg.habitat or HabitatConfig()
    return HabitatConfig(
        scene_dataset_config=h.scene_dataset_config,
        hfov_deg=cfg.hfov_deg,
        width=cfg.width,
        height=cfg.height,
        camera_height=cfg.camera_height,
        agent_height=cfg.agent_height,
        agent_radius=cfg.agent_radius,
        forward_step=cfg.forward_step,
        turn_angle_deg=cfg.turn_angle,
        depth_min=0.0,
        depth_max=cfg.depth_max,
        allow_sliding=cfg.allow_sliding,
        success_distance=cfg.success_distance,
        distractor_margin=cfg.distractor_margin,
        target_image_size=h.target_image_size,
        outlier_hfov_deg=h.outlier_hfov_deg,
        outlier_pitch_deg=h.outlier_pitch_deg,
        recompute_navmesh=True,
        gpu_device_id=h.gpu_device_id,
    )


class ProcHouseHabitatSimulator(HabitatSimulator):
    """A ProcHouse dataset behind habitat-sim, with the ProcHouse agent and ground truth.

    Args:
        config: the ``sim`` section (``None``: its defaults).
        scenes_dir: the dataset's scenes folder (``<scene>.glb``, ``.scene.json``,
            ``.house.json``, ``.stage_config.json``, ``.semantic.glb``).

    Raises:
        SimulatorError: ``scenes_dir`` is ``None`` (a ProcHouse dataset always has one).
        DependencyNotInstalled: habitat_sim does not import.
    """

    def __init__(self, config: ProcHouseConfig | None, scenes_dir: str | Path | None) -> None:
        if scenes_dir is None:
            raise SimulatorError("a ProcHouse dataset played by habitat-sim needs its scenes folder")
        cfg = config if config is not None else ProcHouseConfig()
        self.prochouse = cfg
        super().__init__(habitat_config_of(cfg), scenes_dir, embodiment=cfg.embodiment, semantic=True)
        self._graphs: dict[str, SceneGraph] = {}
        self._houses: dict[str, House] = {}

    def _scene_path(self, scene_id: str) -> str:
        """``<scenes_dir>/<scene>.glb``, its habitat stage files written first if missing.

        Datasets written before the stage files existed get them here (a pure function of the
        house file); a folder that cannot be written is an error that says how to regenerate.
        """
        name = scene_basename(scene_id)
        glb = self.scenes_dir / f"{name}.glb"
        if not glb.is_file():
            raise SimulatorError(
                f"scene {scene_id!r}: {glb} does not exist; regenerate the dataset (`procompnav dataset generate`)"
            )
        problem = stage_files_problem(self.scenes_dir, name)
        if problem is not None:
            logger.info("scene %s: writing its habitat stage files (%s)", name, problem)
            house = self._house(name)
            try:
                write_stage_files(self.scenes_dir, name, house.boxes, house.box_ids)
            except OSError as exc:
                raise SimulatorError(
                    f"scene {scene_id!r}: {problem}, and it cannot be written ({exc}); regenerate the "
                    "dataset with this version (`procompnav dataset generate`), which writes it"
                ) from exc
        return str(glb)

    def _navmesh_settings(self, ns: Any) -> None:
        """The ProcHouse agent on habitat's navmesh: radius, height, a cell like the grid's, no climbing.

        A box more than ``FLOOR_CLEARANCE`` (2 cm) high blocks the ProcHouse agent; habitat's
        default climb (0.2 m) would let it walk over small objects on the floor. The cell is
        :func:`navmesh_cell_size` (0.045 m for the default 0.18 m radius and 5 cm grid).
        """
        super()._navmesh_settings(ns)
        ns.cell_size = navmesh_cell_size(self.embodiment.agent_radius, self.prochouse.nav_grid_resolution)
        ns.cell_height = NAVMESH_CELL_HEIGHT
        ns.agent_max_climb = FLOOR_CLEARANCE

    def _episode_points(self, episode: Any) -> None:
        """The episode's points, with the start put onto the navmesh surface.

        ProcHouse starts lie on the floor (y = 0); Recast's surface lies up to a voxel
        (``NAVMESH_CELL_HEIGHT``) above it, where habitat-sim puts the agent after its first step:
        starting there keeps that lift out of the path length. A start that the grid calls free
        but that lies within ``START_SNAP_CELLS`` navmesh cells outside the navmesh (Recast marks a
        cell blocked when an obstacle touches any part of it) moves onto its nearest point, which
        is logged; one farther off stays, and reset() reports it.
        """
        super()._episode_points(episode)
        snapped = np.asarray(self._sim.pathfinder.snap_point(self._start.astype(np.float32)), np.float64)
        if not np.isfinite(snapped).all():
            return
        off = float(np.hypot(*(snapped - self._start)[[0, 2]]))
        cell = navmesh_cell_size(self.embodiment.agent_radius, self.prochouse.nav_grid_resolution)
        if off < 1e-3:
            self._start = np.array([self._start[0], snapped[1], self._start[2]])
        elif off <= START_SNAP_CELLS * cell:
            logger.info(
                "episode %s: start moved %.3f m onto the navmesh (habitat-sim's cells are coarser than the grid's)",
                episode.episode_id,
                off,
            )
            self._start = snapped

    def _house(self, name: str) -> House:
        house = self._houses.get(name)
        if house is None:
            house = self._houses[name] = load_scene(self.scenes_dir, name)
        return house

    def _require_scene(self) -> str:
        if self._scene is None:
            raise SimulatorError("no scene loaded: call reset(episode) first")
        return scene_basename(self._scene)

    @property
    def scene_graph(self) -> SceneGraph:
        """The current house's scene graph (after ``reset``): what the oracle user and the offline models read."""
        name = self._require_scene()
        graph = self._graphs.get(name)
        if graph is None:
            graph = self._graphs[name] = self._house(name).scene_graph
        return graph

    @property
    def house(self) -> House:
        """The current house (after ``reset``)."""
        return self._house(self._require_scene())

    def topdown(self, pixels_per_meter: float = 40.0) -> TopDownMap:
        """Top-down RGB map of the current house (from its house file) with its world <-> pixel transform."""
        return topdown_map(self.house, pixels_per_meter)
