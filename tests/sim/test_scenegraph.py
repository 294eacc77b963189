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
