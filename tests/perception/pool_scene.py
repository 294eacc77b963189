"""Analytic test scenes: axis-aligned boxes ray-cast exactly, with OpenCV cameras (sim/types.py)."""

from __future__ import annotations

import math

import numpy as np

from procompnav.sim.types import AgentPose, CameraIntrinsics, Observation


def camera_to_world(x: float, y: float, yaw: float, height: float = 1.0, pitch: float = 0.0) -> np.ndarray:
    """OpenCV camera (x right, y down, z forward) at (x, y, height) looking along ``yaw``, tilted down by ``pitch``."""
    fwd = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), -math.sin(pitch)])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    down = np.cross(fwd, right)
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2] = right, down, fwd
    out[:3, 3] = (x, y, height)
    return out


def ray_cast_boxes(
    boxes: list[tuple[tuple[float, float, float], tuple[float, float, float]]],
    intr: CameraIntrinsics,
    c2w: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact z-depth (0 = miss) and instance ids (box index + 1) of the axis-aligned ``boxes``."""
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    d_cam = np.stack(
        [(u + 0.5 - intr.cx) / intr.fx, (v + 0.5 - intr.cy) / intr.fy, np.ones_like(u, float)], -1
    )
    d = d_cam.reshape(-1, 3) @ c2w[:3, :3].T  # world direction per unit z-depth
    o = c2w[:3, 3]
    depth = np.full(len(d), np.inf)
    ids = np.zeros(len(d), np.int32)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        for k, (lo, hi) in enumerate(boxes):
            t0 = (np.asarray(lo) - o) * inv
            t1 = (np.asarray(hi) - o) * inv
            tnear = np.nanmax(np.minimum(t0, t1), axis=1)
            tfar = np.nanmin(np.maximum(t0, t1), axis=1)
            hit = (tnear <= tfar) & (tnear > 1e-6)
            better = hit & (tnear < depth)
            depth[better] = tnear[better]
            ids[better] = k + 1
    depth[~np.isfinite(depth)] = 0.0
    return depth.reshape(intr.height, intr.width).astype(np.float32), ids.reshape(intr.height, intr.width)


def observe(
    boxes, pose: AgentPose, intr: CameraIntrinsics, step: int = 0, height: float = 1.0, pitch: float = 0.3
):
    """An Observation of ``boxes`` from ``pose``; RGB colours each box by its id."""
    c2w = camera_to_world(pose.x, pose.y, pose.yaw, height, pitch)
    depth, ids = ray_cast_boxes(boxes, intr, c2w)
    palette = np.array(
        [[200, 200, 200]] + [[(37 * k) % 256, (91 * k) % 256, (151 * k) % 256] for k in range(1, 64)]
    )
    rgb = palette[ids].astype(np.uint8)
    return Observation(rgb, depth, pose, c2w, intr, step=step, instance_ids=ids)
