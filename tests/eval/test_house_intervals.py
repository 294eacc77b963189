"""The report's intervals resample houses: the episodes of one house are not independent evidence."""

import csv
import io

import numpy as np
import pytest

from procompnav.eval.paired import paired_comparisons, paired_metrics, table_paired
from procompnav.eval.records import RecordStore
from procompnav.eval.report import write_report
from procompnav.eval.tables import Intervals, Run, table_main


def rec(house, k, agent, success, spl, split="val_seen"):
    return {
        "episode_id": f"{split}-prochouse-s{house}-{k}",
        "scene_id": f"prochouse-s{house}",
        "object_category": "chair",
        "episode_info": {"start_position": [float(k), 0.0], "goal_position": [1.0, 2.0, 0.5]},
        "agent": agent,
        "seed": 0,
        "split": split,
        "success": success,
        "spl": spl,
        "nq": 1,
        "rl": 2,
        "steps": 10,
        "error": None,
    }


def world(houses=12, per_house=2, copies=1, seed=0):
    """A run and its reference on the same episodes; the run's edge depends on the house.

    ``copies`` repeats every house's episodes (new episode ids, the same house): as if each house
    had been played ``copies`` times as often, which adds no new house.
    """
    rng = np.random.default_rng(seed)
    gain = rng.uniform(-0.3, 0.7, houses)  # per-house edge of the run over the reference
    ref, run = [], []
    for h in range(houses):
        for k in range(per_house):
            won_ref = bool(rng.random() < 0.4)
            won = bool(rng.random() < 0.4 + gain[h])
            for c in range(copies):
                i = k * copies + c
                ref.append(rec(h, i, "pooled", won_ref, 0.5 * won_ref))
                run.append(rec(h, i, "procompnav", won, 0.6 * won))
    return Run("pooled", "pooled", ref), Run("procompnav", "procompnav", run)


def test_repeating_every_house_leaves_the_paired_interval_where_the_episode_one_narrows():
    ci = Intervals(resamples=1000, seed=2)
    (base,), _ = paired_comparisons(world(), ci=ci)
    (dup,), _ = paired_comparisons(world(copies=10), ci=ci)
    assert dup.sr_diff.n == 10 * base.sr_diff.n and dup.sr_diff.clusters == base.sr_diff.clusters == 12
    assert (dup.sr_diff.lo, dup.sr_diff.hi) == pytest.approx((base.sr_diff.lo, base.sr_diff.hi), abs=1e-9)
    assert (dup.spl_ratio.lo, dup.spl_ratio.hi) == pytest.approx((base.spl_ratio.lo, base.spl_ratio.hi))
    assert dup.sr_p == pytest.approx(base.sr_p)  # flipping houses: copies add nothing either
    # the episode bootstrap the report used to give: ten copies look like ten times the evidence
    episodes = Intervals(resamples=1000, seed=2, by_house=False)
    (ep,), _ = paired_comparisons(world(), ci=episodes)
    (ep_dup,), _ = paired_comparisons(world(copies=10), ci=episodes)
    assert ep_dup.sr_diff.half_width < 0.5 * ep.sr_diff.half_width
    assert dup.sr_diff.half_width > 2 * ep_dup.sr_diff.half_width
    assert ep_dup.mcnemar_p < base.mcnemar_p  # McNemar, episode-level, is fooled as well
    # every metric row of paired_metrics resamples the same houses
    rows, _ = paired_metrics(world(copies=10), ci=ci)
    assert {r.diff.clusters for r in rows if r.diff is not None and r.diff.n} == {12}


def test_tables_give_houses_next_to_n_and_say_houses_are_resampled(tmp_path):
    ref, run = world()
    for r in (ref, run):
        with RecordStore(tmp_path / r.label) as store:
            for x in r.records:
                store.append(x)
    files = write_report([tmp_path / "pooled", tmp_path / "procompnav"], tmp_path / "rep", maps=0)
    md = files["tables.md"].read_text()
    assert "**Table 2: main results (95 % CI, houses resampled)**" in md
    assert "(n=24, 12 houses)" in md and "24 episodes in 12 houses" in md
    assert "McNemar p (episodes)" in md and "sign-flip p (houses)" in md and "SPL run / ref" in md
    paired = list(csv.DictReader(io.StringIO(files["paired.csv"].read_text())))
    assert (paired[0]["n"], paired[0]["houses"]) == ("24", "12")
    main = list(csv.DictReader(io.StringIO(files["table2_main.csv"].read_text())))
    assert main[0]["val_seen_houses"] == "12"
    assert "houses resampled" in md.splitlines()[2]  # the header sentence
    tex = files["table2_main.tex"].read_text()
    assert "% val_seen_n=24 (12 houses)" in tex


def test_one_house_says_its_interval_is_not_available():
    ref, run = world(houses=1, per_house=30)
    md = table_main([ref, run]).to_markdown()
    assert "[no CI: 1 house] (n=30, 1 house)" in md and "[0.0, 0.0]" not in md
    (cmp,), _ = paired_comparisons([ref, run])
    assert not cmp.sr_diff.available and cmp.sr_p == 1.0
    assert "[no CI: 1 house]" in table_paired([cmp]).to_markdown()


def test_records_without_scene_ids_resample_episodes_and_say_so(tmp_path):
    ref, run = world()
    old = [
        Run(r.label, r.agent, [{k: v for k, v in x.items() if k != "scene_id"} for x in r.records])
        for r in (ref, run)
    ]
    md = table_main(old).to_markdown()
    assert "(95 % CI, episodes resampled)" in md and "houses" not in md.split("\n", 1)[1]
    (cmp,), _ = paired_comparisons(old)
    assert cmp.sr_diff.clusters == 0
    assert "sign-flip p (episodes)" in table_paired([cmp]).to_markdown()
    # one run with scene ids, one without: each table says which cells resampled what
    mixed = table_main([ref, old[1]]).to_markdown()
    assert "houses resampled; cells without a house count resampled episodes" in mixed
    for r in old:
        with RecordStore(tmp_path / r.label) as store:
            for x in r.records:
                store.append(x)
    files = write_report([tmp_path / "pooled", tmp_path / "procompnav"], tmp_path / "rep", maps=0)
    assert (
        "houses unknown (records without scene_id: intervals resample episodes)"
        in files["tables.md"].read_text()
    )
