"""A numpy ray caster for axis-aligned boxes: the renderer's test oracle and no-EGL fallback."""

from __future__ import annotations

import numpy as np

from procompnav.sim.prochouse.geometry import shade
from procompnav.sim.types import CameraIntrinsics

__all__ = ["camera_rays", "cast_rays", "raycast_render"]

_NEAR = 1e-6


def camera_rays(camera_to_world: np.ndarray, K: CameraIntrinsics) -> np.ndarray:
    """World-frame ray directions (H, W, 3) with unit optical-axis component (so t = z-depth)."""
    u = (np.arange(K.width) + 0.5 - K.cx) / K.fx
    v = (np.arange(K.height) + 0.5 - K.cy) / K.fy
    cam = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((1, 1))), axis=-1)  # (H, W, 3)
    return cam @ np.asarray(camera_to_world, dtype=np.float64)[:3, :3].T


def _safe_inv(d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-axis 1/d as three contiguous arrays; zero components become huge (parallel rays)."""
    d = np.where(d == 0.0, 1e-300, d)
    return tuple(np.ascontiguousarray(1.0 / d[..., k]) for k in range(3))  # type: ignore[return-value]


def _slab(o, inv, box) -> tuple[np.ndarray, np.ndarray]:
    """Entry distance (inf on a miss) and entry axis of rays ``o + t d`` against one box.

    Args:
        o: three origin components (scalars or arrays broadcasting with ``inv``).
        inv: three arrays, the components of 1/d.
        box: ``[xmin, ymin, zmin, xmax, ymax, zmax]``.
    """
    near, far = [], []
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(3):
            t1 = (box[k] - o[k]) * inv[k]
            t2 = (box[k + 3] - o[k]) * inv[k]
            near.append(np.minimum(t1, t2))
            far.append(np.maximum(t1, t2))
    tmin = np.maximum(np.maximum(near[0], near[1]), near[2])
    tmax = np.minimum(np.minimum(far[0], far[1]), far[2])
    hit = (tmin <= tmax) & (tmin > _NEAR)
    axis = np.where(
        near[0] >= near[1], np.where(near[0] >= near[2], 0, 2), np.where(near[1] >= near[2], 1, 2)
    )
    return np.where(hit, tmin, np.inf), axis


def cast_rays(origins: np.ndarray, dirs: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First hit of many rays against many boxes (brute force; for line-of-sight tests).

    Args:
        origins: (M, 3) or (3,) ray origins.
        dirs: (M, 3) directions (not necessarily unit; ``t`` is in units of ``dirs``).
        boxes: (N, 6) boxes.

    Returns:
        ``t`` (M,) entry distance (inf on a miss) and ``index`` (M,) of the hit box (-1 on a miss).
    """
    d = np.asarray(dirs, dtype=np.float64).reshape(-1, 3)
    o3 = np.broadcast_to(np.asarray(origins, dtype=np.float64), d.shape)
    o = tuple(np.ascontiguousarray(o3[:, k]) for k in range(3))
    inv = _safe_inv(d)
    best = np.full(len(d), np.inf)
    idx = np.full(len(d), -1, dtype=np.int64)
    for i, box in enumerate(np.asarray(boxes, dtype=np.float64).reshape(-1, 6)):
        t, _ = _slab(o, inv, box)
        closer = t < best
        best[closer] = t[closer]
        idx[closer] = i
    return best, idx


_EDGES = np.array(
    [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
)  # 12 box edges
_CLIP_Z = 1e-3


def _clipped_projection(corners: np.ndarray, K: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates bounding a box that crosses the camera plane (clipped at z = 1 mm).

    The clipped box is the convex hull of its corners in front and of its edges' crossings of the
    clip plane; its screen rectangle bounds their projections (clamped to avoid overflow).
    """
    p, q = corners[_EDGES[:, 0]], corners[_EDGES[:, 1]]
    pts = [corners[corners[:, 2] > _CLIP_Z]]
    cross = (p[:, 2] - _CLIP_Z) * (q[:, 2] - _CLIP_Z) < 0
    if cross.any():
        s = ((_CLIP_Z - p[cross, 2]) / (q[cross, 2] - p[cross, 2]))[:, None]
        pts.append(p[cross] + s * (q[cross] - p[cross]))
    pts_all = np.concatenate(pts)
    lim = 1e6
    u = np.clip(K.fx * pts_all[:, 0] / pts_all[:, 2] + K.cx, -lim, lim)
    v = np.clip(K.fy * pts_all[:, 1] / pts_all[:, 2] + K.cy, -lim, lim)
    return u, v


def raycast_render(
    boxes: np.ndarray,
    box_ids: np.ndarray,
    box_colors: np.ndarray,
    camera_to_world: np.ndarray,
    K: CameraIntrinsics,
    depth_max: float = np.inf,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Render RGB, z-depth and instance ids by ray casting, per-box screen rectangles only.

    Args:
        boxes: (N, 6) world boxes.
        box_ids: (N,) instance ids (0 = structure).
        box_colors: (N, 3) uint8 base colours.
        camera_to_world: (4, 4) OpenCV camera axes.
        K: intrinsics.
        depth_max: returns farther than this read depth 0.

    Returns:
        ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 (0 = no return), ``ids`` (H, W) int32.
    """
    c2w = np.asarray(camera_to_world, dtype=np.float64)
    o = c2w[:3, 3]
    d = camera_rays(c2w, K)
    inv = _safe_inv(d)
    H, W = K.height, K.width
    best = np.full((H, W), np.inf)
    which = np.full((H, W), -1, dtype=np.int64)
    axis = np.zeros((H, W), dtype=np.int64)
    w2c = np.linalg.inv(c2w)
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 6)
    corners_sel = np.array([[i, j, k] for i in (0, 3) for j in (1, 4) for k in (2, 5)])
    cam = boxes[:, corners_sel] @ w2c[:3, :3].T + w2c[:3, 3]  # (N, 8, 3) corners in the camera frame
    zmin = cam[..., 2].min(axis=1)
    front = cam[..., 2].min(axis=1) > 1e-3
    with np.errstate(divide="ignore", invalid="ignore"):
        us = K.fx * cam[..., 0] / cam[..., 2] + K.cx
        vs = K.fy * cam[..., 1] / cam[..., 2] + K.cy
    # boxes crossing the camera plane first (full screen), then front-to-back so occluded boxes are skipped
    order = np.lexsort((zmin, front))
    for n in order:
        if cam[n, :, 2].max() <= 0:
            continue
        if front[n]:
            pu, pv = us[n], vs[n]
        else:
            pu, pv = _clipped_projection(cam[n], K)
            if pu.size == 0:  # entirely within 1 mm of the camera plane
                continue
        u0, u1 = max(0, int(np.floor(pu.min())) - 1), min(W, int(np.ceil(pu.max())) + 1)
        v0, v1 = max(0, int(np.floor(pv.min())) - 1), min(H, int(np.ceil(pv.max())) + 1)
        if u0 >= u1 or v0 >= v1 or (front[n] and best[v0:v1, u0:u1].max() < zmin[n]):
            continue
        t, ax = _slab(o, tuple(c[v0:v1, u0:u1] for c in inv), boxes[n])
        sub = best[v0:v1, u0:u1]
        closer = t < sub
        sub[closer] = t[closer]
        which[v0:v1, u0:u1][closer] = n
        axis[v0:v1, u0:u1][closer] = ax[closer]
    hit = which >= 0
    ids = np.where(hit, np.asarray(box_ids)[np.maximum(which, 0)], 0).astype(np.int32)
    normal = np.zeros((H, W, 3))
    sign = -np.sign(np.take_along_axis(d, axis[..., None], axis=-1)[..., 0])  # the face looks back at the ray
    np.put_along_axis(normal, axis[..., None], sign[..., None], axis=-1)
    rgb = shade(np.asarray(box_colors)[np.maximum(which, 0)], normal)
    rgb[~hit] = 0
    depth = np.where(hit & (best <= depth_max), best, 0.0).astype(np.float32)
    return rgb, depth, ids
