"""World z-up <-> habitat y-up conversions and heading quaternions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from procompnav.sim import frames


@pytest.mark.parametrize("p", [(0.0, 0.0, 0.0), (1.0, 2.0, 3.0), (-4.5, 0.25, 1.31)])
def test_point_round_trips(p):
    assert frames.habitat_to_world(frames.world_to_habitat(p)) == pytest.approx(p)
    x, y, z = p
    assert frames.world_to_habitat(p) == pytest.approx((x, z, -y))


@pytest.mark.parametrize("yaw", np.linspace(0, 2 * math.pi, 9)[:-1])
@pytest.mark.parametrize("pitch", [0.0, -0.3, 0.2])
def test_yaw_pitch_round_trips(yaw, pitch):
    q = frames.yaw_pitch_to_habitat_quat(yaw, pitch)
    assert sum(c * c for c in q) == pytest.approx(1.0)
    y2, p2 = frames.habitat_quat_to_yaw_pitch(q)
    assert math.cos(y2 - yaw) == pytest.approx(1.0) and p2 == pytest.approx(pitch)


def test_identity_quaternion_faces_habitat_minus_z_which_is_world_plus_y():
    yaw, pitch = frames.habitat_quat_to_yaw_pitch([0.0, 0.0, 0.0, 1.0])
    assert yaw == pytest.approx(math.pi / 2) and pitch == pytest.approx(0.0)
    assert frames.habitat_to_world((0.0, 0.0, -1.0)) == pytest.approx((0.0, 1.0, 0.0))


def test_heading_quaternion_rotates_forward_onto_the_world_heading():
    for yaw in (0.0, 1.0, 2.5, 4.0):
        f = frames.quat_rotate(frames.yaw_to_habitat_quat(yaw), (0.0, 0.0, -1.0))
        assert frames.habitat_to_world(f) == pytest.approx((math.cos(yaw), math.sin(yaw), 0.0), abs=1e-12)
