"""The coin:/textnav: dataset kinds on hand-written files in the real CoIN-Bench / TextNav schema."""

from __future__ import annotations

import math

import pytest

from procompnav.errors import DatasetError
from procompnav.sim.formats.common import write_json_gz
from procompnav.sim.habitat.datasets import load_habitat_dataset, parse_spec

SCENE = "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb"


def _goal(extra=None):
    goal = {
        "position": [1.0, 3.2, -2.0],
        "radius": None,
        "object_id": 123,
        "object_name": "cabinet_123",
        "object_name_id": 5,
        "object_category": "cabinet",
        "room_id": 2,
        "room_name": "kitchen",
        "view_points": [
            {"agent_state": {"position": [1.5, 2.9, -1.0], "rotation": [0, 0, 0, 1]}, "iou": 0.4}
        ],
        "distractors": [[4.0, 3.1, 2.0]],
    }
    goal.update(extra or {})
    return goal


def _episode(**kw):
    ep = {
        "episode_id": "7",
        "scene_id": SCENE,
        "start_position": [0.5, 2.9, 0.25],
        "start_rotation": [0.0, math.sin(0.25), 0.0, math.cos(0.25)],
        "info": {"geodesic_distance": 3.4},
        "object_category": "cabinet",
        "object_instance_id": 123,
        "instruction": "The brown cabinet.",
        "instruction_input": "Find the cabinet",
        "goals": [],
        "camera_spec": {
            "position": [1.0, 4.2, 0.0],
            "rotation": [0, 0, 0, 1],
            "hfov": -1,
            "from_viewpoint": False,
        },
    }
    ep.update(kw)
    return ep


@pytest.fixture
def coin_dir(tmp_path):
    root = tmp_path / "CoIN-Bench"
    write_json_gz(root / "val_seen" / "val_seen.json.gz", {"episodes": []})
    write_json_gz(
        root / "val_seen" / "content" / "TEEsavR23oF.json.gz",
        {"episodes": [_episode()], "goals": {"TEEsavR23oF.basis.glb_123": [_goal()]}},
    )
    scenes = tmp_path / "scene_datasets"
    (scenes / SCENE).parent.mkdir(parents=True)
    (scenes / SCENE).write_bytes(b"glb")
    return root, scenes


def test_spec_names_are_the_papers_splits():
    assert parse_spec("coin:val_seen_synonyms") == ("coin", "val_seen_synonyms")
    assert parse_spec("textnav:val") == ("textnav", "val")
    with pytest.raises(DatasetError, match="coin:val_unseen"):
        parse_spec("coin:train")


def test_coin_split_keeps_raw_3d_habitat_points(coin_dir):
    root, scenes = coin_dir
    (ep,) = load_habitat_dataset("coin:val_seen", root, scenes)
    assert ep.benchmark == "coin" and ep.split == "val_seen" and ep.object_category == "cabinet"
    hab = ep.info["habitat"]
    assert hab["start_position"] == [0.5, 2.9, 0.25]  # the upper floor's height survives
    assert hab["view_points"] == [[1.5, 2.9, -1.0]]
    assert hab["distractors"] == [[4.0, 3.1, 2.0]]
    assert ep.goal.view_points[0] == pytest.approx((1.5, 1.0))  # z-up world: (x, -z)
    assert ep.camera_spec.hfov_deg == 45.0  # hfov = -1 outlier (authors' code §4.2)


def test_missing_scene_file_is_a_dataset_error(coin_dir, tmp_path):
    root, _ = coin_dir
    with pytest.raises(DatasetError, match="scene_datasets"):
        load_habitat_dataset("coin:val_seen", root, tmp_path / "nowhere")


def test_textnav_split(tmp_path):
    root = tmp_path / "instancenav"
    key = "TEEsavR23oF_123"
    write_json_gz(
        root / "val" / "val_text.json.gz",
        {
            "episodes": [],
            "attribute_data": {
                key: {
                    "intrinsic_attributes": "A brown wooden cabinet.",
                    "extrinsic_attributes": "It stands next to a fridge.",
                }
            },
        },
    )
    ep = _episode(goal_object_id=123, goal_image_id=0)
    del ep["object_instance_id"], ep["camera_spec"]
    goal = _goal(
        {
            "image_goals": [
                {
                    "position": [1.0, 4.2, 0.0],
                    "rotation": [0, 0, 0, 1],
                    "hfov": 79.0,
                    "image_dimensions": [512, 512],
                    "frame_coverage": 0.3,
                    "object_coverage": 0.9,
                }
            ],
            "object_surface_area": 1.2,
        }
    )
    write_json_gz(
        root / "val" / "content" / "TEEsavR23oF.json.gz",
        {"episodes": [ep], "goals": {"TEEsavR23oF.basis.glb_123": [goal]}},
    )
    (loaded,) = load_habitat_dataset("textnav:val", root)
    assert loaded.benchmark == "textnav"
    assert loaded.text_goal.text == "A brown wooden cabinet. It stands next to a fridge."
    assert loaded.info["habitat"]["view_points"] == [[1.5, 2.9, -1.0]]


def test_the_habitat_kinds_load_through_sim_datasets(coin_dir, monkeypatch):
    datasets = pytest.importorskip("procompnav.sim.datasets")
    from procompnav.sim.habitat.datasets import SCENES_DIR_ENV

    root, scenes = coin_dir
    monkeypatch.setenv(SCENES_DIR_ENV, str(scenes))
    ds = datasets.load_dataset("coin:val_seen", episodes_dir=root)
    assert ds.name == "coin:val_seen" and len(ds.episodes) == 1 and ds.scenes_dir == scenes
    assert ds.simulator == "habitat"
    with pytest.raises(DatasetError, match="episodes-dir"):
        datasets.load_dataset("textnav:val")
    monkeypatch.delenv(SCENES_DIR_ENV)
    ds = datasets.load_dataset(
        "coin:val_seen", episodes_dir=root, cache_dir=scenes
    )  # the runner's --scenes-dir
    assert ds.scenes_dir == scenes
    with pytest.raises(DatasetError, match="does not exist"):
        datasets.load_dataset("coin:val_seen", episodes_dir=root, cache_dir=scenes / "wrong")
