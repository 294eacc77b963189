"""A plug-in that does not import stops `eval` and `demo` with exit 2, one line, nothing written (issue 28 item 7)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from procompnav.cli import main

REPO = Path(__file__).resolve().parents[1]
EVAL = ["eval", "--dataset", "prochouse:val_seen?n=1", "--no-progress"]


def _one_error_line(text):
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


@pytest.mark.parametrize(
    "argv",
    [
        ["--agent", "nosuch.mod:X"],
        ["--agent", "procompnav", "--user", "nosuch.mod:f"],
        ["--agent", "procompnav", "--set", "models.entailment=nosuch.mod:NLI"],
        ["--agent", "procompnav:NoSuchClass"],
    ],
)
def test_eval_with_a_plugin_that_does_not_import_records_nothing(tmp_path, capsys, argv):
    out = tmp_path / "run"
    assert main([*EVAL, *argv, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    line = _one_error_line(captured.err)
    assert "cannot import module 'nosuch.mod'" in line or "has no attribute 'NoSuchClass'" in line
    assert not out.exists() and "episodes" not in captured.out


def test_demo_with_a_user_that_does_not_import_writes_nothing(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--user", "nosuch.mod:f", "--no-gif", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    line = _one_error_line(captured.err)
    assert line.startswith("error: user 'nosuch.mod:f': cannot import module 'nosuch.mod'")
    assert not out.exists() and captured.out == ""


def test_a_plugin_whose_own_code_fails_to_import_is_one_line(tmp_path, capsys, monkeypatch):
    (tmp_path / "broken_agent.py").write_text("raise RuntimeError('needs a GPU\\nsecond line')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert main([*EVAL, "--agent", "broken_agent:Agent", "--out", str(tmp_path / "run")]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "RuntimeError: needs a GPU" in line and not (tmp_path / "run").exists()


def test_the_example_agent_run_outside_the_repository_stops_with_exit_2(tmp_path):
    # the case: 4 errored records and exit 1; the examples are importable only from the repository
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    argv = [*EVAL, "--agent", "examples.plugins.agent:NearestCandidateAgent", "--out", str(tmp_path / "run")]
    proc = subprocess.run(
        [sys.executable, "-m", "procompnav", *argv], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 2, proc.stderr
    line = _one_error_line(proc.stderr)
    assert "cannot import module 'examples.plugins.agent'" in line
    assert not (tmp_path / "run").exists() and proc.stdout == ""
