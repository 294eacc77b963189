"""Analytic box worlds for navigation tests: per-pixel ray/box intersection depth and a tiny stepping simulator."""

from __future__ import annotations

import math

import numpy as np

from procompnav.sim.types import Action, AgentPose, CameraIntrinsics, Observation

WALL = 0.1


def room_boxes(
    w: float, d: float, h: float = 2.5, extra: list[tuple[float, ...]] | None = None
) -> np.ndarray:
    """Boxes (B, 6) (x0, y0, z0, x1, y1, z1) of a closed w x d room with its interior at [0, w] x [0, d]."""
    b = [
        (-WALL, -WALL, 0.0, w + WALL, 0.0, h),
        (-WALL, d, 0.0, w + WALL, d + WALL, h),
        (-WALL, 0.0, 0.0, 0.0, d, h),
        (w, 0.0, 0.0, w + WALL, d, h),
    ]
    return np.array(b + list(extra or []), dtype=np.float64)


def camera_to_world(x: float, y: float, yaw: float, height: float) -> np.ndarray:
    """OpenCV camera axes (x right, y down, z forward), z-up world, horizontal optical axis."""
    f = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    r = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    dn = np.array([0.0, 0.0, -1.0])
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = r, dn, f
    m[:3, 3] = (x, y, height)
    return m


def render_depth(boxes: np.ndarray, c2w: np.ndarray, intr: CameraIntrinsics, far: float = 10.0) -> np.ndarray:
    """z-depth (H, W) float32 of the boxes plus the floor z = 0; 0 beyond ``far``."""
    u = np.arange(intr.width) + 0.5
    v = np.arange(intr.height) + 0.5
    uu, vv = np.meshgrid(u, v)
    cam = np.stack([(uu - intr.cx) / intr.fx, (vv - intr.cy) / intr.fy, np.ones_like(uu)], axis=-1)
    dirs = cam.reshape(-1, 3) @ c2w[:3, :3].T  # world direction per unit z-depth
    o = c2w[:3, 3]
    t_best = np.full(dirs.shape[0], np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        for b in boxes:
            t1 = (b[:3] - o) * inv
            t2 = (b[3:] - o) * inv
            tmin = np.nanmax(np.minimum(t1, t2), axis=1)
            tmax = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (tmax >= np.maximum(tmin, 0.0)) & (tmin > 0)
            t_best = np.where(hit & (tmin < t_best), tmin, t_best)
        tf = np.where(dirs[:, 2] < 0, -o[2] / dirs[:, 2], np.inf)
    t_best = np.minimum(t_best, tf)
    depth = np.where(t_best <= far, t_best, 0.0).reshape(intr.height, intr.width)
    return depth.astype(np.float32)


def footprint_distance(boxes: np.ndarray, xy: np.ndarray, max_z: float = 1.5) -> np.ndarray:
    """Distance (N,) from points (N, 2) to the nearest box footprint whose bottom is below ``max_z``."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    best = np.full(xy.shape[0], np.inf)
    for b in boxes:
        if b[2] >= max_z:
            continue
        dx = np.maximum(np.maximum(b[0] - xy[:, 0], 0.0), xy[:, 0] - b[3])
        dy = np.maximum(np.maximum(b[1] - xy[:, 1], 0.0), xy[:, 1] - b[4])
        best = np.minimum(best, np.hypot(dx, dy))
    return best


class BoxSim:
    """A discrete-action agent in a box world (habitat-like: 0.25 m forward, 30° turns, no sliding)."""

    def __init__(
        self,
        boxes: np.ndarray,
        width: int = 96,
        height: int = 96,
        hfov: float = 79.0,
        cam_height: float = 1.31,
        radius: float = 0.17,
        forward: float = 0.25,
        turn: float = 30.0,
    ):
        self.boxes = boxes
        self.intr = CameraIntrinsics.from_hfov(width, height, hfov)
        self.cam_height, self.radius, self.forward, self.turn = (
            cam_height,
            radius,
            forward,
            math.radians(turn),
        )
        self.collisions = 0

    def reset(self, x: float, y: float, yaw: float) -> Observation:
        self.x, self.y, self.yaw, self.steps = x, y, yaw, 0
        self.collisions = 0
        return self._obs(False)

    def free(self, x: float, y: float) -> bool:
        return bool(footprint_distance(self.boxes, np.array([[x, y]]))[0] >= self.radius)

    def step(self, action: Action) -> Observation:
        collided = False
        if action == Action.MOVE_FORWARD:
            nx, ny = self.x + self.forward * math.cos(self.yaw), self.y + self.forward * math.sin(self.yaw)
            # Check the swept segment at a few points.
            ok = all(self.free(self.x + f * (nx - self.x), self.y + f * (ny - self.y)) for f in (0.5, 1.0))
            if ok:
                self.x, self.y = nx, ny
            else:
                collided = True
                self.collisions += 1
        elif action == Action.TURN_LEFT:
            self.yaw += self.turn
        elif action == Action.TURN_RIGHT:
            self.yaw -= self.turn
        self.yaw = (self.yaw + math.pi) % (2 * math.pi) - math.pi
        self.steps += 1
        return self._obs(collided)

    def _obs(self, collided: bool) -> Observation:
        c2w = camera_to_world(self.x, self.y, self.yaw, self.cam_height)
        depth = render_depth(self.boxes, c2w, self.intr)
        rgb = np.zeros((self.intr.height, self.intr.width, 3), dtype=np.uint8)
        return Observation(
            rgb=rgb,
            depth=depth,
            pose=AgentPose(self.x, self.y, self.yaw),
            camera_to_world=c2w,
            intrinsics=self.intr,
            step=self.steps,
            collided=collided,
        )
