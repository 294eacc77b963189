"""The real pipeline through the harness: ProcHouse episodes, offline models, oracle user."""

import pytest
from PIL import Image

pytest.importorskip("procompnav.sim.datasets")
pytest.importorskip("procompnav.backends.factory")

from procompnav.cli import main
from procompnav.config import load_config  # noqa: E402
from procompnav.eval.records import read_records  # noqa: E402
from procompnav.eval.report import write_report  # noqa: E402
from procompnav.eval.runner import evaluate  # noqa: E402
from procompnav.sim.frames import world_to_habitat  # noqa: E402

FAST = ["sim.width=96", "sim.height=96"]
SPEC = "prochouse:val_seen?n=2"


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    # generated splits go to a temporary cache (spawned workers inherit the variable)
    monkeypatch.setenv("PROCOMPNAV_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.mark.slow
def test_real_eval_one_vs_two_workers_and_report(tmp_path, stable):
    cfg = load_config(None, FAST)
    s1 = evaluate(cfg, SPEC, "procompnav", tmp_path / "w1", episodes=2, workers=1, progress=False)
    s2 = evaluate(cfg, SPEC, "procompnav", tmp_path / "w2", episodes=2, workers=2, progress=False)
    r1, r2 = read_records(tmp_path / "w1"), read_records(tmp_path / "w2")
    assert s1.episodes == s2.episodes == 2 and s1.errors == 0, [r["error"] for r in r1]
    assert stable(r1) == stable(r2)
    assert all(r["trajectory"] and r["steps"] > 0 for r in r1)
    files = write_report([tmp_path / "w1"], tmp_path / "rep", maps=1)
    assert any(n.startswith("maps/") for n in files)


@pytest.mark.slow
def test_demo_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    rc = main(["demo", "--out", str(out), "--dataset", SPEC, *[a for kv in FAST for a in ("--set", kv)]])
    printed = capsys.readouterr().out
    assert rc == 0, printed
    assert "map:" in printed and "gif:" in printed
    with Image.open(out / "map.png") as im:
        assert im.size[0] > 100
    with Image.open(out / "episode.gif") as im:
        assert im.n_frames > 1


def _tight_spot(data, cfg):
    """A floor point of the dataset's house 0.05-0.1 m from the nearest obstacle (x, y)."""
    import numpy as np

    from procompnav.sim.prochouse.navgrid import obstacle_rects, point_rect_distance
    from procompnav.sim.prochouse.scene_io import load_scene

    house = load_scene(data / "scenes", "prochouse-s0")
    xs, ys = np.meshgrid(np.arange(0.3, house.width - 0.3, 0.05), np.arange(0.3, house.depth - 0.3, 0.05))
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    d = point_rect_distance(pts, obstacle_rects(house, cfg.sim.agent_height)).min(axis=1)
    assert cfg.sim.agent_radius > 0.1
    return tuple(pts[np.flatnonzero((d > 0.05) & (d < 0.1))[0]])


@pytest.mark.slow
def test_cli_eval_exit_code_1_when_an_episode_errors_and_resume(tmp_path, capsys):
    import gzip
    import json

    from procompnav.sim.datasets import generate_dataset

    cfg = load_config(None, FAST)
    data = tmp_path / "data"
    generate_dataset("coin", "val_seen", 2, 0, data, cfg.sim)
    (path,) = (data / "val_seen" / "content").glob("*.json.gz")
    content = json.loads(gzip.open(path).read())
    # a start that clears the obstacles for the agent the dataset claims (radius 0.02 m) but not
    # for the run's (cfg.sim.agent_radius): the load-time checks pass, the simulator's reset fails
    manifest = json.loads((data / "dataset.json").read_text())
    manifest["config"]["agent_radius"] = 0.02
    (data / "dataset.json").write_text(json.dumps(manifest))
    content["episodes"][1]["start_position"] = list(world_to_habitat((*_tight_spot(data, cfg), 0.0)))
    path.write_bytes(gzip.compress(json.dumps(content).encode()))
    argv = [
        "eval",
        "--agent",
        "first-detection",
        "--dataset",
        str(data),
        "--out",
        str(tmp_path / "run"),
        "--no-progress",
        *[a for kv in FAST for a in ("--set", kv)],
    ]
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert "errors 1" in captured.out and "errored" in captured.err
    recs = read_records(tmp_path / "run")
    assert [bool(r["error"]) for r in sorted(recs, key=lambda r: r["episode_id"])] == [False, True]
    assert main(argv) == 1  # resume: nothing re-run, nothing duplicated
    assert len(read_records(tmp_path / "run")) == 2
    assert main([*argv, "--set", "rcj.tau=0.5"]) == 2  # a different config refuses to resume
    assert "different configuration" in capsys.readouterr().err


@pytest.mark.slow
def test_human_demo_shows_the_target_first_and_says_when_input_ends(tmp_path, capsys, monkeypatch):
    import io

    out = tmp_path / "demo"
    args = ["demo", "--user", "human", "--no-gif", "--out", str(out), "--dataset", SPEC]
    args += [
        a
        for kv in [*FAST, "user.target_image_width=64", "user.target_image_height=48"]
        for a in ("--set", kv)
    ]
    monkeypatch.setattr("sys.stdin", io.StringIO(""))  # the input ends before the first answer
    rc = main(args)
    printed = capsys.readouterr().out
    assert rc in (0, 1), printed
    lines = printed.splitlines()
    # a person answers from the picture: the line says so (not "what the VLM user sees")
    target_line = next(i for i, ln in enumerate(lines) if "look at it to answer the questions" in ln)
    first_question = next(i for i, ln in enumerate(lines) if ln.startswith("Robot:"))
    assert lines[0].startswith("Episode ") and target_line == 1 < first_question
    assert str(out / "target.png") in lines[target_line] and "Exploring the house" in lines[target_line + 1]
    with Image.open(out / "target.png") as im:
        assert im.size == (64, 48)
    assert printed.count("(end of input:") == 1  # said once, where it happens
    assert f"target: {out / 'target.png'}" in printed


@pytest.mark.slow
def test_an_unreadable_scene_file_is_a_dataset_error_not_per_episode_errors(tmp_path, capsys):
    from procompnav.sim.datasets import generate_dataset

    cfg = load_config(None, FAST)
    data = tmp_path / "data"
    generate_dataset("coin", "val_seen", 2, 0, data, cfg.sim)
    houses = sorted(data.rglob("*.house.json"))
    assert houses
    for house in houses:
        house.write_text(house.read_text()[:100])  # truncated (a half-copied dataset)
    argv = ["eval", "--agent", "first-detection", "--dataset", str(data), "--out", str(tmp_path / "run")]
    argv += ["--no-progress", *[a for kv in FAST for a in ("--set", kv)]]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "error:" in err and ".house.json" in err and "Traceback" not in err
    # found when the dataset loads, before the run directory exists: nothing recorded
    assert not (tmp_path / "run" / "episodes.jsonl").exists() or read_records(tmp_path / "run") == []
