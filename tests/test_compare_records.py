"""scripts/compare_records.py: the equal-records check that refactors are held to."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "compare_records.py"


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("compare_records", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _record(episode: str, success: bool, wall: float) -> dict[str, Any]:
    return {
        "episode_id": episode,
        "agent": "procompnav",
        "seed": 0,
        "success": success,
        "dialogue": [{"question": "Is it red?", "answer": "yes"}],
        "timings": {"total": wall},
        "runtime": {"cpu_s": wall},
    }


def _run(tmp_path: Path, name: str, records: list[dict[str, Any]], tail: str = "") -> Path:
    run = tmp_path / name
    run.mkdir()
    lines = "".join(json.dumps(r) + "\n" for r in records)
    (run / "episodes.jsonl").write_text(lines + tail)
    return run


def test_equal_apart_from_timings_and_order(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cr = _load()
    before = _run(tmp_path, "a", [_record("e1", True, 1.0), _record("e2", False, 2.0)])
    # Another worker order, other timings, and a truncated last line as an interrupted run leaves.
    after = _run(tmp_path, "b", [_record("e2", False, 9.0), _record("e1", True, 7.0)], tail='{"episode')
    assert cr.main([str(before), str(after)]) == 0
    assert "2 identical, 0 different, 0 unmatched" in capsys.readouterr().out


def test_a_changed_field_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cr = _load()
    changed = _record("e1", True, 1.0)
    changed["dialogue"][0]["answer"] = "no"
    before = _run(tmp_path, "a", [_record("e1", True, 1.0)])
    after = _run(tmp_path, "b", [changed])
    assert cr.main([str(before), str(after)]) == 1
    out = capsys.readouterr().out
    assert "dialogue[0].answer: 'yes' != 'no'" in out
    assert cr.main([str(before), str(after), "--ignore", "dialogue"]) == 0


def test_subset_only_with_the_flag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cr = _load()
    before = _run(tmp_path, "a", [_record("e1", True, 1.0), _record("e2", False, 2.0)])
    after = _run(tmp_path, "b", [_record("e1", True, 3.0)])
    assert cr.main([str(before), str(after)]) == 1
    assert "only in before" in capsys.readouterr().out
    assert cr.main([str(before), str(after), "--subset"]) == 0
    extra = _run(tmp_path, "c", [_record("e3", True, 3.0)])
    assert cr.main([str(before), str(extra), "--subset"]) == 1  # an episode BEFORE lacks still fails


def test_not_a_run_directory(tmp_path: Path) -> None:
    cr = _load()
    with pytest.raises(SystemExit, match="is .* a run directory"):
        cr.main([str(tmp_path), str(tmp_path)])


def test_the_run_id_is_not_behaviour(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # records written before they carried their run's id compare equal to the same behaviour after
    cr = _load()
    before = _run(tmp_path, "a", [_record("e1", True, 1.0)])
    after = _run(tmp_path, "b", [{**_record("e1", True, 1.0), "run_id": "0123456789abcdef"}])
    assert cr.main([str(before), str(after)]) == 0
    assert "1 identical" in capsys.readouterr().out
