"""Dataset specs, the on-disk cache, generate_dataset, stats, and the kind registry."""

from __future__ import annotations

import pytest

from procompnav.errors import DatasetError
from procompnav.sim import datasets
from procompnav.sim.datasets import dataset_stats, generate_dataset, load_dataset, register_dataset_kind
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
    with pytest.raises(DatasetError, match="unknown dataset kind"):
        load_dataset("gibson:val")
    with pytest.raises(DatasetError, match="episodes-dir"):
        load_dataset("coin:val_seen")
    with pytest.raises(DatasetError, match="n and seed"):
        load_dataset("prochouse:val_seen?n=many")


def test_register_dataset_kind(monkeypatch):
    monkeypatch.setattr(datasets, "_LOADERS", dict(datasets._LOADERS))
    seen = {}

    def loader(rest, episodes_dir, cache_dir):
        seen.update(rest=rest, episodes_dir=episodes_dir)
        return datasets.Dataset("x", [])

    register_dataset_kind("coin", loader)
    assert load_dataset("coin:val_seen", episodes_dir="/data/coin").name == "x"
    assert seen == {"rest": "val_seen", "episodes_dir": __import__("pathlib").Path("/data/coin")}
