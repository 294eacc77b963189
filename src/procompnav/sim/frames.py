"""Frame conversions between the z-up world frame and habitat's / glTF's y-up frame.

World (ours): right-handed, z up, yaw counter-clockwise from +x. Habitat: right-handed, y up, the
agent looks along -z at identity rotation. A world point (x, y, z) is the habitat point
(x, z, -y); a world heading ``yaw`` is a rotation about habitat +Y by ``yaw - pi/2``, written as a
quaternion ``[x, y, z, w]`` (habitat / CoIN-Bench order).

Example:
    >>> world_to_habitat((1.0, 2.0, 0.5))
    (1.0, 0.5, -2.0)
    >>> habitat_to_world(world_to_habitat((1.0, 2.0, 0.5)))
    (1.0, 2.0, 0.5)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = [
    "habitat_quat_to_yaw_pitch",
    "habitat_to_world",
    "quat_rotate",
    "world_to_habitat",
    "yaw_pitch_to_habitat_quat",
    "yaw_to_habitat_quat",
]


def world_to_habitat(p: Sequence[float]) -> tuple[float, float, float]:
    """World (x, y, z) z-up -> habitat (x, z, -y) y-up."""
    x, y, z = (float(v) for v in p)
    return (x, z, -y if y != 0 else 0.0)


def habitat_to_world(p: Sequence[float]) -> tuple[float, float, float]:
    """Habitat (x, y, z) y-up -> world (x, -z, y) z-up."""
    x, y, z = (float(v) for v in p)
    return (x, -z if z != 0 else 0.0, y)


def _quat_mul(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def quat_rotate(q: Sequence[float], v: Sequence[float]) -> tuple[float, float, float]:
    """Rotate vector ``v`` by unit quaternion ``q`` = [x, y, z, w]."""
    n = math.sqrt(sum(c * c for c in q)) or 1.0
    q = tuple(c / n for c in q)
    r = _quat_mul(_quat_mul(q, (v[0], v[1], v[2], 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return (r[0], r[1], r[2])


def yaw_to_habitat_quat(yaw: float) -> list[float]:
    """World heading (rad, CCW from +x) -> habitat rotation quaternion [x, y, z, w] about +Y."""
    theta = yaw - math.pi / 2
    return [0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)]


def yaw_pitch_to_habitat_quat(yaw: float, pitch: float) -> list[float]:
    """Camera heading and pitch (rad, positive up) -> habitat quaternion [x, y, z, w].

    The rotation is the heading about +Y applied after the pitch about the camera's +X.
    """
    qy = yaw_to_habitat_quat(yaw)
    qx = (math.sin(pitch / 2), 0.0, 0.0, math.cos(pitch / 2))
    return list(_quat_mul(qy, qx))


def habitat_quat_to_yaw_pitch(q: Sequence[float]) -> tuple[float, float]:
    """Habitat quaternion [x, y, z, w] -> (world yaw, pitch) from where it points habitat's -Z."""
    fx, fy, fz = quat_rotate(q, (0.0, 0.0, -1.0))
    wx, wy, wz = habitat_to_world((fx, fy, fz))
    yaw = math.atan2(wy, wx) % (2 * math.pi)
    pitch = math.atan2(wz, math.hypot(wx, wy))
    return yaw, pitch
