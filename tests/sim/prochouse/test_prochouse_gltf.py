"""The GLB writer produces valid glTF 2.0 that carries the house geometry (y-up)."""

from __future__ import annotations

import numpy as np

from procompnav.sim.prochouse.geometry import box_mesh
from procompnav.sim.prochouse.gltf import accessor_array, read_glb
from procompnav.sim.prochouse.scene_io import save_scene


def test_glb_is_valid_and_matches_boxes(tmp_path, small_house):
    paths = save_scene(small_house, tmp_path)
    doc, binary = read_glb(paths["glb"])  # checks header, chunk lengths, view bounds
    assert doc["asset"]["version"] == "2.0"
    assert len(doc["nodes"]) == len(small_house.scene_graph.objects) + 1
    assert doc["buffers"][0]["byteLength"] == len(binary)
    for mesh in doc["meshes"]:
        prim = mesh["primitives"][0]
        pos = accessor_array(doc, binary, prim["attributes"]["POSITION"])
        acc = doc["accessors"][prim["attributes"]["POSITION"]]
        np.testing.assert_allclose(pos.min(0), acc["min"], atol=1e-6)
        np.testing.assert_allclose(pos.max(0), acc["max"], atol=1e-6)
        idx = accessor_array(doc, binary, prim["indices"])
        assert idx.max() < len(pos) and len(idx) % 3 == 0
        assert accessor_array(doc, binary, prim["attributes"]["COLOR_0"]).shape == (len(pos), 3)
    # an object's mesh spans its scene-graph box, converted to y-up (x, z, -y)
    obj = small_house.scene_graph.objects[0]
    name = f"obj_{obj.id}_{obj.category.replace(' ', '_')}"
    mesh = next(m for m in doc["meshes"] if m["name"] == name)
    pos = accessor_array(doc, binary, mesh["primitives"][0]["attributes"]["POSITION"])
    lo, hi = np.array(obj.bbox_min), np.array(obj.bbox_max)
    np.testing.assert_allclose(pos.min(0), [lo[0], lo[2], -hi[1]], atol=1e-5)
    np.testing.assert_allclose(pos.max(0), [hi[0], hi[2], -lo[1]], atol=1e-5)


def test_box_triangles_wind_counter_clockwise_outwards():
    pos, nrm, idx = box_mesh(np.array([[0.0, 1.0, 2.0, 1.5, 2.0, 2.5]]))
    tri = pos[idx.reshape(-1, 3)]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", n, nrm[idx.reshape(-1, 3)[:, 0]]) > 0)
