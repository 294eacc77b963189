"""Every ProcHouse export carries what habitat-sim needs to load the house upright with its instance ids.

Checked on the written files (no habitat-sim): the ``<scene>.stage_config.json`` beside each
``.glb`` (``"up": [0, 1, 0]``, ``"front": [0, 0, -1]``, found from the name the CoIN
``scene_id`` gives), and the semantic mesh it names, whose triangles are the ``.glb``'s and
whose vertex ids (``_OBJECT_ID``) are the house's instance ids.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from procompnav.cli import main
from procompnav.sim.prochouse.gltf import accessor_array, read_glb
from procompnav.sim.prochouse.habitat_stage import stage_files_problem, write_stage_files
from procompnav.sim.prochouse.scene_io import load_scene, save_scene


def read_semantic(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Positions (N, 3), ids (N,), colours (N, 3) and triangles (M, 3) of the one-mesh semantic GLB."""
    doc, binary = read_glb(path)
    (mesh,) = doc["meshes"]
    prim = mesh["primitives"][0]
    pos = accessor_array(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
    ids = accessor_array(doc, binary, prim["attributes"]["_OBJECT_ID"]).astype(np.int64)
    colors = accessor_array(doc, binary, prim["attributes"]["COLOR_0"])
    faces = accessor_array(doc, binary, prim["indices"]).reshape(-1, 3).astype(np.int64)
    return pos, ids, colors, faces


def glb_triangles(path: Path) -> np.ndarray:
    """Every triangle of a GLB as (T, 3, 3) vertex positions, in file units (y up)."""
    doc, binary = read_glb(path)
    tris = []
    for mesh in doc["meshes"]:
        prim = mesh["primitives"][0]
        pos = accessor_array(doc, binary, prim["attributes"]["POSITION"])
        idx = accessor_array(doc, binary, prim["indices"]).reshape(-1, 3)
        tris.append(pos[idx])
    return np.concatenate(tris).astype(np.float64)


def _sorted_triangles(tris: np.ndarray) -> np.ndarray:
    rounded = np.round(tris, 5).reshape(len(tris), 9)
    return rounded[np.lexsort(rounded.T[::-1])]


def test_dataset_generate_writes_a_stage_config_habitat_finds_from_each_scene_id(tmp_path, capsys):
    out = tmp_path / "ph"
    code = main(
        [
            "dataset",
            "generate",
            "--benchmark",
            "coin",
            "--split",
            "val_seen",
            "--episodes",
            "3",
            "--out",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    scenes = out / "scenes"
    scene_ids = set()
    for content in (out / "val_seen" / "content").glob("*.json.gz"):
        for ep in json.loads(gzip.decompress(content.read_bytes()))["episodes"]:
            scene_ids.add(ep["scene_id"])
    assert scene_ids
    for scene_id in scene_ids:
        # habitat-sim looks for <name>.stage_config.json beside the .glb the scene_id names
        glb = scenes / Path(scene_id).name
        stem = glb.name[: -len(".glb")]
        config = json.loads((scenes / f"{stem}.stage_config.json").read_text(encoding="utf-8"))
        assert config["up"] == [0.0, 1.0, 0.0] and config["front"] == [0.0, 0.0, -1.0]
        assert (scenes / config["render_asset"]) == glb and glb.is_file()
        assert config["semantic_up"] == [0.0, 1.0, 0.0] and config["semantic_front"] == [0.0, 0.0, -1.0]
        assert (scenes / config["semantic_asset"]).is_file()
        assert stage_files_problem(scenes, stem) is None


def test_semantic_mesh_is_the_glb_geometry_with_the_instance_ids(tmp_path, small_house):
    paths = save_scene(small_house, tmp_path)
    pos, ids, colors, faces = read_semantic(paths["semantic"])
    house = small_house
    assert len(pos) == 24 * len(house.boxes)
    np.testing.assert_array_equal(ids, np.repeat(house.box_ids, 24))  # a vertex's id is its box's
    # habitat-sim wants vertex colours on a semantic mesh: one per id (red low byte, green high byte)
    code = np.rint(colors * 255).astype(np.int64)
    np.testing.assert_array_equal(code[:, 0] + 256 * code[:, 1], ids)
    assert set(ids[ids > 0]) == {o.id for o in house.scene_graph.objects}
    np.testing.assert_array_equal(
        _sorted_triangles(pos[faces]), _sorted_triangles(glb_triangles(paths["glb"]))
    )
    # y up, like the glb: the floor's top is at y = 0 and the walls reach up to +y
    assert pos[:, 1].max() == pytest.approx(float(house.boxes[:, 5].max()), abs=1e-5)


def test_a_scene_without_its_stage_files_is_named_and_rewritten_from_the_house(tmp_path, small_house):
    paths = save_scene(small_house, tmp_path)
    name = small_house.scene_id
    written = paths["stage"].read_bytes(), paths["semantic"].read_bytes()
    paths["stage"].unlink()
    assert "stage_config.json is missing" in stage_files_problem(tmp_path, name)
    paths["stage"].write_text(json.dumps({"render_asset": f"{name}.glb", "up": [0, 0, 1]}), encoding="utf-8")
    assert "field 'up'" in stage_files_problem(tmp_path, name)
    paths["semantic"].unlink()
    house = load_scene(tmp_path, name)
    write_stage_files(tmp_path, name, house.boxes, house.box_ids)
    assert (
        paths["stage"].read_bytes(),
        paths["semantic"].read_bytes(),
    ) == written  # a pure function of the house
    assert stage_files_problem(tmp_path, name) is None
