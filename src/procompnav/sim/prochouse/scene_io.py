"""Saving and loading ProcHouse scenes: ``<scene>.glb``, ``<scene>.scene.json``, ``<scene>.house.json``.

Beside the ``.glb`` go the two files habitat-sim needs to load it upright with instance ids
(:mod:`procompnav.sim.prochouse.habitat_stage`): ``<scene>.stage_config.json`` and
``<scene>.semantic.glb``.
"""

from __future__ import annotations

from pathlib import Path

from procompnav.errors import DatasetError
from procompnav.sim.prochouse.gltf import write_glb
from procompnav.sim.prochouse.habitat_stage import SEMANTIC_SUFFIX, STAGE_SUFFIX, write_stage_files
from procompnav.sim.prochouse.house import House
from procompnav.sim.scenegraph import SceneGraph

__all__ = ["load_scene", "save_scene", "scene_files"]


def scene_files(directory: str | Path, scene_id: str) -> dict[str, Path]:
    """The file paths of ``scene_id`` in ``directory``: ``glb``, ``scene``, ``house``, ``stage``, ``semantic``."""
    d = Path(directory)
    return {
        "glb": d / f"{scene_id}.glb",
        "scene": d / f"{scene_id}.scene.json",
        "house": d / f"{scene_id}.house.json",
        "stage": d / f"{scene_id}{STAGE_SUFFIX}",
        "semantic": d / f"{scene_id}{SEMANTIC_SUFFIX}",
    }


def save_scene(house: House, directory: str | Path) -> dict[str, Path]:
    """Write the house as GLB (one mesh per object, y-up), scene graph JSON, house JSON and habitat stage files.

    The habitat stage files are the stage config (``"up": [0, 1, 0]``, ``"front": [0, 0, -1]``)
    and the semantic mesh habitat-sim reads beside the ``.glb``. The files are a pure function
    of the house: the same seed gives byte-identical files.

    Returns:
        The written paths by kind (``glb``, ``scene``, ``house``, ``stage``, ``semantic``).
    """
    paths = scene_files(directory, house.scene_id)
    paths["glb"].parent.mkdir(parents=True, exist_ok=True)
    meshes = [("structure", house.boxes[house.box_ids == 0], house.box_colors[house.box_ids == 0])]
    for obj in house.scene_graph.objects:
        sel = house.box_ids == obj.id
        meshes.append(
            (f"obj_{obj.id}_{obj.category.replace(' ', '_')}", house.boxes[sel], house.box_colors[sel])
        )
    write_glb(paths["glb"], meshes, generator="procompnav ProcHouse")
    write_stage_files(paths["glb"].parent, house.scene_id, house.boxes, house.box_ids)
    house.scene_graph.save(paths["scene"])
    house.save_json(paths["house"])
    return paths


def load_scene(directory: str | Path, scene_id: str) -> House:
    """Load a house written by :func:`save_scene` (from its house and scene-graph JSON).

    Raises:
        DatasetError: a file is missing, truncated or malformed.
    """
    paths = scene_files(directory, scene_id)
    for kind in ("scene", "house"):
        if not paths[kind].is_file():
            what = "house file" if kind == "house" else "scene graph"
            raise DatasetError(
                f"{paths[kind]}: {what} of scene {scene_id!r} is missing; regenerate the dataset "
                "(`procompnav dataset generate`) or restore its scenes directory"
            )
    return House.load_json(paths["house"], SceneGraph.load(paths["scene"]))
