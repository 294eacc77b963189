"""Array and matrix helpers on top of :mod:`procompnav.sim.frames` for the habitat adapter.

:mod:`procompnav.sim.frames` defines the conventions (habitat (x, y, z) y-up = world (x, -z, y)
z-up; world yaw = habitat rotation about +Y by ``yaw - pi/2``; quaternions ``[x, y, z, w]``).
This module adds what the adapter needs beyond single points: (N, 3) conversions, rotation
matrices, and the OpenCV camera-to-world matrix of a habitat sensor (habitat cameras look along
their local -Z with +Y up; OpenCV axes are habitat camera axes times diag(1, -1, -1)).
Pure numpy: it works without habitat-sim.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from procompnav.sim.frames import habitat_quat_to_yaw_pitch, yaw_pitch_to_habitat_quat

__all__ = [
    "HAB_FROM_WORLD",
    "WORLD_FROM_HAB",
    "camera_to_world_from_habitat",
    "habitat_quat_from_yaw_pitch",
    "habitat_to_world",
    "quat_to_matrix",
    "world_to_habitat",
    "yaw_from_habitat_quat",
]

# world (z up) <- habitat (y up): (hx, hy, hz) -> (hx, -hz, hy); a proper rotation.
WORLD_FROM_HAB = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
HAB_FROM_WORLD = WORLD_FROM_HAB.T
_CV_FROM_HAB_CAM = np.diag([1.0, -1.0, -1.0])  # OpenCV camera axes in habitat camera axes


def world_to_habitat(p: Sequence[float] | np.ndarray) -> np.ndarray:
    """World (x, y, z) z-up -> habitat (x, z, -y) y-up, for (3,) or (N, 3) arrays."""
    return np.asarray(p, dtype=np.float64) @ HAB_FROM_WORLD.T


def habitat_to_world(p: Sequence[float] | np.ndarray) -> np.ndarray:
    """Habitat (hx, hy, hz) y-up -> world (hx, -hz, hy) z-up, for (3,) or (N, 3) arrays."""
    return np.asarray(p, dtype=np.float64) @ WORLD_FROM_HAB.T


def quat_to_matrix(q: Sequence[float]) -> np.ndarray:
    """3x3 rotation matrix of the quaternion ``[x, y, z, w]`` (normalised first)."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        raise ValueError("zero quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def habitat_quat_from_yaw_pitch(yaw: float, pitch: float = 0.0) -> np.ndarray:
    """Habitat rotation ``[x, y, z, w]`` of world heading ``yaw`` and ``pitch`` (rad, up > 0)."""
    return np.asarray(yaw_pitch_to_habitat_quat(yaw, pitch), dtype=np.float64)


def yaw_from_habitat_quat(q: Sequence[float]) -> float:
    """World heading in [0, 2 pi) of a habitat rotation ``[x, y, z, w]``."""
    return habitat_quat_to_yaw_pitch(q)[0]


def camera_to_world_from_habitat(position: Sequence[float], q: Sequence[float]) -> np.ndarray:
    """4x4 world camera-to-world (OpenCV axes) of a habitat sensor at ``position`` with rotation ``q``."""
    m = np.eye(4)
    m[:3, :3] = WORLD_FROM_HAB @ quat_to_matrix(q) @ _CV_FROM_HAB_CAM
    m[:3, 3] = habitat_to_world(position)
    return m
