import csv
import io
import random

import pytest

from procompnav.core.stats import (
    bootstrap_mean,
    cluster_bootstrap_mean,
    cluster_paired_diff,
    mcnemar_exact,
    paired_bootstrap_diff,
)
from procompnav.errors import ConfigError, EvaluationError
from procompnav.eval.metrics import aggregate, metric_intervals
from procompnav.eval.paired import paired_comparisons, table_paired
from procompnav.eval.records import RecordStore
from procompnav.eval.report import write_report
from procompnav.eval.tables import Intervals, Run, table_main


def rec(i, agent, success, spl, split="val_seen", scene=None, **extra):
    return {
        "episode_id": f"{split}-{i}",
        "scene_id": scene or f"prochouse-s{i}",
        "object_category": "chair",
        "episode_info": {"start_position": [float(i), 0.0], "goal_position": [1.0, 2.0, 0.5]},
        "agent": agent,
        "seed": 0,
        "split": split,
        "success": success,
        "spl": spl,
        "nq": 1 if success else 0,
        "rl": 3,
        "steps": 10,
        "error": None,
        **extra,
    }


def two_runs(n=40):
    # reference wins episodes 0..9 and 20..29, the other 0..27: b = 10 (10..19), c = 2 (28, 29)
    ref = [
        rec(i, "pooled", i < 10 or 20 <= i < 30, 0.5 if (i < 10 or 20 <= i < 30) else 0.0) for i in range(n)
    ]
    run = [rec(i, "procompnav", i < 28, 0.8 if i < 28 else 0.0) for i in range(n)]
    return Run("pooled", "pooled", ref), Run("procompnav", "procompnav", run)


def test_paired_comparison_counts_discordant_pairs_and_tests_them():
    ref, run = two_runs()
    (cmp,), notes = paired_comparisons([ref, run])
    assert notes == []
    assert (cmp.label, cmp.reference, cmp.split, cmp.sr_diff.n) == ("procompnav", "pooled", "val_seen", 40)
    assert (cmp.run_only, cmp.ref_only) == (10, 2)
    assert cmp.mcnemar_p == mcnemar_exact(10, 2) == pytest.approx(2 * 79 / 4096)
    assert cmp.sr == 28 / 40 and cmp.sr_ref == 20 / 40
    assert cmp.sr_diff.estimate == pytest.approx(8 / 40)
    wins = [1.0 if i < 28 else 0.0 for i in range(40)]
    wins_ref = [1.0 if (i < 10 or 20 <= i < 30) else 0.0 for i in range(40)]
    # the pairs enter in episode-id order, so the interval is the library's on those vectors
    order = sorted(range(40), key=lambda i: f"val_seen-{i}")
    houses = [f"prochouse-s{i}" for i in order]  # one episode per house here
    expected = cluster_paired_diff([wins[i] for i in order], [wins_ref[i] for i in order], houses, seed=0)
    assert cmp.sr_diff == expected and cmp.sr_diff.clusters == 40
    # each episode its own house: the same draws as the episode bootstrap
    episodes = paired_bootstrap_diff([wins[i] for i in order], [wins_ref[i] for i in order], seed=0)
    assert (cmp.sr_diff.lo, cmp.sr_diff.hi) == (episodes.lo, episodes.hi)
    assert cmp.spl_diff.estimate == pytest.approx((28 * 0.8 - 20 * 0.5) / 40)
    assert 0.0 < cmp.spl_p < 0.01  # SPL gains on 28 episodes, losses on 2


def test_pairing_ignores_record_order_and_unshared_episodes():
    ref, run = two_runs()
    shuffled = list(run.records)
    random.Random(0).shuffle(shuffled)
    extra = rec(99, "procompnav", True, 1.0)  # only in the run: not paired
    (a,), _ = paired_comparisons([ref, run])
    (b,), _ = paired_comparisons([ref, Run("procompnav", "procompnav", [*shuffled, extra])])
    assert a == b


def test_baseline_picks_the_reference_and_unknown_labels_fail():
    ref, run = two_runs()
    (cmp,), _ = paired_comparisons([ref, run], baseline="procompnav")
    assert (cmp.label, cmp.reference) == ("pooled", "procompnav")
    assert (cmp.run_only, cmp.ref_only) == (2, 10)
    with pytest.raises(EvaluationError, match="not a run label"):
        paired_comparisons([ref, run], baseline="nope")


def test_runs_that_are_not_over_the_same_episodes_are_not_paired():
    ref, run = two_runs(6)
    other = Run("x", "aiuta", [rec(i, "aiuta", True, 1.0, scene="prochouse-s77") for i in range(6)])
    unseen = Run("u", "aiuta", [rec(i, "aiuta", True, 1.0, split="val_unseen") for i in range(6)])
    twice = Run("t", "aiuta", [rec(0, "aiuta", True, 1.0), rec(0, "aiuta", False, 0.0, seed=1)])
    comparisons, notes = paired_comparisons([ref, other, unseen, twice])
    assert comparisons == []
    assert "not the same episode" in notes[0]
    assert "has no val_unseen episodes" in notes[1]
    assert "more than once" in notes[2]


def test_table_cells_carry_intervals_that_match_the_library():
    ref, run = two_runs()
    table = table_main([ref, run], Intervals(resamples=500, seed=4))
    sr = table.rows[1][1][2]
    assert sr.estimate == aggregate(run.records)["sr"] and sr.n == 40
    ordered = sorted(run.records, key=lambda r: r["episode_id"])
    wins = [1.0 if r["success"] else 0.0 for r in ordered]
    assert sr == cluster_bootstrap_mean(wins, [r["scene_id"] for r in ordered], resamples=500, seed=4)
    # Intervals(by_house=False) is the episode bootstrap the report used to give
    episodes = table_main([ref, run], Intervals(resamples=500, seed=4, by_house=False)).rows[1][1][2]
    assert episodes == bootstrap_mean(wins, resamples=500, seed=4)
    # NQ rests on the episodes with interaction only
    assert metric_intervals(run.records)["nq"].n == 28
    assert "70.0 [" in table.to_markdown() and "(n=40, 40 houses)" in table.to_markdown()
    with pytest.raises(ConfigError, match="resamples"):
        Intervals(resamples=0)
    with pytest.raises(ConfigError, match="level"):
        Intervals(level=95)


def test_report_writes_the_paired_table(tmp_path):
    ref, run = two_runs()
    for r in (ref, run):
        with RecordStore(tmp_path / r.label) as store:
            for x in r.records:
                store.append(x)
    files = write_report([tmp_path / "pooled", tmp_path / "procompnav"], tmp_path / "rep", maps=0)
    assert {"paired.md", "paired.csv", "paired.tex"} <= set(files)
    rows = list(csv.DictReader(io.StringIO(files["paired.csv"].read_text())))
    assert len(rows) == 1
    row = rows[0]
    assert (row["label"], row["reference"], row["split"], row["n"]) == (
        "procompnav",
        "pooled",
        "val_seen",
        "40",
    )
    assert (row["mcnemar_b"], row["mcnemar_c"]) == ("10", "2")
    assert float(row["sr_diff"]) == pytest.approx(0.2)
    assert float(row["sr_diff_lo"]) < 0.2 < float(row["sr_diff_hi"])
    tables_md = files["tables.md"].read_text()
    assert (
        "Paired differences" in tables_md and "+20.0 [" in tables_md and "percentile bootstrap" in tables_md
    )
    main_csv = list(csv.DictReader(io.StringIO(files["table2_main.csv"].read_text())))
    assert main_csv[1]["val_seen_n"] == "40" and float(main_csv[1]["val_seen_sr_lo"]) < 0.7
    # the same records give the same report, bit for bit
    again = write_report([tmp_path / "pooled", tmp_path / "procompnav"], tmp_path / "rep2", maps=0)
    assert again["paired.csv"].read_text() == files["paired.csv"].read_text()
    assert again["table1_user_burden.csv"].read_text() == files["table1_user_burden.csv"].read_text()
    # one run: nothing to pair
    single = write_report([tmp_path / "pooled"], tmp_path / "rep3", maps=0)
    assert "paired.csv" not in single


def test_paired_table_formats_signed_differences_and_p_values():
    ref, run = two_runs()
    comparisons, _ = paired_comparisons([ref, run])
    md = table_paired(comparisons).to_markdown()
    assert "| procompnav | pooled | val_seen | 70.0 | 50.0 | +20.0 [" in md
    tex = table_paired(comparisons).to_latex()
    assert r"$\Delta$" in tex and "% n=40" in tex


def test_cli_report_baseline_names_the_labels_of_an_unknown_reference(tmp_path, capsys):
    from procompnav.cli import main

    ref, run = two_runs(4)
    for r in (ref, run):
        with RecordStore(tmp_path / r.label) as store:
            for x in r.records:
                store.append(x)
    dirs = [str(tmp_path / "pooled"), str(tmp_path / "procompnav")]
    code = main(["report", *dirs, "--out", str(tmp_path / "rep"), "--maps", "0", "--baseline", "aiuta"])
    assert code == 2
    assert (
        "--baseline 'aiuta' is not a run label; the labels are ['pooled', 'procompnav']"
        in capsys.readouterr().err
    )
