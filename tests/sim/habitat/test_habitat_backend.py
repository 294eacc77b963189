"""``sim.backend`` picks what plays a dataset: habitat-sim for a ProcHouse dataset, with the ProcHouse agent.

habitat_sim is the scripted stand-in here (``habitat_fakes``); the real simulator plays these
datasets in ``test_habitat_parity.py``.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import sys

import numpy as np
import pytest
from habitat_fakes import fake_habitat_sim

from procompnav.config import load_config
from procompnav.errors import ConfigError, DependencyNotInstalled
from procompnav.sim.datasets import Dataset, load_dataset
from procompnav.sim.prochouse.config import HouseConfig, ProcHouseConfig

CFG = ProcHouseConfig(
    house=HouseConfig(min_rooms=4, max_rooms=5, max_area_m2=90.0), width=32, height=24, episodes_per_house=2
)


@pytest.fixture
def dataset(tmp_path):
    return load_dataset("prochouse:val_seen?n=2&seed=4", cache_dir=tmp_path, config=CFG)


@pytest.fixture
def fake_hs(monkeypatch):
    monkeypatch.setitem(sys.modules, "habitat_sim", fake_habitat_sim())
    monkeypatch.setenv("HSIM_DISABLE_CUDA_DEVICE", "1")


def test_backend_habitat_plays_a_prochouse_dataset_with_the_prochouse_agent(dataset, fake_hs):
    from procompnav.sim.habitat.prochouse import NAVMESH_CELL_HEIGHT, ProcHouseHabitatSimulator

    cfg = dataclasses.replace(CFG, backend="habitat")
    sim = dataset.make_simulator(cfg)
    try:
        assert isinstance(sim, ProcHouseHabitatSimulator)
        assert sim.embodiment == CFG.embodiment  # the explorer drives the same body
        episode = dataset.episodes[0]
        obs = sim.reset(episode)
        assert obs.rgb.shape == (24, 32, 3) and obs.instance_ids is not None
        assert sim._sim.configuration.args[0].scene_id == str(dataset.scenes_dir / f"{episode.scene_id}.glb")
        uuids = [spec.uuid for spec in sim._sim.specs]
        assert uuids == ["rgb", "depth", "semantic"]
        assert sim.scene_graph.get(episode.goal.object_id).category == episode.canonical_category
        assert sim.house.scene_id == episode.scene_id
        # the navmesh is rebuilt for the ProcHouse agent, which climbs over nothing above 2 cm
        ns = sim._sim.navmesh_settings
        assert (ns.agent_radius, ns.agent_height) == (0.18, 1.41)
        assert ns.cell_size == pytest.approx(0.045)  # divides the radius: Recast erodes it exactly
        assert ns.agent_max_climb == 0.02 and ns.cell_height == NAVMESH_CELL_HEIGHT
    finally:
        sim.close()


def test_a_dataset_without_stage_files_gets_them_when_habitat_plays_it(dataset, fake_hs):
    scene = dataset.episodes[0].scene_id
    stage = dataset.scenes_dir / f"{scene}.stage_config.json"
    semantic = dataset.scenes_dir / f"{scene}.semantic.glb"
    written = stage.read_bytes(), semantic.read_bytes()
    stage.unlink()
    semantic.unlink()  # a dataset written before the export carried them
    sim = dataset.make_simulator(dataclasses.replace(CFG, backend="habitat"))
    try:
        sim.reset(dataset.episodes[0])
    finally:
        sim.close()
    assert (stage.read_bytes(), semantic.read_bytes()) == written


def test_the_default_backend_is_the_datasets_own(dataset):
    from procompnav.sim.prochouse.simulator import ProcHouseSimulator

    assert load_config().sim.backend == "dataset"
    sim = dataset.make_simulator(CFG)
    try:
        assert isinstance(sim, ProcHouseSimulator)
    finally:
        sim.close()


def test_backend_prochouse_refuses_a_habitat_dataset():
    ds = Dataset(name="coin:val_seen", episodes=[], simulator="habitat")
    with pytest.raises(ConfigError, match="sim.backend=prochouse plays ProcHouse datasets only"):
        ds.make_simulator(ProcHouseConfig(backend="prochouse"))


def test_an_unknown_backend_names_the_choices():
    with pytest.raises(ConfigError, match="backend"):
        load_config(None, ["sim.backend=unity"])


@pytest.mark.skipif(importlib.util.find_spec("habitat_sim") is not None, reason="habitat_sim is installed")
def test_backend_habitat_without_habitat_sim_says_what_to_install(dataset):
    with pytest.raises(DependencyNotInstalled, match="conda install habitat-sim"):
        dataset.make_simulator(dataclasses.replace(CFG, backend="habitat"))


def test_the_navmesh_cell_divides_the_radius_and_is_no_coarser_than_the_grid():
    from procompnav.sim.habitat.prochouse import navmesh_cell_size

    for radius, res in ((0.18, 0.05), (0.17, 0.05), (0.2, 0.05), (0.3, 0.1), (0.05, 0.05)):
        cell = navmesh_cell_size(radius, res)
        assert cell <= res + 1e-12
        assert radius / cell == pytest.approx(round(radius / cell), abs=1e-9)


@pytest.mark.parametrize(("shift", "moved"), [(0.03, True), (0.3, False)])
def test_a_start_just_off_the_navmesh_moves_onto_it(dataset, fake_hs, shift, moved):
    sim = dataset.make_simulator(dataclasses.replace(CFG, backend="habitat"))
    try:
        episode = dataset.episodes[0]
        sim._ensure_scene(episode.scene_id)
        pathfinder = type(sim._sim.pathfinder)
        original = pathfinder.snap_point
        pathfinder.snap_point = lambda self, p: original(self, p) + np.array([shift, 0.0, 0.0], np.float32)
        try:
            obs = sim.reset(episode)
        finally:
            pathfinder.snap_point = original
        expected = episode.start_position[0] + (shift if moved else 0.0)
        assert obs.pose.x == pytest.approx(expected, abs=1e-5)
    finally:
        sim.close()
