import json

import pytest
import yaml

from procompnav import __version__
from procompnav.cli import build_parser, main


def test_help_lists_commands(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cmd in ("demo", "eval", "report", "dataset", "doctor", "config", "view"):
        assert cmd in out


def test_version(capsys):
    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out


def test_no_command_is_usage_error(capsys):
    assert main([]) == 2


def test_config_show_resolves_preset_and_overrides(capsys):
    assert main(["config", "show", "--preset", "paper", "--set", "rcj.tau=0.7"]) == 0
    data = yaml.safe_load(capsys.readouterr().out)
    assert data["rcj"]["tau"] == 0.7 and data["agent"]["name"] == "procompnav"


def test_config_presets_lists_each_with_what_it_sets(capsys):
    assert main(["config", "presets"]) == 0
    rows = dict(line.split(None, 1) for line in capsys.readouterr().out.splitlines())
    assert rows["tau_0.7"] == "App. G: refinement threshold tau = 0.7."  # not cut at "App."
    assert rows["paper"].startswith("The paper's default configuration (ProCompNav, Sec. 5.1")
    assert all(text.strip() for text in rows.values())


@pytest.mark.parametrize(
    "argv, message",
    [
        (["config", "show", "--set", "rcj.tau=2"], "rcj.tau"),
        (["config", "show", "--set", "nonsense"], "section.field=value"),
        (["config", "show", "--set", "rcj.nope=1"], "unknown field"),
        (["config", "show", "--preset", "no_such_preset"], "unknown preset"),
    ],
)
def test_bad_config_exits_2_with_message(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_bad_arguments_exit_2(capsys):
    assert main(["eval", "--agent", "nobody", "--dataset", "x", "--out", "y"]) == 2
    assert main(["eval", "--agent", "procompnav", "--dataset", "x", "--out", "y", "--shard", "9/2"]) == 2
    assert "shard" in capsys.readouterr().err


def test_eval_parser_has_the_documented_options():
    args = build_parser().parse_args(
        [
            "eval",
            "--agent",
            "aiuta",
            "--dataset",
            "prochouse:val_seen",
            "--episodes",
            "3",
            "--seed",
            "1",
            "--workers",
            "2",
            "--user",
            "oracle",
            "--preset",
            "paper",
            "--set",
            "rcj.tau=0.9",
            "--backend",
            "ray",
            "--ray-address",
            "auto",
            "--episodes-dir",
            "e",
            "--scenes-dir",
            "s",
            "--force",
            "--shard",
            "0/2",
            "--out",
            "run",
        ]
    )
    assert args.agent == "aiuta" and args.workers == 2 and args.shard == "0/2" and args.force


def test_report_command(tmp_path, capsys):
    from procompnav.eval.records import RecordStore

    with RecordStore(tmp_path / "run") as store:
        store.append(
            {
                "episode_id": "e",
                "agent": "procompnav",
                "seed": 0,
                "split": "val_seen",
                "success": True,
                "spl": 0.5,
                "nq": 2,
                "rl": 4,
                "steps": 100,
            }
        )
    assert main(["report", str(tmp_path / "run"), "--out", str(tmp_path / "rep"), "--maps", "1"]) == 0
    assert "Table 1" in capsys.readouterr().out
    assert (tmp_path / "rep" / "maps" / "run" / "e.png").exists()
    assert main(["report", str(tmp_path / "missing"), "--out", str(tmp_path / "rep")]) == 2


def test_config_show_preset_with_a_dot_in_its_name(capsys):
    assert main(["config", "show", "--preset", "tau_0.7"]) == 0
    assert yaml.safe_load(capsys.readouterr().out)["rcj"]["tau"] == 0.7


def test_a_dead_worker_exits_1_not_2(monkeypatch, capsys):
    from procompnav import cli
    from procompnav.errors import WorkerCrashed

    def crash(args):
        raise WorkerCrashed("a worker process died")

    monkeypatch.setitem(cli.COMMANDS, "doctor", crash)
    assert cli.main(["doctor"]) == 1
    assert "a worker process died" in capsys.readouterr().err


def _fake_run(out, *overrides, n=4):
    from procompnav.config import load_config
    from procompnav.eval.fakes import FakeDataset, fake_build_models, fake_run_episode
    from procompnav.eval.runner import evaluate

    evaluate(
        load_config(None, list(overrides)),
        FakeDataset(n=n),
        "procompnav",
        out,
        episode_fn=fake_run_episode,
        models_fn=fake_build_models,
        progress=False,
    )


@pytest.fixture
def bin_widths(monkeypatch):
    """The termination-histogram bin widths ``report`` plots with."""
    from procompnav.eval import report

    seen = []
    real = report.plot_termination_histogram

    def spy(runs, path, bin_width=100):
        seen.append(bin_width)
        return real(runs, path, bin_width)

    monkeypatch.setattr(report, "plot_termination_histogram", spy)
    return seen


def test_report_defaults_come_from_each_runs_saved_eval_config(tmp_path, capsys, bin_widths, caplog):
    _fake_run(tmp_path / "a", "eval.maps_limit=1", "eval.step_bin=50")
    _fake_run(tmp_path / "b", "eval.maps_limit=3")
    argv = ["report", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "rep")]
    assert main([*argv, "--labels", "a", "b"]) == 0
    assert len(list((tmp_path / "rep" / "maps" / "a").iterdir())) == 1  # a's eval.maps_limit
    assert len(list((tmp_path / "rep" / "maps" / "b").iterdir())) == 3  # b's own
    assert bin_widths == [50]  # the first run's eval.step_bin; b's (100) differs: a warning
    assert any("eval.step_bin [50, 100]" in r.getMessage() for r in caplog.records)


def test_report_flags_override_the_saved_config(tmp_path, capsys, bin_widths):
    _fake_run(tmp_path / "a", "eval.maps_limit=1", "eval.step_bin=50")
    run = ["report", str(tmp_path / "a"), "--labels", "a"]
    assert main([*run, "--out", str(tmp_path / "rep"), "--maps", "2", "--step-bin", "25"]) == 0
    assert len(list((tmp_path / "rep" / "maps" / "a").iterdir())) == 2 and bin_widths == [25]
    assert main([*run, "--out", str(tmp_path / "r0"), "--maps", "0"]) == 0
    assert not (tmp_path / "r0" / "maps").exists()
    assert main([*run, "--out", str(tmp_path / "r1"), "--step-bin", "0"]) == 2
    assert "step_bin" in capsys.readouterr().err


def test_report_without_a_saved_config_uses_the_eval_defaults(tmp_path, capsys, bin_widths):
    from procompnav.eval.config import EvalConfig
    from procompnav.eval.records import RecordStore

    with RecordStore(tmp_path / "run") as store:  # records only, no config.yaml
        for i in range(EvalConfig().maps_limit + 2):
            store.append({"episode_id": f"e{i}", "agent": "procompnav", "seed": 0, "steps": 10})
    assert main(["report", str(tmp_path / "run"), "--out", str(tmp_path / "rep")]) == 0
    assert len(list((tmp_path / "rep" / "maps" / "run").iterdir())) == EvalConfig().maps_limit
    assert bin_widths == [EvalConfig().step_bin]


def test_python_dash_m_procompnav_runs_the_cli():
    import os
    import subprocess
    import sys
    from pathlib import Path

    src = str(Path(__file__).resolve().parents[1] / "src")
    env = dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run(
        [sys.executable, "-m", "procompnav", "--version"], env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0 and proc.stdout.startswith("procompnav ")


def test_verbose_after_the_command_and_demo_help_shows_defaults(capsys):
    parser = build_parser()
    assert parser.parse_args(["config", "show", "-v"]).verbose == 1
    assert parser.parse_args(["-vv", "config", "show"]).verbose == 2
    assert parser.parse_args(["config", "show"]).verbose == 0
    assert main(["demo", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: oracle" in text and "(default: procompnav_demo)" in text and "(default: 0)" in text


def test_undefined_numbers_print_as_a_dash():
    from procompnav.cli import _num, _pct

    assert _num(float("nan"), ".2f") == "–" and _num(None, ".2f") == "–" and _num(1.234, ".2f") == "1.23"
    assert _pct(0.456) == "45.6" and _pct(float("nan")) == "–"


def test_dataset_generate_refuses_zero_episodes(tmp_path, capsys):
    rc = main(
        [
            "dataset",
            "generate",
            "--benchmark",
            "coin",
            "--split",
            "val_seen",
            "--episodes",
            "0",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 2 and "at least 1 episode" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_generating_a_split_is_said_without_verbose(tmp_path, caplog):
    import logging

    from procompnav.cli import main
    from procompnav.sim.datasets import load_dataset

    assert main(["config", "presets"]) == 0  # any command sets the level
    assert logging.getLogger("procompnav.sim.datasets").getEffectiveLevel() <= logging.INFO
    with caplog.at_level(logging.INFO, logger="procompnav.sim.datasets"):
        load_dataset("prochouse:val_seen?n=2", cache_dir=tmp_path)
        load_dataset("prochouse:val_seen?n=2", cache_dir=tmp_path)  # cached: said once
    said = [r.getMessage() for r in caplog.records if "generating" in r.getMessage()]
    assert len(said) == 1 and "2 episodes" in said[0] and "first use" in said[0]


def test_eval_flags_are_aliases_of_set_applied_once(monkeypatch):
    from procompnav import cli
    from procompnav.eval import runner

    seen = {}

    def fake_evaluate(cfg, dataset_spec, agent, out_dir, **kw):
        seen.update(cfg=cfg, agent=agent, kw=kw)
        raise SystemExit(0)

    monkeypatch.setattr(runner, "evaluate", fake_evaluate)
    argv = ["eval", "--agent", "aiuta", "--dataset", "prochouse:val_seen", "--out", "o", "--workers", "3"]
    with pytest.raises(SystemExit):
        cli.main([*argv, "--user", "llm", "--backend", "ray", "--set", "eval.workers=4"])
    cfg = seen["cfg"]
    # the flags are in the config (a later --set wins); evaluate gets nothing else for them
    assert (cfg.agent.name, cfg.user.kind, cfg.eval.workers, cfg.eval.backend) == ("aiuta", "llm", 4, "ray")
    assert seen["agent"] is None and not {"workers", "backend", "user"} & set(seen["kw"])


def test_evaluate_reads_workers_and_agent_from_the_config(tmp_path):
    from procompnav.cfg import override
    from procompnav.config import load_config
    from procompnav.eval.fakes import FakeDataset, fake_build_models, fake_run_episode
    from procompnav.eval.runner import evaluate

    cfg = override(load_config(), {"agent.name": "pooled", "eval.workers": 2})
    summary = evaluate(
        cfg,
        FakeDataset(n=2),
        None,
        tmp_path,
        progress=False,
        episode_fn=fake_run_episode,
        models_fn=fake_build_models,
    )
    run = json.loads((tmp_path / "run.json").read_text())
    assert summary.episodes == 2 and run["identity"]["agent"] == "pooled"
    assert {json.loads(line)["agent"] for line in (tmp_path / "episodes.jsonl").read_text().splitlines()} == {
        "pooled"
    }


def test_benchmark_and_demo_flags_are_aliases_of_set(monkeypatch):
    from procompnav import cli
    from procompnav.eval import benchmark, demo

    seen = {}

    def fake_run_matrix(agents, splits, presets, out, **kw):
        seen.update(kw)
        raise SystemExit(0)

    monkeypatch.setattr(benchmark, "run_matrix", fake_run_matrix)
    argv = ["benchmark", "--agents", "procompnav", "--splits", "val_seen", "--out", "o"]
    with pytest.raises(SystemExit):
        cli.main([*argv, "--workers", "3", "--user", "llm", "--backend", "ray", "--set", "eval.workers=4"])
    # every cell gets the flags as --sets, before the explicit ones (a later --set wins)
    assert seen["overrides"] == ["user.kind=llm", "eval.workers=3", "eval.backend=ray", "eval.workers=4"]
    assert not {"workers", "backend", "user"} & set(seen)
    seen.clear()
    with pytest.raises(SystemExit):
        cli.main(argv)
    assert seen["overrides"] == []  # no flag given: each cell's config decides

    def fake_run_demo(cfg, out, **kw):
        seen.update(cfg=cfg)
        raise SystemExit(0)

    monkeypatch.setattr(demo, "run_demo", fake_run_demo)
    with pytest.raises(SystemExit):
        cli.main(["demo", "--user", "human", "--out", "d"])
    assert seen["cfg"].user.kind == "human"
