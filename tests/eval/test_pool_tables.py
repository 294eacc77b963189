"""Pool quality: the record's ``extra.pool_quality`` and the report table built from it."""

from __future__ import annotations

import csv
import io
import math
from types import SimpleNamespace

import numpy as np
import pytest

from procompnav.agents.episode import SeenInstances, pool_quality, target_stage
from procompnav.agents.record import TARGET_STAGES
from procompnav.eval.pool_tables import (
    has_pool_quality,
    has_target_stage,
    pool_quality_intervals,
    pool_quality_summary,
    table_pool_quality,
    table_target_stage,
    target_stage_summary,
)
from procompnav.eval.report import render_tables
from procompnav.eval.tables import Intervals, Run

EPISODE = SimpleNamespace(goal=SimpleNamespace(object_id=7, distractor_ids=(8, 9)))


def _obs(step, ids):
    return SimpleNamespace(step=step, instance_ids=np.asarray(ids, dtype=np.int32))


def test_seen_instances_counts_first_sightings_above_the_area_threshold():
    seen = SeenInstances([7, 8, 9], min_fraction=0.25)
    seen(_obs(3, [[7, 0], [0, 0]]))  # a quarter of the frame: seen
    seen(_obs(4, [[8, 0], [0, 9]]))  # 8 and 9 cover a quarter each: seen
    seen(_obs(5, [[7, 7], [7, 7]]))  # 7 again: first sighting kept
    assert seen.first_step == {7: 3, 8: 4, 9: 4}
    assert seen.seen_by(3) == 1 and seen.seen_by(None) == 3
    small = SeenInstances([7], min_fraction=0.5)
    small(_obs(1, [[7, 0], [0, 0]]))
    assert small.first_step == {}


def test_pool_quality_of_a_pool_with_the_target_a_distractor_and_a_false_candidate():
    seen = SeenInstances([7, 8, 9], min_fraction=0.0)
    seen(_obs(10, [[7, 8], [9, 0]]))
    snapshot = {"step": 120, "reason": "saturated", "candidates": {1: 7, 2: 8, 3: 40, 4: 8}}
    q = pool_quality(EPISODE, snapshot, seen, selected_instance=7)
    assert q == {
        "trigger_step": 120,
        "trigger_reason": "saturated",
        "pool": 4,
        "real": 3,
        "instances": 2,
        "target_in_pool": True,
        "seen_at_trigger": 3,
        "seen": 3,
        "category_instances": 3,
        "selected_is_target": True,
        "target_stage": "in_pool",
    }
    never = pool_quality(EPISODE, None, seen, selected_instance=0)
    assert never["trigger_step"] is None and never["target_in_pool"] is False and never["pool"] == 0
    assert never["target_stage"] is None


def test_target_stage_says_where_a_target_outside_the_pool_was():
    seen = SeenInstances([7, 8], min_fraction=0.0)
    seen(_obs(50, [[8, 0], [0, 0]]))
    seen(_obs(150, [[7, 0], [0, 0]]))
    snap = {"step": 100, "reason": "n_min", "candidates": {1: 8}}
    assert target_stage(7, snap, seen) == "not_seen"  # in view only at step 150
    assert target_stage(7, {**snap, "step": 200}, seen) == "seen_not_detected"
    # a wrongly rejected candidate on the target wins over a pending one on it
    uncounted = {2: (7, "pending"), 3: (7, "rejected"), 4: (40, "rejected")}
    assert target_stage(7, {**snap, "uncounted": uncounted}, seen) == "rejected"
    assert target_stage(7, {**snap, "uncounted": {2: (7, "pending")}}, seen) == "pending"
    assert target_stage(8, {**snap, "uncounted": uncounted}, seen) == "in_pool"
    # without ground truth of what was in view no stage at all (a table would count only the others)
    assert target_stage(7, snap, None) is None and target_stage(8, snap, None) is None


def _rec(success, **q):
    base = {"trigger_step": 100, "pool": 2, "real": 2, "instances": 2, "seen_at_trigger": 2}
    base.update(q)
    return {"episode_id": "e", "split": "val_seen", "success": success, "extra": {"pool_quality": base}}


def test_summary_gives_precision_recall_and_choice_given_the_target_in_the_pool():
    records = [
        _rec(True, target_in_pool=True, selected_is_target=True),
        _rec(
            False,
            target_in_pool=True,
            selected_is_target=False,
            pool=4,
            real=2,
            instances=1,
            seen_at_trigger=3,
        ),
        _rec(False, target_in_pool=False, trigger_step=300),
        _rec(False, trigger_step=None, pool=0, real=0, instances=0, seen_at_trigger=None),
        {"episode_id": "old", "split": "val_seen", "success": True, "extra": {}},
    ]
    s = pool_quality_summary(records)
    assert s["episodes"] == 4 and s["compared"] == 3
    assert s["trigger_step"] == pytest.approx(500 / 3)
    assert s["target_in_pool"] == pytest.approx(2 / 3)
    assert s["pool"] == pytest.approx(8 / 3)
    assert s["false_per_pool"] == pytest.approx(2 / 3)
    assert s["precision"] == pytest.approx(6 / 8)
    assert s["recall"] == pytest.approx(5 / 7)
    assert s["chosen_given_in_pool"] == pytest.approx(0.5)
    assert s["sr_given_in_pool"] == pytest.approx(0.5)
    assert math.isnan(pool_quality_summary([])["precision"])


def test_report_adds_the_table_only_for_records_with_pool_quality():
    with_q = Run("procompnav", "procompnav", [_rec(True, target_in_pool=True, selected_is_target=True)])
    without = Run(
        "old", "procompnav", [{"episode_id": "e", "split": "val_seen", "success": True, "extra": {}}]
    )
    assert has_pool_quality([with_q]) and not has_pool_quality([without])
    assert "table_pool_quality" in render_tables([with_q])
    assert "table_pool_quality" not in render_tables([without])
    md = table_pool_quality([with_q]).to_markdown()
    assert r"Target chosen \| in pool" in md
    # one episode without a scene id: episodes resampled, and the title says so
    assert "| procompnav | 1 | 100.0 [100.0, 100.0] (n=1) | 100.0 [100.0, 100.0] (n=1) |" in md
    assert "(95 % CI, episodes resampled)" in md


def test_target_stage_table_rows_sum_to_the_compared_episodes():
    stages = ["in_pool", "in_pool", "rejected", "not_seen"]
    records = [_rec(True, target_in_pool=st == "in_pool", target_stage=st) for st in stages]
    records.append(_rec(False, trigger_step=None, target_stage=None))  # never compared
    s = target_stage_summary(records)
    assert s["episodes"] == 4
    assert s["in_pool"] == 0.5 and s["rejected"] == 0.25 and s["not_seen"] == 0.25
    assert sum(s[k] for k in TARGET_STAGES) == pytest.approx(1.0)
    run = Run("robust", "procompnav", records)
    md = table_target_stage([run]).to_markdown()
    assert "Rejected by the check" in md and "| robust | 4 | 50.0 | 25.0 | 0.0 | 0.0 | 25.0 |" in md
    assert "table_target_stage" in render_tables([run])
    old = Run("old", "procompnav", [_rec(True, target_in_pool=True)])  # records before the field
    assert not has_target_stage([old]) and "table_target_stage" not in render_tables([old])


def test_the_target_stage_plot_draws_one_bar_per_run(tmp_path):
    from PIL import Image

    from procompnav.eval.plots import plot_target_stages

    def red_pixels(path):
        with Image.open(path) as im:
            assert im.format == "PNG"
            px = np.asarray(im.convert("RGB")).astype(int).reshape(-1, 3)
        return int(((px[:, 0] > 200) & (px[:, 1] < 60) & (px[:, 2] < 60)).sum())

    a = Run("a", "procompnav", [_rec(True, target_in_pool=True, target_stage="in_pool")])
    b = Run("b", "procompnav", [_rec(False, target_stage="rejected"), _rec(False, target_stage="not_seen")])
    one = plot_target_stages([a], tmp_path / "one.png")
    same = plot_target_stages([a, a], tmp_path / "same.png")
    two = plot_target_stages([a, b], tmp_path / "two.png")
    with Image.open(one) as i1, Image.open(two) as i2:
        assert i2.height > i1.height  # a bar more
    # half of run b's bar is the check's red; the same two bars without a rejection have only the legend's
    assert red_pixels(two) > red_pixels(same) + 1000


def test_pool_numbers_carry_house_level_intervals_with_pooled_ratios():
    # two houses: house a's two episodes (precision 2/2, 1/4), house b's one (3/3)
    recs = [
        {**_rec(True, target_in_pool=True, selected_is_target=True), "episode_id": "1", "scene_id": "a"},
        {**_rec(False, target_in_pool=True, pool=4, real=1), "episode_id": "2", "scene_id": "a"},
        {**_rec(True, target_in_pool=False, pool=3, real=3), "episode_id": "3", "scene_id": "b"},
    ]
    ivs = pool_quality_intervals(recs, Intervals(resamples=300, seed=1))
    precision = ivs["precision"]
    assert precision.estimate == pytest.approx(6 / 9) and (precision.n, precision.clusters) == (3, 2)
    # the two houses' own precisions bound every resample: 3/6 (a) and 3/3 (b)
    assert 0.5 - 1e-12 <= precision.lo <= precision.estimate <= precision.hi <= 1.0
    assert ivs["target_in_pool"].estimate == pytest.approx(2 / 3) and ivs["target_in_pool"].clusters == 2
    chosen = ivs["chosen_given_in_pool"]  # the target-in-pool episodes: both in house a
    assert (chosen.estimate, chosen.n, chosen.clusters, chosen.available) == (0.5, 2, 1, False)
    md = table_pool_quality([Run("pcn", "procompnav", recs)], Intervals(resamples=300, seed=1)).to_markdown()
    assert "(95 % CI, houses resampled)" in md and "50.0 [no CI: 1 house] (n=2, 1 house)" in md
    assert "66.7 [" in md and "(n=3, 2 houses)" in md
    rows = list(csv.DictReader(io.StringIO(table_pool_quality([Run("pcn", "procompnav", recs)]).to_csv())))
    assert (rows[0]["compared_n"], rows[0]["compared_houses"], rows[0]["in_pool_houses"]) == ("3", "2", "1")
