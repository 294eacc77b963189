"""Every script in benchmarks/ and scripts/ runs: ``--help`` does nothing else, tiny arguments finish.

Each Python script runs in a subprocess, as a user runs it, with the tree's sources first on the
path and a fresh dataset cache; the episode-playing ones get a one-episode dataset of 40 steps at
32 x 32 pixels, so a run takes seconds. Shell scripts install packages or run the whole suite,
so they are only parsed (``bash -n``).
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PY_SCRIPTS = sorted([*ROOT.glob("benchmarks/*.py"), *ROOT.glob("scripts/*.py")])
SHELL_SCRIPTS = sorted(
    p for p in (ROOT / "scripts").iterdir() if p.is_file() and p.read_text().startswith("#!/usr/bin/env bash")
)
# tiny episodes: small frames, the ray caster (no GL context), the offline models
SMALL = ["--set", "sim.width=32", "--set", "sim.height=32", "--set", "sim.renderer=raycast"]

# script -> its tiny arguments ({ds}: a one-episode 40-step dataset, {tmp}: a fresh directory,
# {frames}: bench_navigation's saved frames, {traces}: a trace directory, {run}: a run directory)
TINY: dict[str, list[str]] = {
    "benchmarks/bench_core.py": ["--sizes", "3", "--rcj-sizes", "3", "--pairs", "10", "--repeat", "1"],
    "benchmarks/bench_episode.py": ["-n", "1", "--dataset", "{ds}", "--all-cores", *SMALL],
    "benchmarks/bench_eval.py": ["--fake", "--episodes", "2", "--workers", "1", "--out", "{tmp}/run"],
    "benchmarks/bench_generate.py": ["--houses", "1", "--episodes", "1"],
    "benchmarks/bench_habitat.py": ["--frames", "2", "--steps", "2", "--size", "32"],
    "benchmarks/habitat_parity_diff.py": ["{run}", "{run}"],
    "benchmarks/measure_text_errors.py": ["build", "--records", "{run}", "--out", "{tmp}/questions.jsonl"],
    "benchmarks/habitat_sliding.py": ["--poses", "2", "--dataset", "{ds}"],
    "benchmarks/perturbed_start.py": [
        *("--agent", "first-detection", "--episodes", "1", "--dataset", "{ds}", "--out", "{tmp}/p", *SMALL),
    ],
    "benchmarks/bench_local_llm.py": [
        *("--skip-llm", "--episodes", "1", "--dataset", "{ds}", "--out", "{tmp}/llm", *SMALL),
    ],
    "benchmarks/bench_matrix.py": [
        *("--agents", "first-detection", "--episodes", "1", "--full-episodes", "1"),
        *("--full-splits", "val_seen", "--out", "{tmp}/bm", "--set", "sim.max_steps=40", *SMALL),
    ],
    "benchmarks/bench_navigation.py": [
        *("--houses", "1", "--steps", "4", "--timing-houses", "1", "--scan", "1", "--size", "32"),
        *("--pairs", "1", "--save-frames", "{tmp}/frames.npz"),
    ],
    "benchmarks/bench_perception.py": ["--episodes", "1", "--steps", "3", "--repeats", "2"],
    "benchmarks/bench_recording.py": ["-n", "1", "--dataset", "{ds}", "--all-cores", *SMALL],
    "benchmarks/bench_render.py": ["--frames", "2", "--raycast-frames", "1"],
    "benchmarks/bench_study.py": ["--dataset", "{ds}", "--out", "{tmp}/study"],
    "benchmarks/bench_vlfm_map.py": ["--frames", "{frames}", "--vlfm-maps", "", "--warmup", "1"],
    "scripts/compare_records.py": ["{run}", "{run}"],
    "scripts/config_fields.py": ["--preset", "robust", "--sections"],
    "scripts/fit_in_pool.py": ["{traces}", "{traces}", "--all"],
    "scripts/gen_config_docs.py": ["--check"],
    "scripts/interval_widths.py": ["{run}", "{run}", "--labels", "a", "b"],
    "scripts/trigger_traces.py": ["--dataset", "{ds}", "--episodes", "1", "--out", "{tmp}/traces"],
}
# what the tiny run must print (the script reached its numbers, not just its start)
PRINTS = {
    "benchmarks/bench_core.py": "RCJ run",
    "benchmarks/bench_episode.py": "wall per episode",
    "benchmarks/bench_eval.py": "episodes/min",
    "benchmarks/bench_generate.py": "per house (median)",
    "benchmarks/bench_habitat.py": "render",
    "benchmarks/habitat_parity_diff.py": "trajectories identical",
    "benchmarks/measure_text_errors.py": "questions ->",
    "benchmarks/habitat_sliding.py": "steps shortened",
    "benchmarks/perturbed_start.py": "start headings turned by",
    "benchmarks/bench_local_llm.py": "offline",
    "benchmarks/bench_matrix.py": "full matrix",
    "benchmarks/bench_navigation.py": "coverage over 1 houses",
    "benchmarks/bench_perception.py": "pool quality",
    "benchmarks/bench_recording.py": "records identical",
    "benchmarks/bench_render.py": "raycast",
    "benchmarks/bench_study.py": "whole study with instant answers",
    "benchmarks/bench_vlfm_map.py": "ours",
    "scripts/compare_records.py": "identical",
    "scripts/config_fields.py": "rcj.policy",
    "scripts/fit_in_pool.py": "agent.trigger.in_pool_weights",
    "scripts/gen_config_docs.py": "are current",
    "scripts/interval_widths.py": "houses",
    "scripts/trigger_traces.py": "",  # it prints nothing: its traces are checked below
}
NEEDS = {  # an optional extra or a simulator the suite does not install
    "benchmarks/bench_recording.py": "rerun",  # procompnav[viz]
    "benchmarks/bench_habitat.py": "habitat_sim",  # docs/habitat.md
    "benchmarks/habitat_sliding.py": "habitat_sim",
}


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _env(cache: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["PROCOMPNAV_CACHE"] = str(cache)
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _run(script: str, args: list[str], cwd: Path, cache: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(ROOT / script), *args],
        cwd=cwd,
        env=_env(cache),
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


def test_every_script_has_a_smoke_test():
    assert sorted(TINY) == [_name(p) for p in PY_SCRIPTS]


@pytest.mark.parametrize("script", PY_SCRIPTS, ids=_name)
def test_help_prints_the_usage_and_does_nothing_else(script, tmp_path):
    cache = tmp_path / "cache"
    done = _run(_name(script), ["--help"], tmp_path, cache)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: "), done.stdout[:300]
    assert not cache.exists() and list(tmp_path.iterdir()) == []  # nothing generated or written


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """A fresh cache, a one-episode 40-step dataset, a trace directory and a run directory."""
    root = tmp_path_factory.mktemp("scripts")
    cache = root / "cache"
    ds = root / "ds"
    gen = subprocess.run(
        [sys.executable, "-m", "procompnav", "dataset", "generate", "--benchmark", "coin"]
        + ["--split", "val_seen", "--episodes", "1", "--out", str(ds), "--set", "sim.max_steps=40"],
        env=_env(cache),
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert gen.returncode == 0, gen.stderr
    traces = root / "traces"
    traces.mkdir()
    # two counted candidates from step 10, the target (instance 7) among them from step 20
    rows = [[s, [3] if s < 20 else [3, 7]] if s >= 10 else [s, []] for s in range(0, 60)]
    record = {
        "episode_id": "e0",
        "target_id": 7,
        "extra": {"trace": {"columns": ["step", "mature_inst"], "rows": rows}},
    }
    (traces / "episodes.jsonl").write_text(json.dumps(record) + "\n")
    run = root / "run"
    made = _run("benchmarks/bench_eval.py", ["--fake", "--episodes", "2", "--out", str(run)], root, cache)
    assert made.returncode == 0, made.stderr
    return {"root": root, "cache": cache, "ds": ds, "traces": traces, "run": run}


@pytest.mark.parametrize("script", PY_SCRIPTS, ids=_name)
def test_tiny_arguments_run_to_the_end(script, world, tmp_path):
    name = _name(script)
    # on sys.path, not a stand-in that another test put into sys.modules (tests/sim/habitat fakes habitat_sim)
    if name in NEEDS and importlib.machinery.PathFinder.find_spec(NEEDS[name]) is None:
        pytest.skip(f"{name} needs {NEEDS[name]} (an optional extra)")
    frames = tmp_path / "frames.npz"
    if name == "benchmarks/bench_vlfm_map.py":  # its input: bench_navigation's frames
        nav = TINY["benchmarks/bench_navigation.py"]
        args = [a.replace("{tmp}", str(tmp_path)) for a in nav]
        made = _run("benchmarks/bench_navigation.py", args, tmp_path, world["cache"])
        assert made.returncode == 0, made.stderr[-2000:]
    values = {
        "{ds}": world["ds"],
        "{tmp}": tmp_path,
        "{frames}": frames,
        "{traces}": world["traces"],
        "{run}": world["run"],
    }
    args = []
    for arg in TINY[name]:
        for key, value in values.items():
            arg = arg.replace(key, str(value))
        args.append(arg)
    done = _run(name, args, tmp_path, world["cache"])
    assert done.returncode == 0, (done.stdout[-2000:], done.stderr[-3000:])
    assert PRINTS[name] in done.stdout, done.stdout[-2000:]
    assert "Traceback" not in done.stderr, done.stderr[-3000:]
    if name == "scripts/trigger_traces.py":
        (line,) = (tmp_path / "traces" / "episodes.jsonl").read_text().splitlines()
        assert len(json.loads(line)["extra"]["trace"]["rows"]) == 40  # one row per step


@pytest.mark.parametrize("script", SHELL_SCRIPTS, ids=_name)
def test_shell_scripts_parse_and_say_how_to_run_them(script):
    done = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    header = script.read_text().splitlines()[1]
    assert header.startswith("# ") and len(header) > 10  # the line that says what it does


def test_fit_in_pool_without_a_counted_candidate_says_so(tmp_path):
    empty = tmp_path / "traces"
    empty.mkdir()
    record = {"episode_id": "e0", "target_id": 7, "extra": {"trace": {"columns": ["step", "mature_inst"]}}}
    record["extra"]["trace"]["rows"] = [[s, []] for s in range(20)]
    (empty / "episodes.jsonl").write_text(json.dumps(record) + "\n")
    done = _run("scripts/fit_in_pool.py", [str(empty)], tmp_path, tmp_path / "cache")
    assert done.returncode == 2 and done.stderr.startswith("error: ") and "Traceback" not in done.stderr


def test_the_scripts_type_check(tmp_path):
    # scripts/check runs mypy on src, benchmarks and scripts; this keeps the scripts in CI's view
    pytest.importorskip("mypy")
    scripts = [str(p.relative_to(ROOT)) for p in PY_SCRIPTS]
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path / "mypy"), *scripts],
        cwd=ROOT,
        env=_env(tmp_path / "cache"),
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stdout[-3000:]
