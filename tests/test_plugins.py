"""The plug-in tables (procompnav.plugins): names, typed errors, and the examples of docs/extending.md end to end."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from procompnav import plugins
from procompnav.agents import make_agent
from procompnav.agents.config import AgentConfig
from procompnav.backends import ModelsConfig, make_entailment
from procompnav.cli import build_parser
from procompnav.config import Config
from procompnav.core.types import Answer, Question
from procompnav.errors import DependencyNotInstalled, PluginImportError, UnknownPlugin
from procompnav.sim.datasets import Dataset, load_dataset
from procompnav.users import UserConfig, make_user

REPO = Path(__file__).resolve().parents[1]


def test_the_module_docstring_examples_run():
    import doctest

    failures, tried = doctest.testmod(plugins, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert tried > 0 and failures == 0


def test_every_table_entry_imports_or_names_its_extra():
    for table, names in plugins.TABLES.items():
        for name, path in names.items():
            if not path:  # models.value_scorer=none: no model
                continue
            try:
                assert callable(plugins.load(table, name)), (table, name)
            except DependencyNotInstalled as exc:  # a base install: the message says what to install
                assert "pip install" in str(exc)


def test_a_name_or_a_path_is_checked_without_importing_anything():
    code = (
        "import sys; from procompnav import plugins; from procompnav.agents.config import AgentConfig;"
        "plugins.check('agent', 'surely_absent_xyz.agents:MyAgent'); AgentConfig(name='pooled');"
        "AgentConfig(name='surely_absent_xyz:A');"
        "print([m for m in sys.modules if m.startswith(('surely_absent', 'procompnav.agents.pooled'))])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize(
    ("build", "table", "field"),
    [
        (lambda: AgentConfig(name="vlfm"), "agent", "agent.name"),
        (lambda: UserConfig(kind="robot"), "user", "user.kind"),
        (lambda: ModelsConfig(detector="yolo"), "models.detector", "models.detector"),
        (lambda: load_dataset("gibson:val"), "dataset kind", ""),
        (lambda: Dataset("d", [], simulator="unity").make_simulator(None), "simulator", ""),
    ],
)
def test_an_unknown_name_gives_the_typed_error_naming_the_table_and_its_names(build, table, field):
    with pytest.raises(UnknownPlugin) as info:
        build()
    err = info.value
    assert err.table == table and err.known == list(plugins.TABLES[table])
    assert str(err).startswith(f"{field}: unknown {table}" if field else f"unknown {table}")
    assert all(repr(name) in str(err) for name in err.known) and "package.module:Name" in str(err)


def test_a_path_that_does_not_import_gives_the_typed_error():
    with pytest.raises(PluginImportError, match="agent 'surely_absent_xyz:A': cannot import module") as info:
        make_agent("surely_absent_xyz:A", Config())
    assert info.value.table == "agent" and info.value.path == "surely_absent_xyz:A"
    with pytest.raises(
        PluginImportError, match="user 'procompnav.users:no_such_user': module .* no attribute"
    ):
        make_user(UserConfig(kind="procompnav.users:no_such_user"), None, None)  # type: ignore[arg-type]
    with pytest.raises(PluginImportError, match="^simulator 'surely_absent_xyz:build'"):
        Dataset("d", [], simulator="surely_absent_xyz:build").make_simulator(None)
    with pytest.raises(PluginImportError, match="^dataset kind 'surely_absent_xyz:load'"):
        load_dataset("surely_absent_xyz:load:val")
    with pytest.raises(UnknownPlugin, match="is not a class path"):
        ModelsConfig(entailment="my module:NLI")


def test_the_cli_choices_come_from_the_tables(capsys):
    parser = build_parser()
    args = parser.parse_args(
        ["eval", "--agent", "examples.plugins.agent:NearestCandidateAgent", "--dataset", "x", "--out", "o"]
    )
    assert args.agent == "examples.plugins.agent:NearestCandidateAgent"
    assert (
        parser.parse_args(["eval", "--agent", "aiuta", "--dataset", "x", "--user", "llm", "--out", "o"]).user
        == "llm"
    )
    for argv, says in [
        (["eval", "--agent", "vlfm", "--dataset", "x"], "unknown agent 'vlfm'; choose one of ['procompnav'"),
        (["eval", "--agent", "aiuta", "--dataset", "x", "--user", "human"], "user 'human' cannot be used"),
        (["demo", "--user", "robot"], "unknown user 'robot'"),
    ]:
        with pytest.raises(SystemExit):
            parser.parse_args(argv)
        assert says in capsys.readouterr().err
    help_text = parser._subparsers._group_actions[0].choices["eval"].format_help()  # type: ignore[union-attr]
    assert " | ".join(plugins.AGENTS) in " ".join(help_text.split())
    assert " | ".join(f"{kind}:SPLIT" for kind in plugins.DATASET_KINDS) in " ".join(help_text.split())


def test_no_dataset_kind_is_registered_on_import():
    code = (
        "import procompnav.sim.datasets as d, procompnav.sim.habitat, procompnav.plugins as p;"
        "print(hasattr(d, 'register_dataset_kind'), hasattr(d, '_LOADERS'), sorted(p.DATASET_KINDS))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "['coin',", "'prochouse',", "'textnav']"]


# --- the examples of docs/extending.md, each through `procompnav eval` -----------------------------


@pytest.fixture(autouse=True)
def _repository_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(REPO))  # examples/ is importable from the repository root


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


def _eval(out: Path, cache: Path, *argv: str) -> list[dict]:
    """``procompnav eval ... --out out`` from the repository root; the records it wrote."""
    env = {
        **os.environ,
        "PROCOMPNAV_CACHE": str(cache),
        "PYTHONPATH": os.pathsep.join([str(REPO / "src"), os.environ.get("PYTHONPATH", "")]),
    }
    cmd = [sys.executable, "-m", "procompnav.cli", "eval", *argv, "--out", str(out), "--seed", "0"]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert records and all(r["error"] is None for r in records), [r["error"] for r in records]
    return records


@pytest.mark.slow
def test_example_agent_runs_in_spawned_workers(tmp_path, cache):
    path = "examples.plugins.agent:NearestCandidateAgent"
    records = _eval(
        tmp_path,
        cache,
        "--agent",
        path,
        "--dataset",
        "prochouse:val_seen?n=2",
        "--episodes",
        "2",
        "--workers",
        "2",
    )
    assert len(records) == 2 and {r["agent"] for r in records} == {path}
    # only the example agent ends with this termination: its decide() ran in the workers
    assert {r["termination"] for r in records} <= {"nearest_candidate", "stopped_no_candidates"}
    assert "nearest_candidate" in {r["termination"] for r in records}
    assert all(r["nq"] == 0 for r in records)


@pytest.mark.slow
def test_example_user_runs_and_stops_answering(tmp_path, cache):
    from examples.plugins.user import PATIENCE, TiredUser

    records = _eval(
        tmp_path,
        cache,
        *("--agent", "procompnav", "--user", "examples.plugins.user:tired_user"),
        *("--dataset", "prochouse:val_seen?n=3", "--episodes", "3"),
    )
    turns = [d for r in records for d in r["dialogue"]]
    assert turns and all(r["nq"] <= PATIENCE for r in records)
    # the user's refusals are in the dialogue as errors, never as answers
    refused = [d for d in turns if "stopped answering" in (d["error"] or "")]
    assert refused and all(d["value"] is None for d in refused)
    inner = type("Yes", (), {"answer": lambda self, q: Answer(text="Yes", value=True, tokens=1)})()
    user = TiredUser(inner, patience=1)
    question = Question(text="Is it red?", kind="yes_no", category="chair", attribute="red")
    assert user.answer(question).value is True
    late = user.answer(question)
    assert late.value is None and "stopped answering" in (late.error or "")


@pytest.mark.slow
def test_example_model_is_built_for_its_seam_and_runs(tmp_path, cache):
    from examples.plugins.models import KeywordNLI

    path = "examples.plugins.models:KeywordNLI"
    model = make_entailment(ModelsConfig(entailment=path))
    assert isinstance(model, KeywordNLI)
    logits = model.logits(["a red wooden chair"], ["The chair is wooden."])
    assert logits.shape == (1, 3) and logits[0, 0] > logits[0, 1]
    _eval(
        tmp_path,
        cache,
        *("--agent", "procompnav", "--set", f"models.entailment={path}"),
        *("--dataset", "prochouse:val_seen?n=2", "--episodes", "1"),
    )
    assert path in (tmp_path / "config.yaml").read_text()


@pytest.mark.slow
def test_example_simulator_plays_prochouse_with_noisy_depth(tmp_path, cache, monkeypatch):
    from examples.plugins.simulator import NoisyDepthSimulator

    spec = "examples.plugins.simulator:noisy_prochouse:val_seen?n=2"
    monkeypatch.setenv("PROCOMPNAV_CACHE", str(cache))
    dataset = load_dataset(spec)
    sim = dataset.make_simulator(None)
    assert isinstance(sim, NoisyDepthSimulator)
    episode = dataset.episodes[0]
    noisy, clean = sim.reset(episode, seed=1).depth, sim.inner.reset(episode, seed=1).depth
    assert sim.scene_graph is sim.inner.scene_graph  # what the oracle user reads
    valid = clean > 0
    assert np.array_equal(noisy > 0, valid) and 0 < np.abs(noisy[valid] / clean[valid] - 1).mean() < 0.05
    records = _eval(tmp_path, cache, "--agent", "first-detection", "--dataset", spec, "--episodes", "1")
    assert records[0]["episode_id"] == episode.episode_id


@pytest.mark.slow
def test_example_benchmark_is_a_dataset_kind(tmp_path, cache, monkeypatch):
    from examples.plugins.benchmark import SOURCE

    monkeypatch.setenv("PROCOMPNAV_CACHE", str(cache))
    dataset = load_dataset("examples.plugins.benchmark:crowded:3")
    source = load_dataset(f"prochouse:{SOURCE}")
    assert 0 < len(dataset.episodes) < len(source.episodes)
    assert all(len(e.goal.distractors) >= 3 for e in dataset.episodes)
    records = _eval(
        tmp_path,
        cache,
        *("--agent", "procompnav", "--dataset", "examples.plugins.benchmark:crowded:3", "--episodes", "1"),
    )
    assert records[0]["episode_id"] == dataset.episodes[0].episode_id
