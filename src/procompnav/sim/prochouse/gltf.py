"""A minimal glTF 2.0 binary (GLB) writer and reader for box scenes (numpy + struct, no dependency)."""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.errors import DatasetError
from procompnav.sim.prochouse.geometry import box_mesh

__all__ = ["OBJECT_ID_ATTRIBUTE", "accessor_array", "read_glb", "write_glb"]

_MAGIC, _VERSION = 0x46546C67, 2  # "glTF"
_JSON, _BIN = 0x4E4F534A, 0x004E4942  # chunk types "JSON", "BIN\0"
_FLOAT, _UINT = 5126, 5125  # accessor componentType
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963


def _to_yup(v: np.ndarray) -> np.ndarray:
    """World z-up (x, y, z) -> glTF y-up (x, z, -y) (a proper rotation, so windings survive)."""
    return np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1)


#: the vertex attribute of per-vertex instance ids (magnum's GltfImporter reads it as ObjectId)
OBJECT_ID_ATTRIBUTE = "_OBJECT_ID"


def write_glb(
    path: str | Path,
    meshes: list[tuple[str, np.ndarray, np.ndarray]],
    generator: str = "procompnav",
    object_ids: list[np.ndarray] | None = None,
) -> None:
    """Write meshes of boxes as one GLB file, one node and mesh per entry, per-vertex colours.

    Args:
        path: output ``.glb`` path.
        meshes: ``(name, boxes (K, 6) z-up world, colors (K, 3) uint8)`` per mesh.
        generator: the ``asset.generator`` string.
        object_ids: per mesh, the (K,) instance id of each box, written as the unsigned-int
            vertex attribute ``_OBJECT_ID`` (glTF's prefix for application attributes); ``None``: none.
    """
    blob = bytearray()
    views: list[dict[str, Any]] = []
    accessors: list[dict[str, Any]] = []
    gl_meshes: list[dict[str, Any]] = []

    def add(data: np.ndarray, kind: str, ctype: int, target: int, minmax: bool) -> int:
        while len(blob) % 4:
            blob.append(0)
        raw = np.ascontiguousarray(data).tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw), "target": target})
        blob.extend(raw)
        acc: dict[str, Any] = {
            "bufferView": len(views) - 1,
            "componentType": ctype,
            "count": int(len(data)),
            "type": kind,
        }
        if minmax:
            acc["min"] = [float(v) for v in data.min(axis=0)]
            acc["max"] = [float(v) for v in data.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    for k, (name, boxes, colors) in enumerate(meshes):
        pos, nrm, idx = box_mesh(boxes)
        col = np.repeat(np.asarray(colors, dtype=np.float32).reshape(-1, 3) / 255.0, 24, axis=0)
        # glTF COLOR_0 is linear; the stored sRGB-like values give the intended look in most viewers
        attrs = {
            "POSITION": add(_to_yup(pos).astype(np.float32), "VEC3", _FLOAT, _ARRAY_BUFFER, True),
            "NORMAL": add(_to_yup(nrm).astype(np.float32), "VEC3", _FLOAT, _ARRAY_BUFFER, False),
            "COLOR_0": add(col.astype(np.float32), "VEC3", _FLOAT, _ARRAY_BUFFER, False),
        }
        if object_ids is not None:
            ids = np.repeat(np.asarray(object_ids[k], dtype=np.uint32).reshape(-1), 24)
            attrs[OBJECT_ID_ATTRIBUTE] = add(ids, "SCALAR", _UINT, _ARRAY_BUFFER, False)
        ind = add(idx.astype(np.uint32), "SCALAR", _UINT, _ELEMENT_ARRAY_BUFFER, False)
        gl_meshes.append(
            {"name": name, "primitives": [{"attributes": attrs, "indices": ind, "material": 0, "mode": 4}]}
        )
    while len(blob) % 4:
        blob.append(0)
    doc = {
        "asset": {"version": "2.0", "generator": generator},
        "scene": 0,
        "scenes": [{"nodes": list(range(len(gl_meshes)))}],
        "nodes": [{"mesh": i, "name": m["name"]} for i, m in enumerate(gl_meshes)],
        "meshes": gl_meshes,
        "materials": [
            {
                "name": "vertex_color",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [1, 1, 1, 1],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                },
            }
        ],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    js = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + 8 + len(blob)
    out = struct.pack("<III", _MAGIC, _VERSION, total) + struct.pack("<II", len(js), _JSON) + js
    out += struct.pack("<II", len(blob), _BIN) + bytes(blob)
    Path(path).write_bytes(out)


def read_glb(path: str | Path) -> tuple[dict[str, Any], bytes]:
    """Parse and check a GLB file: header, chunk lengths, buffer views inside the BIN chunk.

    Returns:
        ``(json_document, bin_chunk)``.

    Raises:
        DatasetError: the file is not a valid GLB 2.0 (the message says which check failed).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise DatasetError(f"cannot read {path}: {exc.strerror}") from exc
    if len(data) < 20:
        raise DatasetError(f"{path}: too short for a GLB header")
    magic, version, total = struct.unpack_from("<III", data, 0)
    if magic != _MAGIC or version != 2 or total != len(data):
        raise DatasetError(
            f"{path}: bad GLB header (magic {magic:#x}, version {version}, length {total} vs {len(data)})"
        )
    jlen, jtype = struct.unpack_from("<II", data, 12)
    if jtype != _JSON or 20 + jlen > len(data) or jlen % 4:
        raise DatasetError(f"{path}: bad JSON chunk")
    doc = json.loads(data[20 : 20 + jlen].decode("utf-8"))
    off = 20 + jlen
    blen, btype = struct.unpack_from("<II", data, off)
    if btype != _BIN or off + 8 + blen != len(data) or blen % 4:
        raise DatasetError(f"{path}: bad BIN chunk")
    binary = data[off + 8 : off + 8 + blen]
    if doc["buffers"][0]["byteLength"] > blen:
        raise DatasetError(f"{path}: buffer 0 longer than the BIN chunk")
    for i, v in enumerate(doc["bufferViews"]):
        if v["byteOffset"] + v["byteLength"] > doc["buffers"][0]["byteLength"] or v["byteOffset"] % 4:
            raise DatasetError(f"{path}: bufferViews[{i}] outside buffer 0 or misaligned")
    return doc, binary


def accessor_array(doc: dict[str, Any], binary: bytes, index: int) -> np.ndarray:
    """The data of accessor ``index`` of a document read by :func:`read_glb`."""
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc["type"]]
    dtype = {_FLOAT: np.float32, _UINT: np.uint32}[acc["componentType"]]
    arr = np.frombuffer(binary, dtype=dtype, count=acc["count"] * width, offset=view["byteOffset"])
    return arr.reshape(acc["count"], width) if width > 1 else arr
