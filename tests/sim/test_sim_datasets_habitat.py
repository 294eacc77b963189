"""``coin:``/``textnav:`` specs load in a fresh process without habitat-sim; the simulator gets sim.habitat."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from procompnav.sim import datasets
from procompnav.sim.formats.coin import write_coin
from procompnav.sim.habitat import adapter
from procompnav.sim.habitat.config import HabitatConfig
from procompnav.sim.types import CameraSpec, Episode, Goal

SCENE = "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb"


def _episodes() -> list[Episode]:
    goal = Goal(123, (1.0, 2.0, 0.8), ((1.5, 1.0), (0.5, 2.5)), ((4.0, -2.0, 0.9),), (77,), "kitchen")
    cam = CameraSpec((1.0, 0.0, 1.2), 0.5, -0.1, 42.0, False)
    return [
        Episode(
            f"ep{i}",
            SCENE,
            "cabinet",
            goal,
            (0.5, -0.25 * i),
            0.5,
            "The brown cabinet.",
            "Find the cabinet",
            cam,
        )
        for i in range(2)
    ]


@pytest.fixture
def coin_files(tmp_path):
    root = tmp_path / "CoIN-Bench"
    write_coin(_episodes(), root, "val_seen")
    scenes = tmp_path / "scene_datasets"
    (scenes / SCENE).parent.mkdir(parents=True)
    (scenes / SCENE).write_bytes(b"glb")
    return root, scenes


FRESH = textwrap.dedent(
    """
    import json, sys
    from procompnav.sim.datasets import load_dataset
    from procompnav.errors import DependencyNotInstalled
    assert "procompnav.sim.habitat" not in sys.modules  # as in an eval worker
    ds = load_dataset("coin:val_seen", episodes_dir=sys.argv[1], cache_dir=sys.argv[2])
    out = {
        "n": len(ds.episodes),
        "habitat_sim_imported": "habitat_sim" in sys.modules,
        "start": ds.episodes[0].info["habitat"]["start_position"],
        "scenes_dir": str(ds.scenes_dir),
    }
    sys.modules["habitat_sim"] = None  # not installed, even where a conda habitat-sim is
    try:
        ds.make_simulator(None)
    except DependencyNotInstalled as exc:
        out["error"] = str(exc)
    print(json.dumps(out))
    """
)


def test_coin_spec_loads_in_a_fresh_interpreter_without_habitat_sim(coin_files):
    root, scenes = coin_files
    proc = subprocess.run(
        [sys.executable, "-c", FRESH, str(root), str(scenes)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["n"] == 2 and out["scenes_dir"] == str(scenes)
    assert not out["habitat_sim_imported"]  # reading episodes needs no habitat-sim
    assert out["start"] == pytest.approx([0.5, 0.0, -0.0])  # habitat y-up: (x, floor, -y)
    assert "conda install habitat-sim" in out["error"]


def test_habitat_simulator_gets_the_sim_habitat_section(coin_files, monkeypatch):
    from procompnav.config import load_config

    built = []

    class Recorder:
        def __init__(self, config, scenes_dir):
            built.append((config, scenes_dir))

    monkeypatch.setattr(adapter, "HabitatSimulator", Recorder)
    root, scenes = coin_files
    ds = datasets.load_dataset("coin:val_seen", episodes_dir=root, cache_dir=scenes)
    assert ds.simulator == "habitat"  # plugins.SIMULATORS, resolved when the simulator is built
    cfg = load_config("paper", ["sim.habitat.hfov_deg=79", "sim.habitat.success_distance=0.25"])
    ds.make_simulator(cfg.sim)  # what the eval worker passes: the sim section
    ds.make_simulator(None)
    assert [c.hfov_deg for c, _ in built] == [79.0, 30.0]
    assert built[0][0].success_distance == 0.25 and built[1][0] == HabitatConfig()
    assert all(s == scenes for _, s in built)


def test_habitat_section_defaults_and_validation():
    from procompnav.config import Config, load_config
    from procompnav.errors import ConfigError

    # no block until habitat-sim plays or a field is set; then its defaults
    assert Config().sim.habitat is None and Config().sim.for_simulator("habitat").habitat == HabitatConfig()
    assert load_config(None, ["sim.habitat.hfov_deg=79"]).sim.habitat == HabitatConfig(hfov_deg=79.0)
    with pytest.raises(ConfigError):
        load_config(None, ["sim.habitat.hfov_deg=0"])
    with pytest.raises(ConfigError):
        load_config(None, ["sim.habitat.no_such_field=1"])
