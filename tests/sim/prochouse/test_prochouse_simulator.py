"""The simulator: protocol, actions, collisions, sliding, measures on scripted paths, target image."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from procompnav.errors import SimulatorError
from procompnav.sim.prochouse.render import camera_to_world
from procompnav.sim.prochouse.simulator import ProcHouseSimulator
from procompnav.sim.types import Action, CameraSpec, Episode, Goal, Simulator, TargetImageRenderer

F, L, R, S = Action.MOVE_FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT, Action.STOP


@pytest.fixture
def room(make_box_house):
    return make_box_house(
        6.0,
        4.0,
        [(1, "cabinet", (5.0, 0.5, 0.0, 5.5, 1.5, 1.0)), (2, "cabinet", (0.3, 3.0, 0.0, 0.9, 3.6, 1.0))],
        walls=[(2.95, 2.0, 0.0, 3.05, 4.0, 2.5)],
    )


def _episode(**kw):
    base = dict(
        episode_id="e0",
        scene_id="box-house",
        object_category="cabinet",
        goal=Goal(1, (5.25, 1.0, 0.5), ((4.0, 1.0),), distractors=((0.6, 3.3, 0.5),), distractor_ids=(2,)),
        start_position=(1.0, 1.0),
        start_yaw=0.0,
        camera_spec=CameraSpec((3.8, 1.0, 1.31), 0.0, -0.3, 60.0),
    )
    base.update(kw)
    return Episode(**base)


@pytest.fixture
def sim(room, sim_config):
    s = ProcHouseSimulator(sim_config)
    s.add_house(room)
    yield s
    s.close()


def test_protocols_and_misuse(sim):
    assert isinstance(sim, Simulator) and isinstance(sim, TargetImageRenderer)
    with pytest.raises(SimulatorError, match="before reset"):
        sim.step(F)
    obs = sim.reset(_episode())
    assert obs.rgb.shape == (64, 64, 3) and obs.rgb.dtype == np.uint8
    assert obs.depth.dtype == np.float32 and obs.instance_ids.dtype == np.int32
    np.testing.assert_allclose(obs.camera_to_world, camera_to_world((1.0, 1.0, 1.31), 0.0))
    sim.step(S)
    with pytest.raises(SimulatorError, match="ended"):
        sim.step(F)


def test_scripted_success_and_spl(sim):
    sim.reset(_episode())
    for _ in range(12):
        obs = sim.step(F)
    assert not obs.collided and sim.pose.x == pytest.approx(4.0)
    m = sim.measure()
    assert not m.success  # success needs STOP
    sim.step(S)
    m = sim.measure()
    assert m.success and m.stop_called and m.steps == 13
    assert m.path_length == pytest.approx(3.0)
    assert m.shortest_path == pytest.approx(3.0, abs=0.06)
    assert m.spl == pytest.approx(m.shortest_path / max(m.shortest_path, m.path_length))
    assert not m.distractor_success


def test_detour_lowers_spl_and_stop_far_fails(sim):
    sim.reset(_episode())
    for a in [L, F, F, R, R, F, F, L] + [F] * 10 + [S]:
        sim.step(a)
    m = sim.measure()
    assert m.success and m.path_length == pytest.approx(3.5)
    assert m.spl == pytest.approx(m.shortest_path / 3.5) and m.spl < 0.9
    sim.reset(_episode())
    sim.step(S)
    m = sim.measure()
    assert not m.success and m.spl == 0.0 and m.distance_to_goal == pytest.approx(3.0, abs=0.06)


def test_distractor_success(sim):
    # the distractor cabinet at the north-west corner; stop right in front of it
    sim.reset(_episode(start_position=(1.2, 2.2), start_yaw=math.pi / 2))
    sim.step(S)
    m = sim.measure()
    assert m.distractor_success and not m.success


def test_cannot_walk_through_walls(room, sim_config):
    sim = ProcHouseSimulator(dataclasses.replace(sim_config, allow_sliding=False))
    sim.add_house(room)
    sim.reset(_episode(start_position=(2.0, 3.0), start_yaw=0.0))  # facing the inner wall at x = 2.95
    collided = False
    for _ in range(10):
        obs = sim.step(F)
        collided |= obs.collided
        assert sim.pose.x <= 2.95 - 0.18 + 1e-9
    assert collided and obs.collided and sim.pose.y == pytest.approx(3.0)


def test_sliding_moves_along_the_wall(room, sim_config):
    sim = ProcHouseSimulator(dataclasses.replace(sim_config, allow_sliding=True))
    sim.add_house(room)
    sim.reset(_episode(start_position=(2.6, 2.5), start_yaw=math.radians(30)))  # grazing the inner wall
    y0 = sim.pose.y
    for _ in range(4):
        obs = sim.step(F)
    assert obs.collided and sim.pose.x <= 2.95 - 0.18 + 1e-9 and sim.pose.y > y0 + 0.3


def test_turns_and_step_limit(sim):
    sim.reset(_episode(max_steps=12))
    for _ in range(12):
        sim.step(L)
    assert sim.pose.yaw == pytest.approx(0.0, abs=1e-9) or sim.pose.yaw == pytest.approx(2 * math.pi)
    assert sim.episode_over and not sim.measure().stop_called
    with pytest.raises(SimulatorError):
        sim.step(R)


def test_target_image_shows_the_target(sim):
    ep = _episode()
    sim.reset(ep)
    img = sim.render_target_image(ep, 48, 48)
    assert img.shape == (48, 48, 3) and img.dtype == np.uint8
    c = ep.camera_spec
    _, _, ids = sim.render(camera_to_world(c.position, c.yaw, c.pitch))
    assert (ids == 1).mean() > 0.05
    with pytest.raises(SimulatorError, match="camera_spec"):
        sim.render_target_image(dataclasses.replace(ep, camera_spec=None))


def test_unknown_scene_raises(sim_config):
    with pytest.raises(SimulatorError, match="prochouse-s"):
        ProcHouseSimulator(sim_config).reset(_episode(scene_id="nowhere"))


def test_topdown_transform_round_trips(sim):
    sim.reset(_episode())
    top = sim.topdown(pixels_per_meter=20)
    assert top.image.ndim == 3 and top.image.shape[2] == 3
    xy = np.array([[1.0, 1.0], [5.5, 3.2]])
    np.testing.assert_allclose(top.pixel_to_world(top.world_to_pixel(xy)), xy)
    col, row = top.world_to_pixel(np.array([[5.25, 1.0]]))[0]
    assert tuple(top.image[int(row), int(col)]) == (200, 40, 40)  # the cabinet's colour


def test_target_image_of_another_scene_keeps_the_running_scene(room, sim_config):
    # cache_size=1: rendering another scene's target image used to evict and release the
    # renderer of the running episode's scene, so the next step() rendered with a freed renderer
    s = ProcHouseSimulator(sim_config, cache_size=1)
    s.add_house(room)
    ep = _episode()
    first = s.reset(ep)
    other = _episode(scene_id="prochouse-s1", camera_spec=CameraSpec((2.0, 2.0, 1.2), 0.0))
    assert s.render_target_image(other, 16, 16).shape == (16, 16, 3)
    obs = s.step(L)
    obs = s.step(R)
    assert np.array_equal(obs.depth, first.depth) and np.array_equal(obs.instance_ids, first.instance_ids)
    s.close()


def test_camera_pitch_tilts_the_camera_down(room, sim_config):
    from procompnav.errors import ConfigError

    assert sim_config.camera_pitch_deg == 0.0  # the paper's level camera is the default
    with pytest.raises(ConfigError, match="sim.camera_pitch_deg"):
        dataclasses.replace(sim_config, camera_pitch_deg=-90.0)
    s = ProcHouseSimulator(dataclasses.replace(sim_config, camera_pitch_deg=-30.0))
    s.add_house(room)
    try:
        obs = s.reset(_episode())
        forward = obs.camera_to_world[:3, 2]  # OpenCV z axis = optical axis
        assert forward[2] == pytest.approx(-math.sin(math.radians(30.0)))
        # looking down, the centre pixel sees the floor at camera_height / sin(30°) along the axis
        h, w = obs.depth.shape
        z = float(obs.depth[h // 2, w // 2])
        assert z * math.sin(math.radians(30.0)) == pytest.approx(sim_config.camera_height, abs=0.02)
    finally:
        s.close()
