"""A scripted stand-in for the few habitat_sim calls the adapter makes (flat floor, Euclidean "geodesic", a 2-D kinematic agent)."""

from __future__ import annotations

import math
import types

import numpy as np

from procompnav.sim.habitat.frames import quat_to_matrix


def fake_habitat_sim() -> types.ModuleType:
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
        """Navigable: the floor |x| < 50; a point with y above 50 is unreachable, below -50 gives NaN."""

        is_loaded = True

        def snap_point(self, p):
            return np.array([p[0], 0.0, p[2]], np.float32)

        def is_navigable(self, p):
            return abs(float(p[0])) < 50.0

        def find_path(self, path):
            ends = np.asarray(path.requested_ends, np.float64).reshape(-1, 3)
            start = np.asarray(path.requested_start, np.float64)
            dist = np.linalg.norm(ends - start, axis=1)
            dist[ends[:, 1] > 50.0] = math.inf
            dist[ends[:, 1] < -50.0] = math.nan
            path.geodesic_distance = float(np.min(dist)) if len(ends) else math.inf
            return True

    class Simulator:
        depth_value = 2.0  # what the depth sensor sees everywhere but its first two pixels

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
                    d = np.full((h, w), self.depth_value, np.float32)
                    if np.isfinite(self.depth_value) and self.depth_value > 0:
                        d[0, 0], d[0, 1] = 7.0, np.nan  # beyond range, invalid
                    out[spec.uuid] = d
                elif spec.sensor_type == "SEMANTIC":
                    ids = np.zeros((h, w), np.uint32)
                    ids[:, : w // 2] = 7  # instance 7 fills the left half
                    out[spec.uuid] = ids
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

        def recompute_navmesh(self, pathfinder, settings, include_static_objects=False):
            self.navmesh_settings = settings
            return True

        def close(self):
            self.closed = True

    class NavMeshSettings:
        def set_defaults(self):
            self.agent_radius, self.agent_height = 0.1, 1.5

    hs.SimulatorConfiguration = Obj
    hs.CameraSensorSpec = Obj
    hs.Configuration = Obj
    hs.NavMeshSettings = NavMeshSettings
    hs.AgentState = AgentState
    hs.Simulator = Simulator
    hs.MultiGoalShortestPath = Obj
    hs.SensorType = types.SimpleNamespace(COLOR="COLOR", DEPTH="DEPTH", SEMANTIC="SEMANTIC")
    hs.SensorSubType = types.SimpleNamespace(PINHOLE="PINHOLE")
    hs.agent = types.SimpleNamespace(AgentConfiguration=Obj, ActionSpec=Obj, ActuationSpec=Obj)
    common = types.SimpleNamespace(
        quat_from_coeffs=lambda c: np.asarray(c, np.float64), quat_to_coeffs=np.asarray
    )
    hs.utils = types.SimpleNamespace(common=common)
    return hs
