"""The adapter's own logic (state, frames, metrics, target camera) against a scripted habitat_sim stand-in.

This checks ProCompNav's side of the seam only: the stand-in (``habitat_fakes``) mimics the few habitat-sim
calls the adapter makes (flat floor, Euclidean "geodesic", a 2-D kinematic agent). Whether real
habitat-sim behaves so is checked by ``test_habitat_adapter.py`` where habitat_sim is installed.
"""

from __future__ import annotations

import dataclasses
import math
import pickle
import sys

import numpy as np
import pytest
from habitat_fakes import fake_habitat_sim

from procompnav.errors import SimulatorError
from procompnav.sim.habitat.frames import quat_to_matrix
from procompnav.sim.types import Action, CameraSpec, Episode, Goal


@pytest.fixture
def sim(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "habitat_sim", fake_habitat_sim())
    monkeypatch.setenv("HSIM_DISABLE_CUDA_DEVICE", "1")  # the adapter decides it; restored after the test
    from procompnav.sim.habitat import HabitatConfig, HabitatSimulator

    (tmp_path / "scene.glb").write_bytes(b"glb")
    s = HabitatSimulator(HabitatConfig(width=16, height=12, success_distance=1.0), scenes_dir=tmp_path)
    yield s
    s.close()


def _episode(**info):
    habitat = {
        "start_position": [0.0, 0.0, 0.0],
        "start_rotation": [0.0, 0.0, 0.0, 1.0],
        "view_points": [[0.0, 0.0, -2.0], [5.0, 0.0, 5.0]],
        "distractors": [[0.0, 0.5, 1.0]],
    }
    habitat.update(info)
    return Episode(
        episode_id="e",
        scene_id="scene.glb",
        object_category="cabinet",
        goal=Goal(object_id=1, position=(0.0, 2.5, 0.5), view_points=((0.0, 2.0),)),
        start_position=(0.0, 0.0),
        start_yaw=math.pi / 2,
        camera_spec=CameraSpec((1.0, 2.0, 1.5), yaw=0.0, pitch=0.2, hfov_deg=50.0),
        info={"habitat": habitat},
    )


def test_reset_observation_is_in_the_z_up_world(sim):
    obs = sim.reset(_episode(), seed=3)
    assert obs.rgb.shape == (12, 16, 3) and obs.depth.shape == (12, 16)
    assert obs.depth[0, 0] == 0.0 and obs.depth[0, 1] == 0.0 and obs.depth[1, 1] == 2.0  # 0 = no return
    assert obs.pose.yaw == pytest.approx(math.pi / 2)  # identity habitat rotation looks along world +y
    np.testing.assert_allclose(obs.camera_to_world[:3, 3], [0.0, 0.0, 1.31], atol=1e-9)
    np.testing.assert_allclose(obs.camera_to_world[:3, 2], [0.0, 1.0, 0.0], atol=1e-9)  # optical axis
    assert obs.intrinsics.hfov_deg == pytest.approx(30.0)


def test_steps_path_length_success_and_spl(sim):
    sim.reset(_episode())
    assert sim.measure().shortest_path == pytest.approx(2.0)
    left = sim.step(Action.TURN_LEFT)
    assert left.pose.yaw == pytest.approx(math.pi / 2 + math.radians(30))
    sim.step(Action.TURN_RIGHT)
    for _ in range(5):
        obs = sim.step(Action.MOVE_FORWARD)
    assert obs.pose.y == pytest.approx(1.25) and obs.pose.x == pytest.approx(0.0, abs=1e-9)
    m = sim.measure()
    assert not m.success and not m.stop_called and m.distance_to_goal == pytest.approx(0.75)
    sim.step(Action.STOP)
    m = sim.measure()
    assert m.success and m.steps == 8 and m.path_length == pytest.approx(1.25)
    assert m.spl == pytest.approx(2.0 / 2.0)  # d0 / max(d0, path) with path < d0
    assert not m.distractor_success  # the distractor is 2.3 m away
    with pytest.raises(Exception, match="after the episode ended"):
        sim.step(Action.MOVE_FORWARD)


def test_distractor_success_uses_the_margin(sim):
    sim.reset(_episode(distractors=[[0.0, 0.3, 1.05]]))  # 1.09 m from the start: inside 1.0 + 0.1
    sim.step(Action.STOP)
    m = sim.measure()
    assert m.distractor_success and not m.success and m.spl == 0.0


def test_target_image_restores_the_agent(sim):
    episode = _episode()
    sim.reset(episode)
    before = sim._sim.agent.get_state()
    image = sim.render_target_image(episode, 16, 12)
    assert image.shape == (12, 16, 3) and image.dtype == np.uint8
    position, rotation = sim._sim.sensor_calls[-1]
    np.testing.assert_allclose(position, [1.0, 1.5, -2.0])  # world (1, 2, 1.5) in habitat axes
    forward = quat_to_matrix(rotation) @ np.array([0.0, 0.0, -1.0])
    np.testing.assert_allclose(forward, [math.cos(0.2), math.sin(0.2), 0.0], atol=1e-9)  # yaw 0 = world +x
    after = sim._sim.agent.get_state()
    np.testing.assert_allclose(after.position, before.position)
    np.testing.assert_allclose(after.rotation, before.rotation)
    assert "target_16x12_50.000" in {s.uuid for s in sim._sim.specs}


@pytest.mark.parametrize("value", [0.0, np.nan, np.inf])
def test_a_first_frame_that_sees_nothing_is_an_error_naming_the_scene(sim, value):
    sim._ensure_scene("scene.glb")
    type(sim._sim).depth_value = value
    try:
        with pytest.raises(
            SimulatorError,
            match=r"scene 'scene.glb' \(episode e\): the first depth frame has no valid return",
        ):
            sim.reset(_episode())
    finally:
        type(sim._sim).depth_value = 2.0
    with pytest.raises(SimulatorError, match="before reset"):
        sim.step(Action.MOVE_FORWARD)  # the failed episode cannot be played on


@pytest.mark.parametrize(("height", "shown"), [(100.0, "inf"), (-100.0, "nan")])
def test_no_path_to_any_goal_is_an_error_naming_the_scene(sim, height, shown):
    episode = _episode(view_points=[[0.0, height, -2.0], [5.0, height, 5.0]])
    with pytest.raises(SimulatorError, match=rf"scene 'scene.glb'.*every goal view point \(2\) is {shown}"):
        sim.reset(episode)


def test_one_reachable_goal_is_enough(sim):
    sim.reset(_episode(view_points=[[0.0, 100.0, -2.0], [0.0, 0.0, -3.0]]))
    assert sim.measure().shortest_path == pytest.approx(3.0)


def test_a_start_off_the_navmesh_is_an_error_naming_the_scene(sim):
    with pytest.raises(SimulatorError, match="scene 'scene.glb'.*start position is off the navmesh"):
        sim.reset(_episode(start_position=[100.0, 0.0, 0.0]))


def test_checkpoint_restore_continues_as_the_uninterrupted_episode(sim):
    script = [Action.TURN_LEFT, Action.MOVE_FORWARD, Action.MOVE_FORWARD, Action.TURN_RIGHT]
    sim.reset(_episode())
    for action in script[:2]:
        sim.step(action)
    saved = sim.checkpoint()
    assert pickle.loads(pickle.dumps(saved)) == saved  # plain data
    straight = [sim.step(a).pose for a in script[2:]] + [sim.step(Action.STOP).pose]
    m_straight = sim.measure()
    sim.reset(_episode())
    back = sim.restore(saved)
    assert back.step == 2
    resumed = [sim.step(a).pose for a in script[2:]] + [sim.step(Action.STOP).pose]
    assert resumed == straight and sim.measure() == m_straight
    other = dataclasses.replace(_episode(), episode_id="other")
    sim.reset(other)
    with pytest.raises(SimulatorError, match="checkpoint is of episode 'e'"):
        sim.restore(saved)


def test_semantic_sensor_gives_instance_ids(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "habitat_sim", fake_habitat_sim())
    monkeypatch.setenv("HSIM_DISABLE_CUDA_DEVICE", "1")
    from procompnav.sim.habitat import HabitatConfig, HabitatSimulator

    (tmp_path / "scene.glb").write_bytes(b"glb")
    s = HabitatSimulator(HabitatConfig(width=16, height=12), scenes_dir=tmp_path, semantic=True)
    obs = s.reset(_episode())
    assert obs.instance_ids.dtype == np.int32 and obs.instance_ids.shape == (12, 16)
    assert (obs.instance_ids[:, :8] == 7).all() and (obs.instance_ids[:, 8:] == 0).all()
