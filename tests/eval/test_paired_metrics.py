import csv
import io
import math

import pytest

from procompnav.core.stats import cluster_bootstrap_mean, mcnemar_exact
from procompnav.eval.paired import (
    CHOSEN_NAME,
    chosen_in_final_pool,
    paired_comparisons,
    paired_metrics,
    table_paired_metrics,
)
from procompnav.eval.records import RecordStore
from procompnav.eval.report import write_report
from procompnav.eval.tables import Cell, Column, Intervals, Run, Table


def rec(i, agent, success, nq, rl, steps, quality=None, chosen=None):
    """One val_seen episode; ``quality``: extra.pool_quality (None: an older record without it)."""
    r = {
        "episode_id": f"val_seen-{i}",
        "scene_id": f"prochouse-s{i}",
        "object_category": "chair",
        "episode_info": {"start_position": [float(i), 0.0], "goal_position": [1.0, 2.0, 0.5]},
        "agent": agent,
        "seed": 0,
        "split": "val_seen",
        "success": success,
        "spl": 0.5 if success else 0.0,
        "nq": nq,
        "rl": rl,
        "steps": steps,
        "error": None,
        "extra": {} if quality is None else {"pool_quality": quality},
    }
    if chosen is not None:  # the final pool: candidate 1 is the target's; chosen: 1 or 2
        r["candidates"] = [{"id": 1, "is_target": True}, {"id": 2, "is_target": False}]
        r["selected_candidate"] = chosen
    return r


def pq(step, pool, real, in_pool):
    return {"trigger_step": step, "pool": pool, "real": real, "instances": real, "target_in_pool": in_pool}


def two_runs():
    """Four paired episodes with hand-computable differences.

    SR: the run wins 0..3, the reference 0 only: b = 3, c = 0.
    NQ: run 2, 3, 1, 2 (mean 2), reference 1, 1, 1, 0 (mean 0.75): Δ 1, 2, 0, 2 (mean 1.25).
    Steps: run 100, 200, 300, 400; reference 110, 220, 330, 440: Δ -25.
    Pool: the run compared in 0..3 (false 0, 1, 0, 2), the reference in 0..2 (false 2, 3, 2);
    target in pool: run 1, 1, 0, 1, reference 1, 0, 0, never compared.
    """
    run = [
        rec(0, "procompnav", True, 2, 4, 100, pq(300, 3, 3, True), chosen=1),
        rec(1, "procompnav", True, 3, 6, 200, pq(310, 4, 3, True), chosen=1),
        rec(2, "procompnav", True, 1, 2, 300, pq(320, 2, 2, False), chosen=2),
        rec(3, "procompnav", True, 2, 4, 400, pq(330, 5, 3, True)),
    ]
    ref = [
        rec(0, "pooled", True, 1, 20, 110, pq(300, 5, 3, True), chosen=1),
        rec(1, "pooled", False, 1, 20, 220, pq(300, 6, 3, False)),
        rec(2, "pooled", False, 1, 20, 330, pq(300, 4, 2, False)),
        rec(3, "pooled", False, 0, 0, 440, pq(None, 0, 0, False) | {"trigger_step": None}),
    ]
    return Run("pooled", "pooled", ref), Run("procompnav", "procompnav", run)


def by_metric(rows):
    return {r.metric: r for r in rows}


def test_paired_differences_have_the_hand_computed_answers():
    ref, run = two_runs()
    rows, notes = paired_metrics([ref, run], ci=Intervals(resamples=500, seed=3))
    assert notes == []
    m = by_metric(rows)
    nq = m["NQ (all episodes)"]
    assert (nq.run.estimate, nq.ref.estimate, nq.diff.estimate, nq.diff.n) == (2.0, 0.75, 1.25, 4)
    # sign flips of (1, 2, 0, 2): only all + or all - (either sign of the 0) reach |5|: 4 of 16
    assert nq.p == 4 / 16
    steps = m["Steps"]
    assert steps.diff.estimate == pytest.approx(-25.0) and steps.diff.hi < 0
    assert m["RL"].diff.estimate == pytest.approx(4.0 - 15.0)
    sr = m["SR"]
    assert (sr.run.estimate, sr.ref.estimate, sr.diff.estimate) == (1.0, 0.25, 0.75)
    # the run's own interval is the house bootstrap of its wins on the shared episodes, same seed
    houses = [f"prochouse-s{i}" for i in range(4)]
    assert sr.ref == cluster_bootstrap_mean([1.0, 0.0, 0.0, 0.0], houses, resamples=500, seed=3)
    # the SR row's difference is the paired table's, to the last bit
    (cmp,), _ = paired_comparisons([ref, run], ci=Intervals(resamples=500, seed=3))
    assert sr.diff == cmp.sr_diff and m["SPL"].diff == cmp.spl_diff
    # McNemar on the hand-computed table b = 3, c = 0: 2 * P[X <= 0], X ~ Bin(3, 1/2) = 2 / 8
    assert (cmp.run_only, cmp.ref_only) == (3, 0) and cmp.mcnemar_p == mcnemar_exact(3, 0) == 0.25


def test_pool_metrics_count_the_right_episodes():
    ref, run = two_runs()
    m = by_metric(paired_metrics([ref, run])[0])
    tip = m["Target in pool"]  # every episode; the reference's episode 3 never compared: not in pool
    assert (tip.run.estimate, tip.ref.estimate, tip.diff.n) == (0.75, 0.25, 4)
    false = m["False / pool (both compared)"]  # episodes 0..2 only
    assert false.diff.n == 3
    assert false.run.estimate == pytest.approx(1 / 3) and false.ref.estimate == pytest.approx(7 / 3)
    assert false.diff.estimate == pytest.approx(-2.0)
    trig = m["Trigger step (both compared)"]
    assert (trig.run.estimate, trig.ref.estimate, trig.diff.estimate) == (310.0, 300.0, 10.0)
    chosen = m[CHOSEN_NAME]  # each run's own final pools: run 2 of 3, reference 1 of 1
    assert (chosen.run.n, chosen.run.estimate) == (3, pytest.approx(2 / 3))
    assert (chosen.ref.n, chosen.ref.estimate) == (1, 1.0)
    assert chosen.diff is None and math.isnan(chosen.p)


def test_a_metric_missing_from_old_records_is_shown_as_not_available_not_as_zero(tmp_path):
    ref, run = two_runs()
    old = Run("old", "pooled", [{**r, "extra": {}} for r in ref.records])  # before pool_quality
    for r in old.records[:2]:
        del r["nq"]  # nor NQ in two of them
    rows, _ = paired_metrics([old, run])
    m = by_metric(rows)
    tip = m["Target in pool"]
    assert (tip.run.n, tip.ref.n, tip.diff.n) == (0, 0, 0)
    assert math.isnan(tip.diff.estimate) and math.isnan(tip.p)
    assert m["NQ (all episodes)"].diff.n == 2  # the two pairs with NQ on both sides
    table = table_paired_metrics(rows)
    line = next(ln for ln in table.to_markdown().splitlines() if "| Target in pool |" in ln)
    assert line.endswith("| - | - | - | - |") and "0.0" not in line
    csv_row = next(r for r in csv.DictReader(io.StringIO(table.to_csv())) if r["metric"] == "Target in pool")
    assert (csv_row["n"], csv_row["diff"], csv_row["run"], csv_row["p"]) == ("0", "", "", "")


def test_chosen_in_final_pool_needs_the_target_flag():
    assert (
        chosen_in_final_pool({"candidates": [{"id": 3, "is_target": True}], "selected_candidate": 3}) == 1.0
    )
    assert (
        chosen_in_final_pool({"candidates": [{"id": 3, "is_target": False}], "selected_candidate": 3}) is None
    )
    assert chosen_in_final_pool({"candidates": [{"id": 3}], "selected_candidate": 3}) is None  # old record
    assert chosen_in_final_pool({}) is None


def test_cells_print_with_their_own_kind():
    col = Column("", "Δ", "diff", "dnum", n_key="n")
    table = Table("t", "Run", [col], [("a", [Cell(0.25, "dpct")]), ("b", [Cell(-3.0, "dnum2")])])
    lines = table.to_markdown().splitlines()
    assert lines[-2] == "| a | +25.0 |" and lines[-1] == "| b | -3.00 |"


def test_report_writes_the_paired_metrics(tmp_path):
    ref, run = two_runs()
    for r in (ref, run):
        with RecordStore(tmp_path / r.label) as store:
            for x in r.records:
                store.append(x)
    files = write_report([tmp_path / "pooled", tmp_path / "procompnav"], tmp_path / "rep", maps=0)
    assert {"paired_metrics.csv", "paired_metrics.tex"} <= set(files)
    rows = {r["metric"]: r for r in csv.DictReader(io.StringIO(files["paired_metrics.csv"].read_text()))}
    assert float(rows["NQ (all episodes)"]["diff"]) == pytest.approx(1.25)
    assert rows["SR"]["reference"] == "pooled" and rows["SR"]["n"] == "4"
    paired_md = files["paired.md"].read_text()
    assert "Paired differences" in paired_md and "Paired metrics" in paired_md
    assert "| procompnav | pooled | val_seen | NQ (all episodes) | 2.00 [" in paired_md
    assert r"$\Delta$" in files["paired_metrics.tex"].read_text()


def test_a_pipe_in_a_cell_stays_in_its_cell():
    from procompnav.eval.html_report import markdown_table_html

    table = Table("t", "Run", [Column("", "chosen | in pool", "c", "pct")], [("a | b", [0.5])])
    md = table.to_markdown()
    assert r"| chosen \| in pool |" in md and r"| a \| b | 50.0 |" in md
    html = markdown_table_html(md)
    assert "<th >chosen | in pool</th>" in html.replace('class=""', "") and html.count("<td") == 2
