"""The smaller promises of issue 28 item 11: caps, exit codes, hints and what each command says."""

from __future__ import annotations

import logging
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from procompnav.cli import _print_event, main
from procompnav.eval.fakes import FakeDataset, fake_build_models

REPO = Path(__file__).resolve().parents[2]


def _run(argv, tmp_path, timeout=120):
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "PROCOMPNAV_CACHE": str(tmp_path / "cache")}
    return subprocess.run(
        [sys.executable, "-m", "procompnav", *argv], env=env, cwd=tmp_path, capture_output=True, text=True,
        timeout=timeout,
    )  # fmt: skip


@pytest.mark.parametrize(
    "argv",
    [
        ["benchmark", "--agents", "procompnav", "--splits", "val_seen", "--episodes", "100000000"],
        ["eval", "--agent", "procompnav", "--dataset", "prochouse:val_seen?n=100000000"],
        ["dataset", "generate", "--benchmark", "coin", "--split", "val_seen", "--episodes", "100000000"],
    ],
)
def test_a_split_too_large_to_generate_is_refused_before_anything_runs(tmp_path, argv):
    # it generated without end or progress; a subprocess, so that the old behaviour fails by timeout
    proc = _run([*argv, "--out", str(tmp_path / "out")], tmp_path, timeout=60)
    assert proc.returncode == 2, proc.stderr
    err = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "at most 10000" in err[0] and "seed" in err[0]
    assert not (tmp_path / "out").exists() and not (tmp_path / "cache").exists()


def _garbage_episode(cfg, episode, simulator, models, *, user=None, seed=0, progress=None):
    """Every question of the episode failed: the user server answered what is neither yes nor no."""
    from procompnav.eval.fakes import fake_run_episode

    record = fake_run_episode(cfg, episode, simulator, models, seed=seed)
    record["dialogue"] = [
        {"step": 10, "question": "Is it red?", "answer": "<html>502</html>", "tokens": 0,
         "kind": "yes_no", "value": None, "error": "reply is neither yes nor no"}
    ] if int(episode.episode_id[-1]) % 3 else []  # fmt: skip
    record["nq"] = 0
    return record


def test_a_run_whose_user_answered_no_question_exits_1_saying_so(tmp_path, monkeypatch, capsys):
    from procompnav.eval import runner

    real = runner.evaluate

    def on_fakes(cfg, dataset, agent, out, **kw):
        kw.update(episode_fn=_garbage_episode, models_fn=fake_build_models, episodes=None)
        return real(cfg, FakeDataset(n=10), agent, out, **kw)

    monkeypatch.setattr(runner, "evaluate", on_fakes)
    argv = [
        "eval",
        "--agent",
        "procompnav",
        "--dataset",
        "fake",
        "--no-progress",
        "--out",
        str(tmp_path / "r"),
    ]
    assert main(argv) == 1  # no episode errored, but nothing was measured
    err = capsys.readouterr().err
    assert "error: the user answered none of the 6 question(s) of this run" in err
    assert "measure a broken user" in err


def test_dataset_stats_of_a_coin_split_takes_its_episodes_dir(tmp_path, capsys):
    from procompnav.sim.formats.coin import write_coin
    from procompnav.sim.types import Episode, Goal

    goal = Goal(123, (1.0, 2.0, 0.8), ((1.5, 1.0),), ((4.0, -2.0, 0.9),), (77,), "kitchen")
    episodes = [
        Episode(f"ep{i}", "hm3d/val/x/x.basis.glb", "cabinet", goal, (0.5, -0.2 * i), 0.5) for i in range(3)
    ]
    write_coin(episodes, tmp_path / "CoIN-Bench", "val_seen")
    assert main(["dataset", "stats", "coin:val_seen"]) == 2
    assert "needs --episodes-dir" in capsys.readouterr().err
    assert main(["dataset", "stats", "coin:val_seen", "--episodes-dir", str(tmp_path / "CoIN-Bench")]) == 0
    assert "episodes: 3" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("user", "said", "not_said"),
    [
        ("vlm", "what the VLM user sees", "oracle"),
        ("oracle", "the oracle user answers from the scene's ground truth", "VLM"),
        ("human", "look at it to answer", "VLM"),
        ("llm", "the LLM user reads the target's description", "VLM"),
        ("my_users:grumpy", "my_users:grumpy", "VLM"),
    ],
)
def test_the_demo_says_who_sees_the_target_picture(capsys, user, said, not_said):
    _print_event("target_image", {"path": "t.png", "category": "desk", "user": user})
    line = capsys.readouterr().out.splitlines()[0]
    assert said in line and not_said not in line and "t.png" in line


# a reason a model wrote (a reasoner's why, a verifier's reply): it retitles the window, clears the
# screen, starts a C1 control sequence (CSI) and rings the bell
HOSTILE = "no match\x1b]0;pwned\x07\x1b[2J here\x9b31m"


@pytest.mark.parametrize(
    ("event", "payload"),
    [
        ("decision", {"step": 3, "candidate": 2, "termination": "rcj", "reason": HOSTILE}),
        ("re_explore", {"step": 3, "pool": 2, "reason": HOSTILE}),
        ("episode_start", {"episode_id": "e1", "category": HOSTILE}),
        ("target_image", {"path": "t.png", "category": HOSTILE, "user": "vlm"}),
        ("question", {"step": 3, "question": HOSTILE}),
        ("answer", {"step": 3, "answer": "", "error": HOSTILE}),
    ],
)
def test_the_demo_lines_show_model_written_text_escaped(capsys, event, payload):
    _print_event(event, payload)
    out = capsys.readouterr().out
    assert not any(c in out for c in "\x1b\x07\x9b"), repr(out)
    assert r"no match\x1b]0;pwned\x07\x1b[2J here\x9b31m" in out  # the visible text is kept


@pytest.mark.slow
def test_the_demo_passes_its_user_to_the_target_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PROCOMPNAV_CACHE", str(tmp_path / "cache"))
    fast = ["--set", "sim.width=96", "--set", "sim.height=96"]
    assert (
        main(["demo", "--no-gif", "--dataset", "prochouse:val_seen?n=1", "--out", str(tmp_path / "d"), *fast])
        == 0
    )
    [line] = [x for x in capsys.readouterr().out.splitlines() if "the user means" in x]
    assert "oracle user answers from the scene's ground truth" in line and "VLM" not in line


def test_the_bigger_split_hint_keeps_the_seed(caplog):
    from procompnav.eval.runner import _warn_about_sizes

    with caplog.at_level(logging.WARNING, logger="procompnav.eval.runner"):
        _warn_about_sizes(300, 50, "prochouse:val_seen?n=50&seed=3", 1, "local")
    assert "--dataset 'prochouse:val_seen?n=300&seed=3'" in caplog.text


def test_report_names_its_index_html(tmp_path, run_fake, capsys):
    run_fake(tmp_path / "run", n=2)
    assert main(["report", str(tmp_path / "run"), "--out", str(tmp_path / "rep"), "--maps", "0"]) == 0
    assert f"open: {tmp_path / 'rep' / 'index.html'}" in capsys.readouterr().out.splitlines()


def test_benchmark_progress_bars_say_which_cell_runs(tmp_path, capsys):
    from procompnav.eval.benchmark import run_matrix
    from procompnav.eval.fakes import fake_run_episode

    run_matrix(
        ["procompnav", "aiuta"], ["val_seen"], ["paper"], tmp_path, episodes=2, progress=True, report=False,
        dataset_fn=lambda split, n: FakeDataset(n=2), episode_fn=fake_run_episode, models_fn=fake_build_models,
    )  # fmt: skip
    err = capsys.readouterr().err
    assert "cell 1/2 procompnav (paper) val_seen" in err and "cell 2/2 aiuta (paper) val_seen" in err


def _fake_bin(folder: Path, name: str, body: str) -> None:
    path = folder / name
    path.write_text("#!/usr/bin/env bash\n" + body)
    path.chmod(path.stat().st_mode | stat.S_IEXEC)


def test_setup_waits_for_the_dpkg_lock_and_says_what_it_installs(tmp_path):
    bin_dir, log = tmp_path / "bin", tmp_path / "calls.log"
    bin_dir.mkdir()
    _fake_bin(bin_dir, "ldconfig", "exit 0\n")  # no Mesa EGL: setup installs it with apt-get
    _fake_bin(bin_dir, "apt-get", f'echo "apt-get $*" >> {log}\n')
    _fake_bin(bin_dir, "sudo", '"$@"\n')
    _fake_bin(bin_dir, "python3", f'echo "python3 $*" >> {log}; echo "PIP $*"\n')
    env = {**os.environ, "PATH": f"{bin_dir}:/usr/bin:/bin"}
    proc = subprocess.run(
        ["bash", str(REPO / "scripts" / "setup"), "test"], env=env, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    apt = [c for c in log.read_text().splitlines() if c.startswith("apt-get")]
    assert apt and all("-o DPkg::Lock::Timeout=300" in c for c in apt), apt
    lines = proc.stdout.splitlines()
    pips = [i for i, line in enumerate(lines) if line.startswith("PIP ")]
    assert len(pips) == 3  # pip itself, torch, the package with its extras
    for i in pips:  # each quiet pip call is announced by a line naming what it installs
        assert lines[i - 1].startswith("setup: "), lines
    assert any("torch==2.13.0" in line for line in lines if line.startswith("setup: Installing"))
    assert any("[models,ray,gym,wordllama,viz,dev]" in line for line in lines if line.startswith("setup:"))
