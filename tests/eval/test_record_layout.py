"""Record layout 2 (rounds point at the dialogue) and the readers of layout-1 records."""

import copy
import json
import runpy
import sys
from pathlib import Path

import pytest

from procompnav.agents.record import RECORD_VERSION, EpisodeRecord, round_answer, upgrade_record
from procompnav.errors import EvaluationError
from procompnav.eval.html_report import _rounds_html
from procompnav.eval.records import RecordStore, read_records

ROOT = Path(__file__).resolve().parents[2]

Q1 = "Does this [book] have the following property?\nPROPERTY: [green color]"
Q2 = "Does this [book] have the following property?\nPROPERTY: [a nightstand under it]"


def _entry(question, attribute, answer, value, error=None, unanswerable=False):
    return {
        "step": 272,
        "kind": "yes_no",
        "question": question,
        "attribute": attribute,
        "answer": answer,
        "value": value,
        "tokens": 0 if error else 1,
        "error": error,
        "unanswerable": unanswerable,
    }


def _round(question, answer, value, error=None, pool=(1, 2, 3)):
    return {
        "pool": list(pool),
        "core": [1],
        "remainder": [2, 3],
        "chosen_attribute": "green color",
        "question": question,
        "answer": answer,
        "answer_value": None if error else value,
        "answer_error": error,
        "answer_tokens": 0 if error else 1,
        "note": "",
        "run": 0,
        "step": 272,
    }


def old_record(episode_id="e1"):
    """A layout-1 record (no record_version) as procompnav wrote it before layout 2, trimmed."""
    return {
        "episode_id": episode_id,
        "scene_id": "s0",
        "agent": "procompnav",
        "seed": 7,
        "success": True,
        "nq": 1,
        "rl": 1,
        "dialogue": [
            _entry(Q1, "green color", "No", False),
            _entry(Q2, "a nightstand under it", "", None, error="timeout"),
        ],
        "rounds": [
            _round(Q1, "No", False),
            _round(Q2, "", None, error="timeout"),
            # a round that asked nothing (TextNav's and the belief policy's stop rounds)
            {**_round(None, None, None), "answer_tokens": 0, "note": "one candidate left"},
        ],
        "extra": {
            "notes": {
                "rcj_runs": [
                    {
                        "run": 0,
                        "facts": [{"attribute": "green color", "answer": False}],
                        "status": "user_error",
                    }
                ]
            }
        },
    }


def test_upgrade_points_rounds_and_facts_at_the_dialogue_and_drops_the_copies():
    old = old_record()
    new = upgrade_record(copy.deepcopy(old))
    assert new["record_version"] == RECORD_VERSION == 2
    assert [r.get("dialogue_index") for r in new["rounds"]] == [0, 1, None]
    for rnd in new["rounds"]:
        assert not {"question", "answer", "answer_value", "answer_error", "answer_tokens"} & set(rnd)
    assert new["extra"]["notes"]["rcj_runs"][0]["fact_entries"] == [0]
    assert "facts" not in new["extra"]["notes"]["rcj_runs"][0]
    assert new["dialogue"] == old["dialogue"]  # the one record of questions and answers
    # round_answer reads back exactly what layout 1 stored in the round
    for before, after in zip(old["rounds"][:2], new["rounds"][:2], strict=True):
        assert round_answer(new, after) == {k: before[k] for k in round_answer(new, after)}
    assert round_answer(new, new["rounds"][2]) is None
    assert upgrade_record(new) is new  # a current record is left as it is


def test_a_round_whose_copy_disagrees_with_the_dialogue_keeps_it():
    old = old_record()
    old["rounds"][0]["answer_value"] = True  # the round says yes, the dialogue no
    new = upgrade_record(old)
    assert "dialogue_index" not in new["rounds"][0] and new["rounds"][0]["answer_value"] is True
    assert round_answer(new, new["rounds"][0])["answer_value"] is True


def test_textnav_goal_facts_that_nobody_was_asked_about_stay_facts():
    old = old_record()
    old["dialogue"], old["rounds"] = [], []
    old["extra"]["notes"]["rcj_runs"][0]["facts"] = [{"attribute": "red color", "answer": True}]
    run = upgrade_record(old)["extra"]["notes"]["rcj_runs"][0]
    assert run["facts"] == [{"attribute": "red color", "answer": True}] and "fact_entries" not in run


def test_reader_and_store_read_an_old_run_dir_and_resume_it(tmp_path):
    (tmp_path / "episodes.jsonl").write_text(json.dumps(old_record("e1")) + "\n")
    (rec,) = read_records(tmp_path)
    assert rec["record_version"] == 2 and rec["rounds"][0]["dialogue_index"] == 0
    assert EpisodeRecord.from_dict(old_record("e1")).rounds == rec["rounds"]
    with RecordStore(tmp_path) as store:  # resume: the old episode is done, a new one appends
        assert ("e1", "procompnav", 7) in store
        assert store.append(EpisodeRecord(episode_id="e2", scene_id="s0", agent="procompnav").to_dict())
    recs = read_records(tmp_path)
    assert [r["episode_id"] for r in recs] == ["e1", "e2"]
    assert {r["record_version"] for r in recs} == {2}
    # the old line itself is not rewritten
    assert "record_version" not in json.loads((tmp_path / "episodes.jsonl").read_text().splitlines()[0])


def test_a_record_of_a_newer_layout_is_refused_with_the_way_out(tmp_path):
    (tmp_path / "episodes.jsonl").write_text(json.dumps({**old_record(), "record_version": 99}) + "\n")
    with pytest.raises(EvaluationError, match="record_version 99.*upgrade to read it"):
        read_records(tmp_path)


def test_the_html_rounds_table_reads_answers_from_the_dialogue():
    new = upgrade_record(old_record())
    new["dialogue"][0]["answer"] = "Nope"  # only the dialogue holds it now
    assert "<td>Nope</td>" in _rounds_html(new)


def _compare(before, after, capsys):
    argv = sys.argv
    sys.argv = ["compare_records.py", str(before), str(after)]
    try:
        with pytest.raises(SystemExit) as done:
            runpy.run_path(str(ROOT / "scripts" / "compare_records.py"), run_name="__main__")
    finally:
        sys.argv = argv
    return done.value.code, capsys.readouterr().out


def test_compare_records_matches_an_old_layout_run_with_the_same_behaviour_in_layout_2(tmp_path, capsys):
    before, after = tmp_path / "before", tmp_path / "after"
    before.mkdir(), after.mkdir()
    (before / "episodes.jsonl").write_text(json.dumps(old_record()) + "\n")
    (after / "episodes.jsonl").write_text(json.dumps(upgrade_record(old_record())) + "\n")
    code, out = _compare(before, after, capsys)
    assert code == 0 and "1 identical" in out
    changed = upgrade_record(old_record())
    changed["dialogue"][0]["answer"] = "Yes"  # the behaviour differs: the check must see it
    (after / "episodes.jsonl").write_text(json.dumps(changed) + "\n")
    code, out = _compare(before, after, capsys)
    assert code == 1 and "1 different" in out
