import csv
import io

import pytest

from procompnav.agents.procompnav import ProCompNavAgent
from procompnav.cli import main
from procompnav.errors import ConfigError
from procompnav.eval.benchmark import MatrixCell, dataset_spec, matrix_cells, run_matrix
from procompnav.eval.fakes import FakeDataset, fake_build_models, fake_run_episode
from procompnav.eval.records import read_records


class OneSplit(FakeDataset):
    """The fake dataset's episodes of one split (runs in process with one worker)."""

    def __init__(self, split: str, n: int = 9) -> None:
        super().__init__(n=n, name=f"fake:{split}")
        self.split = split

    @property
    def episodes(self):
        return [e for e in super().episodes if e.split == self.split]


def fake_matrix(out, **kw):
    kw.setdefault("episodes", 2)
    return run_matrix(
        kw.pop("agents", ["procompnav", "pooled"]),
        kw.pop("splits", ["val_seen", "val_unseen"]),
        kw.pop("presets", ["paper", "tau_0.7"]),
        out,
        dataset_fn=lambda split, episodes: OneSplit(split),
        episode_fn=fake_run_episode,
        models_fn=fake_build_models,
        progress=False,
        **kw,
    )


def test_matrix_runs_every_cell_into_its_own_dir_and_reports_rows_with_split_columns(tmp_path):
    result = fake_matrix(tmp_path)
    cells = [c for c, _ in result.summaries]
    assert len(cells) == 8 and cells[0] == MatrixCell("procompnav", "val_seen", "paper")
    for cell, summary in result.summaries:
        assert summary.episodes == 2
        assert cell.run_dir(tmp_path) == tmp_path / "runs" / cell.preset / cell.split / cell.agent
        recs = read_records(cell.run_dir(tmp_path))
        assert {r["split"] for r in recs} == {cell.split}
    main_csv = list(csv.DictReader(io.StringIO(result.report["table2_main.csv"].read_text())))
    assert [r["label"] for r in main_csv] == [
        "procompnav (paper)",
        "pooled (paper)",
        "procompnav (tau_0.7)",
        "pooled (tau_0.7)",
    ]
    assert all(r["val_seen_n"] == "2" and r["val_unseen_n"] == "2" for r in main_csv)
    paired = list(csv.DictReader(io.StringIO(result.report["paired.csv"].read_text())))
    # three rows against procompnav (paper), each on both splits
    assert len(paired) == 6 and {r["reference"] for r in paired} == {"procompnav (paper)"}
    assert (tmp_path / "report" / "tables.md").is_file()


def test_matrix_resumes_and_grows(tmp_path):
    fake_matrix(tmp_path, agents=["aiuta"], splits=["val_seen"], presets=["paper"], episodes=2, report=False)
    first = read_records(tmp_path / "runs" / "paper" / "val_seen" / "aiuta")
    result = fake_matrix(
        tmp_path, agents=["aiuta"], splits=["val_seen"], presets=["paper"], episodes=3, report=False
    )
    again = read_records(tmp_path / "runs" / "paper" / "val_seen" / "aiuta")
    assert len(again) == 3 and again[:2] == first  # the two finished episodes were not re-run
    assert result.summaries[0][1].episodes == 3 and result.report == {} and result.report_dir is None


def test_baseline_label_sets_the_reference(tmp_path):
    result = fake_matrix(tmp_path, splits=["val_seen"], presets=["paper"], baseline="pooled (paper)")
    paired = list(csv.DictReader(io.StringIO(result.report["paired.csv"].read_text())))
    assert [(r["label"], r["reference"]) for r in paired] == [("procompnav (paper)", "pooled (paper)")]


def test_bad_matrices_fail_before_any_cell_runs(tmp_path):
    with pytest.raises(ConfigError, match="preset 'no_such_preset' does not exist"):
        fake_matrix(tmp_path, presets=["paper", "no_such_preset"])
    with pytest.raises(ConfigError, match="preset 'no_such_preset' does not exist"):
        fake_matrix(tmp_path, presets=["robust+no_such_preset"])
    with pytest.raises(ConfigError, match="unknown agent"):
        fake_matrix(tmp_path, agents=["procompnav", "gpt"])
    with pytest.raises(ConfigError, match="more than once"):
        fake_matrix(tmp_path, splits=["val_seen", "val_seen"])
    with pytest.raises(ConfigError, match="at least one agent"):
        matrix_cells([], ["val_seen"], ["paper"])
    with pytest.raises(ConfigError, match="preset 'paper'"):
        fake_matrix(tmp_path, overrides=["rcj.no_such_field=1"])
    assert not (tmp_path / "runs").exists()


def test_cli_names_a_missing_preset_and_exits_2(tmp_path, capsys):
    code = main(
        [
            "benchmark",
            "--agents",
            "procompnav,pooled",
            "--splits",
            "val_seen",
            "--presets",
            "paper,no_such_preset",
        ]
        + ["--episodes", "2", "--out", str(tmp_path / "m")]
    )
    assert code == 2
    assert "preset 'no_such_preset' does not exist" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_dataset_spec_asks_for_a_large_enough_split():
    assert dataset_spec("val_seen", None) == "prochouse:val_seen"
    assert dataset_spec("val_seen", 100) == "prochouse:val_seen"
    assert dataset_spec("val_seen", 300) == "prochouse:val_seen?n=300"
    assert dataset_spec("prochouse:textnav", 300) == "prochouse:textnav"


def test_only_agents_with_a_partner_of_their_prefix_share(monkeypatch):
    from procompnav.eval import benchmark
    from procompnav.eval.benchmark import _sharing_agents

    assert _sharing_agents(["procompnav", "pooled", "aiuta", "first-detection"]) == {"procompnav", "pooled"}
    assert _sharing_agents(["procompnav", "aiuta"]) == set()  # nobody to play the saved steps on
    # a plug-in that inherits ProCompNav's prefix without declaring it shares nothing
    plugs = {"inherits": InheritsPrefix, "declares": DeclaresPrefix}
    load = benchmark.plugins.load
    monkeypatch.setattr(benchmark.plugins, "load", lambda kind, name: plugs.get(name) or load(kind, name))
    assert _sharing_agents(["procompnav", "inherits"]) == set()
    assert _sharing_agents(["procompnav", "declares"]) == {"procompnav", "declares"}


class InheritsPrefix(ProCompNavAgent):
    """A plug-in subclass that may act otherwise before the trigger (no prefix of its own)."""


class DeclaresPrefix(ProCompNavAgent):
    """A plug-in subclass that says it acts like ProCompNav until the pool stage ends."""

    prefix = ProCompNavAgent.prefix


def test_real_matrix_shares_the_pool_stage_with_the_same_records_and_cleans_up(tmp_path):
    """ProcHouse, offline models: pooled resumes from procompnav's saved states (small frames)."""
    kw = dict(
        episodes=2,
        seed=1,
        overrides=["sim.width=96", "sim.height=96", "agent.trigger_step=60"],
        scenes_dir=tmp_path / "scenes",
        dataset_fn=lambda split, episodes: f"prochouse:{split}?n=2",
        progress=False,
        report=False,
    )
    shared = run_matrix(["procompnav", "pooled"], ["val_seen"], ["paper"], tmp_path / "a", **kw)
    alone = run_matrix(
        ["procompnav", "pooled"], ["val_seen"], ["paper"], tmp_path / "b", share_prefix=False, **kw
    )
    assert not (tmp_path / "a" / "prefix-cache" / "paper" / "val_seen").exists()  # removed when done

    def stable(root, agent):
        recs = read_records(root / "runs" / "paper" / "val_seen" / agent)
        return {
            r["episode_id"]: {k: v for k, v in r.items() if k not in ("timings", "runtime")} for r in recs
        }

    for agent in ("procompnav", "pooled"):
        assert stable(tmp_path / "a", agent) == stable(tmp_path / "b", agent)
    pooled = read_records(tmp_path / "a" / "runs" / "paper" / "val_seen" / "pooled")
    assert any("prefix_shared" in r["timings"] for r in pooled)
    assert all(s.episodes == 2 and s.errors == 0 for _, s in [*shared.summaries, *alone.summaries])


def test_merged_presets_run_as_one_cell_like_eval(tmp_path):
    from procompnav.config import load_config

    result = fake_matrix(
        tmp_path, agents=["procompnav"], splits=["val_seen"], presets=["robust+realistic"], report=False
    )
    (cell, summary), *_ = result.summaries
    assert cell.run_dir(tmp_path) == tmp_path / "runs" / "robust_realistic" / "val_seen" / "procompnav"
    saved = (cell.run_dir(tmp_path) / "config.yaml").read_text()
    merged = load_config("robust+realistic")
    assert merged.rcj.policy.name == "belief" and "policy:\n    name: belief" in saved
    assert summary.episodes == 2
