"""Habitat frame helpers agree with sim.frames, ProcHouse's GLB axes and its camera convention."""

from __future__ import annotations

import math

import numpy as np
import pytest

from procompnav.sim import frames
from procompnav.sim.habitat.frames import (
    camera_to_world_from_habitat,
    habitat_quat_from_yaw_pitch,
    habitat_to_world,
    quat_to_matrix,
    world_to_habitat,
    yaw_from_habitat_quat,
)

POINTS = np.random.default_rng(0).normal(size=(20, 3)) * 5.0


def test_array_conversions_round_trip_and_match_sim_frames():
    hab = world_to_habitat(POINTS)
    np.testing.assert_allclose(habitat_to_world(hab), POINTS)
    for p, h in zip(POINTS, hab, strict=True):
        np.testing.assert_allclose(h, frames.world_to_habitat(p), atol=1e-12)


def test_world_to_habitat_matches_prochouse_glb_axes():
    gltf = pytest.importorskip("procompnav.sim.prochouse.gltf")
    np.testing.assert_allclose(world_to_habitat(POINTS), gltf._to_yup(POINTS))


def test_identity_rotation_looks_along_world_plus_y():
    assert yaw_from_habitat_quat([0.0, 0.0, 0.0, 1.0]) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("yaw", [0.0, 0.7, 2.0, 3.5, 5.9])
@pytest.mark.parametrize("pitch", [0.0, -0.1047, 0.3])
def test_camera_matrix_matches_the_prochouse_camera(yaw, pitch):
    render = pytest.importorskip("procompnav.sim.prochouse.render")
    position_world = np.array([1.5, -2.0, 1.31])
    q = habitat_quat_from_yaw_pitch(yaw, pitch)
    ours = camera_to_world_from_habitat(world_to_habitat(position_world), q)
    np.testing.assert_allclose(ours, render.camera_to_world(position_world, yaw, pitch), atol=1e-9)
    assert yaw_from_habitat_quat(q) == pytest.approx(yaw % (2 * math.pi))


def test_quat_to_matrix_is_a_rotation():
    r = quat_to_matrix([0.1, 0.7, -0.2, 0.6])
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        quat_to_matrix([0, 0, 0, 0])
