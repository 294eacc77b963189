import csv
import dataclasses
import io
import json

import pytest

from procompnav.cli import main
from procompnav.errors import ConfigError
from procompnav.eval import worlds
from procompnav.eval.benchmark import MatrixCell, matrix_cells, run_matrix
from procompnav.eval.fakes import FakeDataset, fake_build_models, fake_run_episode
from procompnav.eval.records import read_records


def test_test_worlds_are_derived_from_the_version_and_apart_from_development_seeds():
    seeds = worlds.derive_test_worlds("0.1.0")
    assert seeds == worlds.derive_test_worlds("0.1.0") and len(set(seeds)) == worlds.TEST_WORLD_COUNT
    assert worlds.derive_test_worlds("0.1.0", 5)[:3] == seeds  # more worlds extend the list
    assert worlds.derive_test_worlds("0.1.1") != seeds  # a new release, new test worlds
    assert all(worlds.TEST_SEED_MIN <= s < worlds.TEST_SEED_MAX for s in seeds)
    assert not set(seeds) & set(worlds.DEV_WORLDS)
    # house seeds 1000 S + k of every test world stay below 2**31
    assert max(worlds.derive_test_worlds("0.1.0", 20)) * 1000 + 999 < 2**31
    # the version installed is the default, and `--worlds test` spells it
    from procompnav import __version__

    assert worlds.parse_worlds("test") == worlds.derive_test_worlds(__version__)
    with pytest.raises(ConfigError, match="count=0"):
        worlds.derive_test_worlds("0.1.0", 0)


@pytest.mark.parametrize(
    "text, match",
    [
        ("", "at least one"),
        ("1,x", "comma-separated integer seeds"),
        ("test:a", "integer K"),
        ("dev:2", "comma-separated integer seeds"),
        ("3,3", r"\[3\] given more than once"),
        ("-1", ">= 0"),
    ],
)
def test_bad_worlds_are_named(text, match):
    with pytest.raises(ConfigError, match=match):
        worlds.parse_worlds(text)


def test_world_specs_name_the_generator_seed_and_refuse_dataset_specs():
    assert worlds.world_spec("val_unseen", 50, 9) == "prochouse:val_unseen?n=100&seed=9"
    assert worlds.world_of_spec(worlds.world_spec("val_seen", 300, 9)) == 9
    with pytest.raises(ConfigError, match="bare ProcHouse split names"):
        worlds.world_spec("prochouse:val_seen", 10, 1)
    with pytest.raises(ConfigError, match="bare ProcHouse split names"):
        matrix_cells(["procompnav"], ["coin:val_seen"], ["paper"], worlds=[1])


class WorldSplit(FakeDataset):
    """The fake dataset's episodes of one split in one world (its own episode and scene ids)."""

    def __init__(self, split: str, world: int) -> None:
        super().__init__(n=9, name=f"fake:{split}?seed={world}")
        self.split, self.world = split, world

    @property
    def episodes(self):
        return [
            dataclasses.replace(
                e, episode_id=f"w{self.world}-{e.episode_id}", scene_id=f"w{self.world}-{e.scene_id}"
            )
            for e in super().episodes
            if e.split == self.split
        ]


def test_world_matrix_runs_every_cell_per_world_and_resumes(tmp_path):
    seen = []

    def dataset_fn(split, episodes, world):
        seen.append((split, episodes, world))
        return WorldSplit(split, world)

    kw = dict(
        dataset_fn=dataset_fn,
        episode_fn=fake_run_episode,
        models_fn=fake_build_models,
        progress=False,
        worlds=[11, 12],
        episodes=2,
    )
    result = run_matrix(["procompnav", "pooled"], ["val_seen"], ["paper"], tmp_path, **kw)
    cells = [c for c, _ in result.summaries]
    assert cells == [
        MatrixCell("procompnav", "val_seen", "paper", 11),
        MatrixCell("pooled", "val_seen", "paper", 11),
        MatrixCell("procompnav", "val_seen", "paper", 12),
        MatrixCell("pooled", "val_seen", "paper", 12),
    ]
    assert cells[0].run_dir(tmp_path) == tmp_path / "runs" / "paper" / "world-11" / "val_seen" / "procompnav"
    assert {w for _, _, w in seen} == {11, 12}
    for cell in cells:
        assert {r["episode_id"][:3] for r in read_records(cell.run_dir(tmp_path))} == {f"w{cell.world}"}
    first = read_records(cells[2].run_dir(tmp_path))
    again = run_matrix(["procompnav", "pooled"], ["val_seen"], ["paper"], tmp_path, report=False, **kw)
    assert read_records(cells[2].run_dir(tmp_path)) == first  # resumed: nothing re-run
    assert all(s.episodes == 2 for _, s in again.summaries)
    # one report row per agent and preset pools both worlds; the worlds tables give each
    md = result.report["tables.md"].read_text()
    assert "(n=4" in md
    assert "Each world, pooled, and the spread between worlds" in md and "World 11 SR" in md
    assert "Paired against the reference: each world, pooled, and the spread" in md
    rows = list(csv.DictReader(io.StringIO(result.report["table_worlds.csv"].read_text())))
    assert [(r["label"], r["w11_n"], r["w12_n"], r["n"]) for r in rows] == [
        ("procompnav (paper)", "2", "2", "4"),
        ("pooled (paper)", "2", "2", "4"),
    ]
    sr = [float(rows[0][k]) for k in ("w11_sr", "w12_sr")]
    assert float(rows[0]["sr_spread"]) == pytest.approx(max(sr) - min(sr))
    paired = list(csv.DictReader(io.StringIO(result.report["table_worlds_paired.csv"].read_text())))
    assert [(r["label"], r["reference"], r["split"]) for r in paired] == [
        ("pooled (paper)", "procompnav (paper)", "Val Seen")
    ]


def test_cli_worlds_flag_takes_words_and_names_bad_input(tmp_path, capsys):
    code = main(
        ["benchmark", "--agents", "procompnav", "--splits", "val_seen", "--worlds", "1,x"]
        + ["--episodes", "1", "--out", str(tmp_path / "m")]
    )
    assert code == 2
    assert "comma-separated integer seeds" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def _as_world(run_dir, world, prefix, split="val_seen"):
    """Give a fake run the dataset of a ProcHouse world and episode ids of its own."""
    meta_path = run_dir / "run.json"
    meta = json.loads(meta_path.read_text())
    meta["identity"]["dataset"] = f"prochouse:{split}?n=100&seed={world}"
    meta_path.write_text(json.dumps(meta))
    path = run_dir / "episodes.jsonl"
    records = [json.loads(line) for line in path.read_text().splitlines()]
    path.write_text(
        "".join(
            json.dumps({**r, "episode_id": f"{prefix}{r['episode_id']}", "split": split}) + "\n"
            for r in records
        )
    )


def test_report_merges_one_method_over_worlds_into_one_row_that_knows_each_world(tmp_path, run_fake):
    from procompnav.errors import EvaluationError
    from procompnav.eval.report import load_runs, write_report

    for world in (11, 12):
        run_fake(tmp_path / f"w{world}", n=3)
        _as_world(tmp_path / f"w{world}", world, prefix=f"w{world}-")
    [row] = load_runs([tmp_path / "w11", tmp_path / "w12"])
    assert len(row.records) == 6 and sorted(set(row.worlds.values())) == [11, 12]
    files = write_report([tmp_path / "w11", tmp_path / "w12"], tmp_path / "rep", maps=0)
    assert "table_worlds.csv" in files
    # worlds x splits in any order: world 12's Val Unseen before world 11's
    for world in (12, 11):
        run_fake(tmp_path / f"u{world}", n=3)
        _as_world(tmp_path / f"u{world}", world, prefix=f"u{world}-", split="val_unseen")
    [row] = load_runs([tmp_path / "w11", tmp_path / "u12", tmp_path / "w12", tmp_path / "u11"])
    assert len(row.records) == 12 and sorted(row.splits()) == ["val_seen", "val_unseen"]
    # the same episode ids in two worlds are not two halves of one run
    run_fake(tmp_path / "again", n=3)
    _as_world(tmp_path / "again", 13, prefix="w11-")
    with pytest.raises(EvaluationError, match="different runs"):
        load_runs([tmp_path / "w11", tmp_path / "again"])
