"""benchmarks/measure_text_errors.py build: a larger question set keeps an earlier one's ids."""

import importlib.util
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _module():
    path = ROOT / "benchmarks" / "measure_text_errors.py"
    spec = importlib.util.spec_from_file_location("measure_text_errors", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("measure_text_errors", module)
    spec.loader.exec_module(module)
    return module


def _record(agent, attributes):
    # target 11 of prochouse-s0 is a desk (the first question of docs/measured/questions.jsonl)
    return {
        "episode_id": "val_seen-prochouse-s0-0",
        "scene_id": "prochouse-s0",
        "target_id": 11,
        "object_category": "desk",
        "agent": agent,
        "seed": 0,
        "dialogue": [
            {"kind": "yes_no", "attribute": a, "unanswerable": False, "value": True} for a in attributes
        ],
    }


def _write_run(path, records):
    path.mkdir()
    (path / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")


def test_build_on_a_base_keeps_its_rows_and_ids_and_appends_new_questions_by_agent(tmp_path):
    m = _module()
    base = tmp_path / "base.jsonl"
    old = [json.loads(line) for line in (ROOT / "docs/measured/questions.jsonl").read_text().splitlines()[:2]]
    base.write_text("".join(json.dumps(r) + "\n" for r in old), encoding="utf-8")
    run = tmp_path / "robust"
    # the base's first question again (other spacing and case), a new one, and a size question
    _write_run(run, [_record("procompnav", ["a Pink tall chair  next to it", "made of wood", "large size"])])
    out = tmp_path / "questions.jsonl"
    assert m.build([run], out, 0, base) == 4
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert rows[:2] == old  # the earlier set, ids unchanged: its answers stay valid
    assert [(r["id"], r["attribute"], r["kind"], r["source"], r["agent"]) for r in rows[2:]] == [
        (2, "made of wood", "material", "robust", "procompnav"),
        (3, "large size", "size", "robust", "procompnav"),
    ]
    # the truth is the oracle user's: the desk is large and metal
    assert [r["truth"] for r in rows[2:]] == [False, True]


def test_table_counts_each_kind_and_each_source_run_apart():
    m = _module()
    q = [
        {"id": 0, "scene_id": "s", "target_id": 1, "kind": "colour", "truth": True, "source": "a"},
        {"id": 1, "scene_id": "s", "target_id": 2, "kind": "size", "truth": False, "source": "b"},
        {"id": 2, "scene_id": "s", "target_id": 3, "kind": "size", "truth": True, "source": "b"},
    ]
    answers = [
        {"role": "user", "id": 0, "value": False, "seconds": 1.0, "calls": 1},
        {"role": "user", "id": 1, "value": False, "seconds": 1.0, "calls": 1},
        {"role": "user", "id": 2, "value": None, "seconds": 1.0, "calls": 2},  # undecided: not an answer
    ]
    per = m.table(q, answers)["roles"]["user"]
    assert (per["colour"]["wrong"], per["size"]["wrong"], per["size"]["undecided"]) == (1, 0, 1)
    assert per["attribute"]["questions"] == 2  # material, shape and size pooled
    assert (per["all from a"]["questions"], per["all from b"]["questions"]) == (1, 2)
    assert per["all from b"]["decided"] == 1 and per["all"]["wrong"] == 1
    # one-sided: the false "no" on the one decided true question, no false "yes" on the false one
    assert (per["all"]["false_no_rate"], per["all"]["false_yes_rate"]) == (1.0, 0.0)
