import json

import pytest

from procompnav.errors import DatasetError
from procompnav.sim.scenegraph import Relation, SceneGraph, SceneObject


def _obj(i, cat="cabinet"):
    return SceneObject(i, cat, {"color": "red"}, 0, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))


def test_round_trip(tmp_path):
    sg = SceneGraph("s", (_obj(1), _obj(2, "box")), relations=(Relation("on_top_of", 2, 1),))
    sg.save(tmp_path / "s.json")
    back = SceneGraph.load(tmp_path / "s.json")
    assert back.to_json() == sg.to_json()
    assert [o.id for o in back.of_category("cabinet")] == [1]
    assert back.relations_of(1) == [Relation("on_top_of", 2, 1)]


def test_bad_relation_kind_and_ids_are_dataset_errors(tmp_path):
    with pytest.raises(DatasetError, match="relation kind 'beside' is unknown"):
        Relation("beside", 1, 2)
    with pytest.raises(DatasetError, match=r"duplicate object ids \[1\]"):
        SceneGraph("s", (_obj(1), _obj(1)))
    with pytest.raises(DatasetError, match=r"unknown object ids \[9\]"):
        SceneGraph("s", (_obj(1),), relations=(Relation("next_to", 1, 9),))


def test_truncated_and_missing_field_name_file_and_field(tmp_path):
    p = tmp_path / "s.json"
    p.write_text('{"scene_id": "s", "objects": [')
    with pytest.raises(DatasetError, match="not valid JSON"):
        SceneGraph.load(p)
    p.write_text(json.dumps({"scene_id": "s", "objects": [{"id": 1, "category": "x"}]}))
    with pytest.raises(DatasetError, match=r"s.json: missing field 'objects\[0\].attributes'"):
        SceneGraph.load(p)


def test_a_box_or_room_with_the_wrong_number_of_coordinates_names_the_field(tmp_path):
    p = tmp_path / "s.json"
    good = SceneGraph("s", (_obj(1),)).to_json()
    bad_box = {**good, "objects": [{**good["objects"][0], "bbox_max": [1.0, 1.0]}]}
    p.write_text(json.dumps(bad_box))
    with pytest.raises(DatasetError, match=r"s.json: field 'objects\[0\].bbox_max' needs 3 numbers, got 2"):
        SceneGraph.load(p)
    bad_room = {**good, "rooms": [{"id": 0, "type": "kitchen", "bounds": [0, 0, 4]}]}
    p.write_text(json.dumps(bad_room))
    with pytest.raises(DatasetError, match=r"field 'rooms\[0\].bounds' needs 4 numbers, got 3"):
        SceneGraph.load(p)
    with pytest.raises(DatasetError, match=r"duplicate object ids \[1, 2\]"):
        SceneGraph("s", (_obj(1), _obj(2), _obj(1), _obj(2), _obj(3)))
