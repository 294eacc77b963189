"""Dataset specs, the on-disk cache, generate_dataset, stats, and the kind registry."""

from __future__ import annotations

import pytest

from procompnav.errors import DatasetError, PluginImportError, UnknownPlugin
from procompnav.sim.datasets import dataset_stats, generate_dataset, load_dataset
from procompnav.sim.prochouse.config import HouseConfig, ProcHouseConfig

CFG = ProcHouseConfig(
    house=HouseConfig(min_rooms=4, max_rooms=5, max_area_m2=90.0), width=32, height=32, episodes_per_house=3
)


def test_generated_split_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("PROCOMPNAV_CACHE", str(tmp_path))
    ds = load_dataset("prochouse:val_unseen?n=3&seed=1", config=CFG)
    assert ds.name == "prochouse:val_unseen?n=3&seed=1" and len(ds.episodes) == 3
    (cached,) = list(tmp_path.iterdir())
    assert (cached / "dataset.json").is_file() and ds.scenes_dir == cached / "scenes"
    again = load_dataset("prochouse:val_unseen?n=3&seed=1", config=CFG)
    assert again.episodes == ds.episodes and len(list(tmp_path.iterdir())) == 1
    sim = ds.make_simulator(CFG)
    obs = sim.reset(ds.episodes[0])
    assert obs.rgb.shape == (32, 32, 3)
    assert sim.measure().shortest_path == pytest.approx(ds.episodes[0].geodesic_distance, abs=1e-3)


def test_generate_dataset_directory_and_stats(tmp_path):
    ds = generate_dataset("textnav", None, 3, 2, tmp_path / "tn", CFG)
    assert all(e.text_goal is not None for e in ds.episodes)
    back = load_dataset(str(tmp_path / "tn"))
    assert back.episodes == ds.episodes
    stats = dataset_stats(back)
    assert stats["episodes"] == 3 and sum(stats["distractor_histogram"].values()) == 3
    assert min(stats["distractor_histogram"]) >= 1
    assert stats["geodesic_distance"]["min"] >= CFG.min_start_distance
    assert set(stats) == {
        "episodes",
        "scenes",
        "categories",
        "instances_per_category",
        "geodesic_distance",
        "distractor_histogram",
    }
    assert load_dataset("prochouse:textnav", episodes_dir=tmp_path / "tn").episodes == ds.episodes


def test_bad_specs():
    with pytest.raises(DatasetError, match="unknown ProcHouse split"):
        load_dataset("prochouse:train")
    with pytest.raises(
        UnknownPlugin, match=r"unknown dataset kind 'gibson'; choose one of \['prochouse', 'coin'"
    ):
        load_dataset("gibson:val")
    with pytest.raises(PluginImportError, match="cannot import module 'surely_not_a_module_xyz'"):
        load_dataset("surely_not_a_module_xyz:load:val")
    with pytest.raises(DatasetError, match="episodes-dir"):
        load_dataset("coin:val_seen")
    with pytest.raises(DatasetError, match="n and seed"):
        load_dataset("prochouse:val_seen?n=many")


def test_a_dataset_kind_of_ones_own_is_a_module_loader_path(tmp_path, monkeypatch):
    # "package.module:loader:<rest>": the loader is imported on use; nothing is registered
    (tmp_path / "my_kind_for_test.py").write_text(
        "from procompnav.sim.datasets import Dataset\n"
        "def load(rest, *, episodes_dir, cache_dir, config):\n"
        "    return Dataset(f'mine:{rest}', [], info={'dir': str(episodes_dir), 'config': config})\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    ds = load_dataset("my_kind_for_test:load:val?n=3", episodes_dir="/data/x", config="sim-section")
    assert ds.name == "mine:val?n=3" and ds.info == {"dir": "/data/x", "config": "sim-section"}
    assert ds.simulator == "prochouse"
