"""The CoIN/TextNav readers keep habitat's raw y-up points (multi-floor heights) in info["habitat"]."""

from __future__ import annotations

import math

import pytest

from procompnav.errors import DatasetError
from procompnav.sim.formats.coin import read_coin, write_coin
from procompnav.sim.formats.common import read_json_gz, write_json_gz
from procompnav.sim.formats.textnav import read_textnav, write_textnav
from procompnav.sim.frames import world_to_habitat
from procompnav.sim.types import CameraSpec, Episode, Goal, TextGoal

SCENE = "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb"
KEY = "TEEsavR23oF.basis.glb_123"
ROT = [0.0, math.sin(0.25), 0.0, math.cos(0.25)]


def _goal(**extra):
    goal = {
        "position": [1.0, 3.9, -2.0],
        "object_id": 123,
        "object_category": "cabinet",
        "room_name": "bedroom",
        # an upper-floor object: view points at y = 2.9, one higher up the stairs
        "view_points": [
            {"agent_state": {"position": [1.5, 2.9, -1.0], "rotation": [0, 0, 0, 1]}, "iou": 0.4},
            {"agent_state": {"position": [0.5, 3.3, -1.5], "rotation": [0, 0, 0, 1]}, "iou": 0.2},
        ],
        "distractors": [[4.0, 3.1, 2.0]],
    }
    goal.update(extra)
    return goal


def _episode(**extra):
    ep = {
        "episode_id": "7",
        "scene_id": SCENE,
        "start_position": [0.5, 2.9, 0.25],
        "start_rotation": ROT,
        "info": {},
        "object_category": "cabinet",
        "camera_spec": None,
    }
    ep.update(extra)
    return ep


def test_coin_reader_keeps_3d_start_rotation_view_points_and_distractors(tmp_path):
    write_json_gz(tmp_path / "val_seen" / "val_seen.json.gz", {"episodes": []})
    write_json_gz(
        tmp_path / "val_seen" / "content" / "TEEsavR23oF.json.gz",
        {"episodes": [_episode(object_instance_id=123)], "goals": {KEY: [_goal()]}},
    )
    (ep,) = read_coin(tmp_path, "val_seen")
    assert ep.info["habitat"] == {
        "start_position": [0.5, 2.9, 0.25],
        "start_rotation": pytest.approx(ROT),
        "view_points": [[1.5, 2.9, -1.0], [0.5, 3.3, -1.5]],
        "distractors": [[4.0, 3.1, 2.0]],
    }
    assert ep.start_position == pytest.approx((0.5, -0.25))  # the z-up fields stay 2-D
    assert ep.goal.view_points[1] == pytest.approx((0.5, 1.5))


def test_textnav_reader_keeps_3d_points_with_distractors_from_info(tmp_path):
    write_json_gz(
        tmp_path / "val" / "val_text.json.gz",
        {
            "episodes": [],
            "attribute_data": {
                "TEEsavR23oF_123": {"intrinsic_attributes": "A cabinet.", "extrinsic_attributes": "Upstairs."}
            },
        },
    )
    goal = _goal(image_goals=[])
    del goal["distractors"]  # IIN goals carry no distractors; the writer puts them in info
    ep = _episode(goal_object_id=123, goal_image_id=0, info={"distractors": [[4.0, 3.1, 2.0]]})
    write_json_gz(
        tmp_path / "val" / "content" / "TEEsavR23oF.json.gz", {"episodes": [ep], "goals": {KEY: goal}}
    )
    (loaded,) = read_textnav(tmp_path, "val")
    hab = loaded.info["habitat"]
    assert hab["start_position"] == [0.5, 2.9, 0.25] and hab["start_rotation"] == pytest.approx(ROT)
    assert hab["view_points"] == [[1.5, 2.9, -1.0], [0.5, 3.3, -1.5]]
    assert hab["distractors"] == [[4.0, 3.1, 2.0]]
    assert "distractors" not in loaded.info  # moved into the goal, not left twice


def test_malformed_view_point_names_the_field(tmp_path):
    goal = _goal(view_points=[{"agent_state": {"position": [1.5, 2.9]}}])
    write_json_gz(
        tmp_path / "val_seen" / "val_seen.json.gz",
        {"episodes": [_episode(object_instance_id=123)], "goals": {KEY: [goal]}},
    )
    with pytest.raises(DatasetError, match=r"view_points\[0\]\.agent_state\.position"):
        read_coin(tmp_path, "val_seen")


def _written_episode(text_goal=None):
    goal = Goal(123, (1.0, 2.0, 0.8), ((1.5, 1.0),), ((4.0, -2.0, 0.9),), (77,), "kitchen")
    cam = CameraSpec((1.0, 0.0, 1.2), 0.5, -0.1, 42.0, False)
    return Episode(
        "ep0",
        SCENE,
        "cabinet",
        goal,
        (0.5, -0.25),
        0.5,
        "",
        "Find the cabinet",
        cam,
        text_goal,
        "textnav" if text_goal else "coin",
        "val" if text_goal else "val_seen",
    )


@pytest.mark.parametrize("benchmark", ["coin", "textnav"])
def test_round_trip_points_match_the_world_fields_and_are_not_written_back(tmp_path, benchmark):
    if benchmark == "coin":
        write_coin([_written_episode()], tmp_path / "a", "val_seen")
        (ep,) = read_coin(tmp_path / "a", "val_seen")
    else:
        write_textnav([_written_episode(TextGoal("A cabinet.", "Near a fridge."))], tmp_path / "a", "val")
        (ep,) = read_textnav(tmp_path / "a", "val")
    hab = ep.info["habitat"]
    assert hab["start_position"] == pytest.approx(list(world_to_habitat((0.5, -0.25, 0.0))))
    assert hab["view_points"] == [pytest.approx(list(world_to_habitat((1.5, 1.0, 0.0))))]
    assert hab["distractors"] == [pytest.approx(list(world_to_habitat((4.0, -2.0, 0.9))))]
    # writing the read episode again does not copy the derived points into the file's info
    split = "val_seen" if benchmark == "coin" else "val"
    if benchmark == "coin":
        write_coin([ep], tmp_path / "b", split)
    else:
        write_textnav([ep], tmp_path / "b", split)
    (content,) = (tmp_path / "b" / split / "content").glob("*.json.gz")
    assert "habitat" not in read_json_gz(content)["episodes"][0]["info"]
