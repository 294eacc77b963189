"""One embodiment spec: built from the simulator's config section, read by simulator and explorer alike."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from procompnav.config import load_config
from procompnav.core.embodiment import Embodiment
from procompnav.errors import ConfigError
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.explorer import Explorer
from procompnav.sim.habitat.config import HabitatConfig
from procompnav.sim.prochouse.config import ProcHouseConfig
from procompnav.sim.types import AgentPose, CameraIntrinsics, Observation


def test_prochouse_defaults_are_the_spec_defaults():
    body = ProcHouseConfig().embodiment
    assert body == Embodiment()
    assert (body.agent_radius, body.forward_step, body.turn_angle) == (0.18, 0.25, 30.0)
    assert (body.success_distance, body.distractor_margin, body.distractor_distance) == (1.0, 0.1, 1.1)
    assert (body.max_steps, body.textnav_max_steps, body.hfov_deg) == (500, 1000, 30.0)


def test_sim_keys_set_the_embodiment_once():
    cfg = load_config(None, ["sim.agent_radius=0.22", "sim.turn_angle=45", "sim.forward_step=0.3"])
    body = cfg.sim.embodiment
    assert (body.agent_radius, body.turn_angle, body.forward_step) == (0.22, 45.0, 0.3)
    assert cfg.sim.embodiment is body  # built once per config object


def test_habitat_section_builds_its_own_embodiment():
    body = HabitatConfig().embodiment
    assert (body.agent_radius, body.turn_angle, body.width, body.height) == (0.17, 30.0, 512, 512)
    assert HabitatConfig(turn_angle_deg=15.0, depth_min=0.5).embodiment.turn_angle == 15.0
    assert HabitatConfig(depth_min=0.5).embodiment.depth_min == 0.5


def test_embodiment_validates_its_fields():
    with pytest.raises(ConfigError, match=r"^embodiment\.agent_radius=0\.0 is out of range"):
        Embodiment(agent_radius=0.0)
    with pytest.raises(ConfigError, match=r"^embodiment\.forward_step=-0\.25 must be a positive number"):
        Embodiment(forward_step=-0.25)
    with pytest.raises(
        ConfigError, match=r"^embodiment\.depth_max=2\.0 must exceed embodiment\.depth_min=3\.0"
    ):
        Embodiment(depth_min=3.0, depth_max=2.0)


def test_prochouse_simulator_holds_its_configs_embodiment():
    from procompnav.sim.prochouse.simulator import ProcHouseSimulator

    cfg = ProcHouseConfig(renderer="raycast", width=40, height=30, hfov_deg=60.0, turn_angle=45.0)
    sim = ProcHouseSimulator(cfg)
    assert sim.embodiment is cfg.embodiment
    assert (sim.intrinsics.width, sim.intrinsics.height) == (40, 30)
    assert sim.intrinsics.hfov_deg == pytest.approx(60.0)


def test_explorer_inflates_its_map_by_the_embodiments_radius():
    intr = CameraIntrinsics.from_hfov(16, 16, 30.0)
    obs = Observation(
        rgb=np.zeros((16, 16, 3), np.uint8),
        depth=np.zeros((16, 16), np.float32),
        pose=AgentPose(0.0, 0.0, 0.0),
        camera_to_world=np.eye(4),
        intrinsics=intr,
    )
    cfg = ExplorationConfig()
    radii = {}
    for radius in (0.18, 0.3):
        ex = Explorer(cfg, dataclasses.replace(Embodiment(), agent_radius=radius))
        ex.reset("chair")
        ex.observe(obs)
        assert ex.map is not None
        radii[radius] = ex.map._inflate_radius
        assert radii[radius] == pytest.approx((radius + cfg.clearance_margin) / cfg.map_resolution)
    assert radii[0.3] > radii[0.18]
