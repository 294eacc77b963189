"""What habitat-sim needs beside a ProcHouse ``.glb`` to load the house as an upright stage.

habitat-sim reads a bare ``.glb`` z-up (the Matterport convention), so a y-up glTF house would
lie on its side: depth all 0, an infinite geodesic distance, no error. A stage config named
``<scene>.stage_config.json`` beside the file, with ``"up": [0, 1, 0]`` and ``"front": [0, 0, -1]``,
loads it upright, also when ``scene_id`` names the ``.glb`` itself (habitat-sim finds the config by
the asset's name). The same config names a semantic mesh, ``<scene>.semantic.glb``: the house's
boxes (y-up, like the ``.glb``) with each vertex's ``_OBJECT_ID`` = the instance id of its box
(0 = structure), so habitat-sim's semantic sensor yields the same per-pixel instance ids as the
ProcHouse renderer (the rig's habitat-sim 0.2.2 rendered a PLY semantic mesh as all 0, with or
without its ``object_id``). Plain files, written with the scene (:func:`save_scene`); no habitat-sim needed.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.sim.prochouse.gltf import write_glb

__all__ = [
    "SEMANTIC_SUFFIX",
    "STAGE_SUFFIX",
    "UP",
    "FRONT",
    "stage_config",
    "stage_files_problem",
    "write_semantic_glb",
    "write_stage_files",
]

STAGE_SUFFIX = ".stage_config.json"
SEMANTIC_SUFFIX = ".semantic.glb"
#: glTF's frame: y up, -z forward (glTF 2.0 spec, "Coordinate System and Units")
UP = (0.0, 1.0, 0.0)
FRONT = (0.0, 0.0, -1.0)


def stage_config(scene_id: str) -> dict[str, Any]:
    """The habitat-sim stage config of scene ``scene_id`` (files named relative to the config)."""
    return {
        "render_asset": f"{scene_id}.glb",
        "up": list(UP),
        "front": list(FRONT),
        "semantic_asset": f"{scene_id}{SEMANTIC_SUFFIX}",
        "semantic_up": list(UP),
        "semantic_front": list(FRONT),
        "units_to_meters": 1.0,
    }


def _bytes_json(doc: dict[str, Any]) -> bytes:
    return (json.dumps(doc, indent=1, sort_keys=True) + "\n").encode("utf-8")


def write_semantic_glb(path: str | Path, boxes: np.ndarray, box_ids: np.ndarray) -> None:
    """The semantic mesh: ``boxes`` (z-up world, (N, 6)) as one y-up GLB mesh with per-vertex instance ids.

    The ids go into the ``_OBJECT_ID`` vertex attribute (magnum's GltfImporter reads it as the
    mesh's object ids; habitat-sim then renders them on its semantic sensor). habitat-sim also
    requires vertex colours on a semantic mesh; these encode the id (red = low byte, green = high
    byte), one colour per id. Ids must fit 16 bits (habitat-sim stores them so).
    """
    ids = np.asarray(box_ids, dtype=np.int64).reshape(-1)
    if len(ids) and (ids.min() < 0 or ids.max() > 65535):
        raise ValueError(f"instance ids must lie in [0, 65535] for habitat-sim, got {ids.min()}..{ids.max()}")
    colors = np.stack([ids & 0xFF, ids >> 8, np.zeros_like(ids)], axis=1).astype(np.uint8)
    write_glb(path, [("semantic", boxes, colors)], "procompnav ProcHouse semantic mesh", object_ids=[ids])


def write_stage_files(
    directory: str | Path, scene_id: str, boxes: np.ndarray, box_ids: np.ndarray
) -> dict[str, Path]:
    """Write ``<scene_id>.stage_config.json`` and ``<scene_id>.semantic.glb`` into ``directory``.

    Returns:
        The paths by kind (``stage``, ``semantic``).
    """
    d = Path(directory)
    paths = {"stage": d / f"{scene_id}{STAGE_SUFFIX}", "semantic": d / f"{scene_id}{SEMANTIC_SUFFIX}"}
    write_semantic_glb(paths["semantic"], boxes, box_ids)
    paths["stage"].write_bytes(_bytes_json(stage_config(scene_id)))
    return paths


def stage_files_problem(directory: str | Path, scene_id: str) -> str | None:
    """What keeps habitat-sim from loading ``scene_id`` upright with its ids, or ``None`` if nothing.

    Checks that the stage config is there, is JSON, names the scene's ``.glb`` and semantic mesh
    and carries :data:`UP` / :data:`FRONT`, and that both named files exist.
    """
    d = Path(directory)
    path = d / f"{scene_id}{STAGE_SUFFIX}"
    if not path.is_file():
        return f"{path} is missing"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        return f"{path}: not readable JSON ({exc})"
    want = stage_config(scene_id)
    if not isinstance(doc, dict):
        return f"{path}: not a JSON object"
    for key in ("up", "front", "semantic_up", "semantic_front", "render_asset", "semantic_asset"):
        if doc.get(key) != want[key]:
            return f"{path}: field '{key}' is {doc.get(key)!r}, expected {want[key]!r}"
    for key in ("render_asset", "semantic_asset"):
        if not (d / doc[key]).is_file():
            return f"{path}: field '{key}' names {d / doc[key]}, which is missing"
    return None
