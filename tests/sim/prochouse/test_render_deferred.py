"""The depth+ids pass and the deferred RGB frame give exactly the arrays of one full render."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest

from procompnav.errors import SimulatorError
from procompnav.sim.prochouse.navgrid import NavGrid
from procompnav.sim.prochouse.render import camera_to_world, make_renderer
from procompnav.sim.prochouse.simulator import ProcHouseSimulator
from procompnav.sim.types import Action, CameraIntrinsics, DeferredRGBObservation, Episode, Goal, Observation


def _poses(house, n=40):
    grid = NavGrid(house, 0.18, 1.41, 0.05)
    rows, cols = np.nonzero(grid.main)
    rng = np.random.default_rng(1)
    pick = rng.choice(len(rows), n, replace=False)
    xy = grid.cell_center(rows[pick], cols[pick])
    return [camera_to_world((x, y, 1.31), rng.uniform(0, 2 * math.pi), rng.uniform(-0.3, 0.1)) for x, y in xy]


@pytest.mark.parametrize("size", [(256, 256), (80, 60)])
def test_depth_ids_pass_is_bit_identical(small_house, has_egl, size):
    if not has_egl:
        pytest.skip("no headless EGL here (apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri)")
    gl = make_renderer(small_house, "moderngl", depth_max=5.0)
    K = CameraIntrinsics.from_hfov(size[0], size[1], 79.0)
    for c2w in _poses(small_house):
        depth, ids = gl.render_depth_ids(c2w, K)
        _, depth_full, ids_full = gl.render(c2w, K)
        assert depth.dtype == np.float32 and ids.dtype == np.int32
        np.testing.assert_array_equal(depth, depth_full)
        np.testing.assert_array_equal(ids, ids_full)
    gl.release()
    with pytest.raises(SimulatorError, match="released"):
        gl.render_depth_ids(_poses(small_house, 1)[0], K)


def _sim(sim_config, make_box_house):
    room = make_box_house(
        6.0,
        4.0,
        [(1, "cabinet", (5.0, 0.5, 0.0, 5.5, 1.5, 1.0)), (2, "cabinet", (0.3, 3.0, 0.0, 0.9, 3.6, 1.0))],
        walls=[(2.95, 2.0, 0.0, 3.05, 4.0, 2.5)],
    )
    sim = ProcHouseSimulator(sim_config)
    sim.add_house(room)
    episode = Episode(
        episode_id="e0",
        scene_id="box-house",
        object_category="cabinet",
        goal=Goal(1, (5.25, 1.0, 0.5), ((4.0, 1.0),)),
        start_position=(1.0, 1.0),
        start_yaw=0.0,
    )
    return sim, episode


def test_observation_rgb_rendered_on_first_read(make_box_house, has_egl, sim_config):
    if not has_egl:
        pytest.skip("no headless EGL here")
    sim, episode = _sim(sim_config, make_box_house)
    obs = sim.reset(episode)
    assert isinstance(obs, DeferredRGBObservation) and not obs.rgb_rendered
    later = [sim.step(a) for a in (Action.TURN_LEFT, Action.MOVE_FORWARD, Action.TURN_RIGHT)]
    # read after the simulator moved on: still the frame of the observation's own pose
    for o in [obs, *later]:
        rgb, depth, ids = sim.render(o.camera_to_world)
        assert o.rgb is o.rgb and o.rgb_rendered
        np.testing.assert_array_equal(o.rgb, rgb)
        np.testing.assert_array_equal(o.depth, depth)
        np.testing.assert_array_equal(o.instance_ids, ids)
    back = pickle.loads(pickle.dumps(later[0]))
    assert type(back) is Observation
    np.testing.assert_array_equal(back.rgb, later[0].rgb)
    copy = dataclasses.replace(later[1], step=99)
    assert copy.step == 99
    np.testing.assert_array_equal(copy.rgb, later[1].rgb)
    sim.close()


def test_raycast_observation_is_eager(make_box_house, sim_config):
    sim, episode = _sim(dataclasses.replace(sim_config, renderer="raycast"), make_box_house)
    obs = sim.reset(episode)
    assert type(obs) is Observation and obs.rgb.shape == (64, 64, 3)


def test_deferred_observation_with_an_array():
    rgb = np.zeros((2, 2, 3), dtype=np.uint8)
    obs = DeferredRGBObservation(
        rgb, np.zeros((2, 2), np.float32), None, np.eye(4), CameraIntrinsics.from_hfov(2, 2, 60.0)
    )
    assert obs.rgb is rgb and obs.rgb_rendered
    calls = []
    lazy = DeferredRGBObservation(
        lambda: calls.append(1) or rgb,
        np.zeros((2, 2), np.float32),
        None,
        np.eye(4),
        CameraIntrinsics.from_hfov(2, 2, 60.0),
    )
    assert not calls
    assert lazy.rgb is rgb and lazy.rgb is rgb and calls == [1]
    with pytest.raises(dataclasses.FrozenInstanceError):
        lazy.depth = None  # type: ignore[misc]


def test_camera_to_world_equals_the_np_cross_construction():
    rng = np.random.default_rng(0)
    for i in range(2000):
        pos = rng.uniform(-20.0, 20.0, 3)
        yaw = (i * math.radians(30.0)) % (2 * math.pi) if i % 2 else rng.uniform(-7.0, 7.0)
        pitch = rng.uniform(-1.5, 1.5) if i % 3 else 0.0
        cp, sp = math.cos(pitch), math.sin(pitch)
        f = np.array([math.cos(yaw) * cp, math.sin(yaw) * cp, sp])
        r = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
        want = np.eye(4)
        want[:3, 0], want[:3, 1], want[:3, 2], want[:3, 3] = r, np.cross(f, r), f, pos
        assert camera_to_world(pos, yaw, pitch).tobytes() == want.tobytes()


def test_frames_after_a_read_one_are_rendered_in_one_pass(make_box_house, has_egl, sim_config, monkeypatch):
    if not has_egl:
        pytest.skip("no headless EGL here")
    sim, episode = _sim(sim_config, make_box_house)
    renderer = sim._load("box-house").renderer
    calls: list[str] = []
    for name in ("render", "render_depth_ids"):
        original = getattr(renderer, name)

        def counted(*args, _original=original, _name=name):
            calls.append(_name)
            return _original(*args)

        monkeypatch.setattr(renderer, name, counted)
    obs = sim.reset(episode)
    frames = [obs]
    for _ in range(3):  # a recorder: reads every frame
        _ = frames[-1].rgb
        frames.append(sim.step(Action.TURN_LEFT))
    # the first frame's deferred RGB, then one full pass per frame and no second pass
    assert calls == ["render_depth_ids", "render", "render", "render", "render"]
    frames.append(sim.step(Action.TURN_LEFT))  # the last frame was not read: deferred again
    frames.append(sim.step(Action.TURN_LEFT))
    assert calls[5:] == ["render_depth_ids", "render_depth_ids"]
    monkeypatch.undo()
    for o in frames:
        rgb, depth, ids = sim.render(o.camera_to_world)
        np.testing.assert_array_equal(o.rgb, rgb)
        np.testing.assert_array_equal(o.depth, depth)
        np.testing.assert_array_equal(o.instance_ids, ids)
    sim.close()
