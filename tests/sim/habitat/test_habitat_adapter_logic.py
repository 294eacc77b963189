"""The adapter's own logic (state, frames, metrics, target camera) against a scripted habitat_sim stand-in.

This checks ProCompNav's side of the seam only: the stand-in below mimics the few habitat-sim
calls the adapter makes (flat floor, Euclidean "geodesic", a 2-D kinematic agent). Whether real
habitat-sim behaves so is checked by ``test_habitat_adapter.py`` where habitat_sim is installed.
"""

from __future__ import annotations

import math
import sys
import types

import numpy as np
import pytest

from procompnav.sim.habitat.frames import quat_to_matrix
from procompnav.sim.types import Action, CameraSpec, Episode, Goal


def _fake_habitat_sim() -> types.ModuleType:
    hs = types.ModuleType("habitat_sim")

    class Obj:
        def __init__(self, *args, **kwargs):
            self.args, self.__dict__["kw"] = args, kwargs
            for k, v in kwargs.items():
                setattr(self, k, v)

    class SensorState:
        def __init__(self, position, rotation):
            self.position, self.rotation = position, rotation

    class AgentState:
        def __init__(self):
            self.position = np.zeros(3, np.float32)
            self.rotation = np.array([0.0, 0.0, 0.0, 1.0])
            self.sensor_states = {}

    class Agent:
        def __init__(self, sim):
            self.sim, self.state = sim, AgentState()

        def set_state(self, state, reset_sensors=True):
            self.state = AgentState()
            self.state.position = np.asarray(state.position, np.float64).copy()
            self.state.rotation = np.asarray(state.rotation, np.float64).copy()

        def get_state(self):
            s = AgentState()
            s.position, s.rotation = self.state.position.copy(), self.state.rotation.copy()
            r = quat_to_matrix(s.rotation)
            for spec in self.sim.specs:
                offset = np.asarray(spec.position, np.float64)
                s.sensor_states[spec.uuid] = SensorState(s.position + r @ offset, s.rotation.copy())
            return s

    class PathFinder:
        is_loaded = True

        def snap_point(self, p):
            return np.array([p[0], 0.0, p[2]], np.float32)

        def find_path(self, path):
            ends = np.asarray(path.requested_ends, np.float64).reshape(-1, 3)
            start = np.asarray(path.requested_start, np.float64)
            path.geodesic_distance = (
                float(np.min(np.linalg.norm(ends - start, axis=1))) if len(ends) else math.inf
            )
            return True

    class Simulator:
        def __init__(self, configuration):
            self.configuration = configuration
            self.agent_cfg = configuration.args[1][0]
            self.specs = list(self.agent_cfg.sensor_specifications)
            self.pathfinder = PathFinder()
            self.agent = Agent(self)
            self.sensor_calls = []

        def reconfigure(self, configuration):
            self.__init__(configuration)

        def seed(self, s):
            self.seeded = s

        def initialize_agent(self, i):
            self.agent = Agent(self)
            return self.agent

        def get_agent(self, i):
            return self.agent

        def add_sensor(self, spec, agent_id):
            self.specs.append(spec)

        def get_sensor_observations(self):
            out = {}
            state = self.agent.get_state()
            self.sensor_calls.append((state.position.copy(), state.rotation.copy()))
            for spec in self.specs:
                h, w = spec.resolution
                if spec.sensor_type == "DEPTH":
                    d = np.full((h, w), 2.0, np.float32)
                    d[0, 0], d[0, 1] = 7.0, np.nan  # beyond range, invalid
                    out[spec.uuid] = d
                else:
                    out[spec.uuid] = np.full((h, w, 4), 100, np.uint8)
            return out

        def step(self, name):
            s = self.agent.state
            theta = 2.0 * math.atan2(s.rotation[1], s.rotation[3])  # rotation about +Y
            amount = self.agent_cfg.action_space[name].args[1].amount
            if name == "move_forward":
                s.position = s.position + amount * np.array([-math.sin(theta), 0.0, -math.cos(theta)])
            else:
                theta += math.radians(amount) * (1 if name == "turn_left" else -1)
                s.rotation = np.array([0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)])
            obs = self.get_sensor_observations()
            obs["collided"] = False
            return obs

        def close(self):
            self.closed = True

    hs.SimulatorConfiguration = Obj
    hs.CameraSensorSpec = Obj
    hs.Configuration = Obj
    hs.NavMeshSettings = Obj
    hs.AgentState = AgentState
    hs.Simulator = Simulator
    hs.MultiGoalShortestPath = Obj
    hs.SensorType = types.SimpleNamespace(COLOR="COLOR", DEPTH="DEPTH")
    hs.SensorSubType = types.SimpleNamespace(PINHOLE="PINHOLE")
    hs.agent = types.SimpleNamespace(AgentConfiguration=Obj, ActionSpec=Obj, ActuationSpec=Obj)
    common = types.SimpleNamespace(
        quat_from_coeffs=lambda c: np.asarray(c, np.float64), quat_to_coeffs=np.asarray
    )
    hs.utils = types.SimpleNamespace(common=common)
    return hs


@pytest.fixture
def sim(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "habitat_sim", _fake_habitat_sim())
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
