import math

import numpy as np
import pytest
from PIL import Image

from procompnav.errors import EvaluationError
from procompnav.eval.metrics import aggregate, termination_histogram
from procompnav.eval.records import RecordStore
from procompnav.eval.report import load_runs, write_report
from procompnav.eval.tables import table_ablation, table_main, table_user_burden


def R(i, agent, split, success, spl, nq, rl, steps):
    return {
        "episode_id": f"{split}-{i}",
        "agent": agent,
        "seed": 0,
        "split": split,
        "success": success,
        "spl": spl,
        "nq": nq,
        "rl": rl,
        "steps": steps,
        "distractor_success": False,
        "error": None,
    }


# no scene_id in these records: the tables fall back to resampling episodes and say so
RECORDS = {
    "aiuta": [
        R(0, "aiuta", "val_seen", True, 0.5, 1, 100, 50),
        R(1, "aiuta", "val_seen", False, 0.0, 2, 120, 500),
        R(2, "aiuta", "val_unseen", False, 0.0, 0, 0, 80),
    ],
    "procompnav": [
        R(0, "procompnav", "val_seen", True, 0.25, 2, 4, 250),
        R(1, "procompnav", "val_seen", True, 0.75, 3, 6, 300),
        R(2, "procompnav", "val_unseen", False, 0.0, 2, 4, 500),
    ],
}


@pytest.fixture
def runs(tmp_path):
    for name, recs in RECORDS.items():
        with RecordStore(tmp_path / name) as store:
            for r in recs:
                store.append(r)
    return load_runs([tmp_path / "aiuta", tmp_path / "procompnav"])


TABLE1_MD = """\
**Table 1: user burden by decision strategy (95 % CI, episodes resampled)**

| Decision Strategy | Stage Pool | Stage Compare | Val Seen SR ↑ | Val Seen RL ↓ | Val Seen NQ ↓ | Val Unseen SR ↑ | Val Unseen RL ↓ | Val Unseen NQ ↓ |
|:---|:---:|:---:|:---:|:---:|:---:|:---:|:---:|:---:|
| aiuta | no | no | 50.0 [0.0, 100.0] (n=2) | 110.0 [100.0, 120.0] (n=2) | 1.5 [1.0, 2.0] (n=2) | 0.0 [0.0, 0.0] (n=1) | 0.0 [0.0, 0.0] (n=1) | - |
| procompnav | yes | yes | 100.0 [100.0, 100.0] (n=2) | 5.0 [4.0, 6.0] (n=2) | 2.5 [2.0, 3.0] (n=2) | 0.0 [0.0, 0.0] (n=1) | 4.0 [4.0, 4.0] (n=1) | 2.0 [2.0, 2.0] (n=1) |
"""

TABLE2_TEX = r"""% Table 2: main results (95 % CI, episodes resampled)
\begin{tabular}{lcccccc}
\toprule
Method & \multicolumn{2}{c}{Model Condition} & \multicolumn{2}{c}{Val Seen} & \multicolumn{2}{c}{Val Unseen} \\
\cmidrule(lr){2-3}\cmidrule(lr){4-5}\cmidrule(lr){6-7}
 & Judge & Interact & SR $\uparrow$ & SPL $\uparrow$ & SR $\uparrow$ & SPL $\uparrow$ \\
\midrule
aiuta & Indep & \cmark & 50.0 {\scriptsize [0.0, 100.0]} & 25.0 {\scriptsize [0.0, 50.0]} & 0.0 {\scriptsize [0.0, 0.0]} & 0.0 {\scriptsize [0.0, 0.0]} \\ % val_seen_n=2, val_unseen_n=1
procompnav & Comp & \cmark & 100.0 {\scriptsize [100.0, 100.0]} & 50.0 {\scriptsize [25.0, 75.0]} & 0.0 {\scriptsize [0.0, 0.0]} & 0.0 {\scriptsize [0.0, 0.0]} \\ % val_seen_n=2, val_unseen_n=1
\bottomrule
\end{tabular}
"""

TABLE3_MD = """\
**Ablations (Val Seen, Val Unseen) (95 % CI, episodes resampled)**

| Method | SR ↑ | SPL ↑ | NQ ↓ | RL ↓ | Steps |
|:---|:---:|:---:|:---:|:---:|:---:|
| aiuta | 33.3 [0.0, 100.0] (n=3) | 16.7 [0.0, 50.0] (n=3) | 1.5 [1.0, 2.0] (n=2) | 73.3 [0.0, 120.0] (n=3) | 210.0 |
| procompnav | 66.7 [0.0, 100.0] (n=3) | 33.3 [0.0, 75.0] (n=3) | 2.3 [2.0, 3.0] (n=3) | 4.7 [4.0, 6.0] (n=3) | 350.0 |
"""

TABLE3_CSV = """\
label,n,houses,sr,sr_lo,sr_hi,spl,spl_lo,spl_hi,nq_n,nq_houses,nq,nq_lo,nq_hi,rl,rl_lo,rl_hi,steps
aiuta,3,,0.333333,0,1,0.166667,0,0.5,2,,1.5,1,2,73.3333,0,120,210
procompnav,3,,0.666667,0,1,0.333333,0,0.75,3,,2.33333,2,3,4.66667,4,6,350
"""


def test_table_golden_strings(runs):
    assert table_user_burden(runs).to_markdown() == TABLE1_MD
    assert table_main(runs).to_latex() == TABLE2_TEX
    assert table_ablation(runs).to_markdown() == TABLE3_MD
    assert table_ablation(runs).to_csv() == TABLE3_CSV


def test_metrics_follow_the_paper_definitions():
    recs = RECORDS["aiuta"]
    m = aggregate(recs)
    assert m["nq"] == 1.5  # per episode WITH interaction (ref §6.5 NQ_new)
    assert math.isclose(m["rl"], 220 / 3)  # over all episodes
    assert math.isnan(aggregate([])["sr"])
    labels, counts, succ = termination_histogram(recs + RECORDS["procompnav"], 500, 100)
    assert labels == ["0-99", "100-199", "200-299", "300-399", "400-499", "500 (max)"]
    assert counts == [2, 0, 1, 1, 0, 2] and succ == [1, 0, 1, 1, 0, 0]


def test_shards_with_one_label_merge(tmp_path):
    for i, name in enumerate(("s0", "s1")):
        with RecordStore(tmp_path / name) as store:
            store.append(R(i, "procompnav", "val_seen", True, 1.0, 1, 2, 10))
    runs = load_runs([tmp_path / "s0", tmp_path / "s1"], labels=["pcn", "pcn"])
    assert len(runs) == 1 and len(runs[0].records) == 2
    with pytest.raises(EvaluationError, match="one label per run dir"):
        load_runs([tmp_path / "s0"], labels=["a", "b"])
    with pytest.raises(EvaluationError, match="not a run directory"):
        load_runs([tmp_path / "nothing"])


def test_report_merges_true_shards_and_refuses_runs_that_differ_in_seed(tmp_path, run_fake):
    run_fake(tmp_path / "a", n=4, shard="0/2")
    run_fake(tmp_path / "b", n=4, shard="1/2")
    [merged] = load_runs([tmp_path / "a", tmp_path / "b"])
    assert len(merged.records) == 4 and merged.label == "procompnav"
    run_fake(tmp_path / "seed0", n=4, seed=0)
    run_fake(tmp_path / "seed1", n=4, seed=1)
    with pytest.raises(EvaluationError, match=r"different runs \(seed: recorded 0, now 1\).*--labels"):
        load_runs([tmp_path / "seed0", tmp_path / "seed1"])
    apart = load_runs([tmp_path / "seed0", tmp_path / "seed1"], labels=["s0", "s1"])
    assert [len(r.records) for r in apart] == [4, 4]


def test_report_counts_a_duplicated_line_once_as_resume_does(tmp_path, run_fake):
    from procompnav.eval.records import RECORDS_FILE

    run_fake(tmp_path / "run", n=3)
    path = tmp_path / "run" / RECORDS_FILE
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines + lines[:1]))  # a hand-merged file repeats an episode
    with RecordStore(tmp_path / "run") as store:
        resumed = len(store)
    [run] = load_runs([tmp_path / "run"])
    assert len(run.records) == resumed == 3
    assert aggregate(run.records)["episodes"] == 3


def test_write_report_files(tmp_path, run_fake):
    run_fake(tmp_path / "run", n=6)
    files = write_report([tmp_path / "run"], tmp_path / "rep", maps=2)
    for name in (
        "tables.md",
        "table1_user_burden.csv",
        "table2_main.tex",
        "table3_ablation.csv",
        "termination_steps.png",
        "sr_vs_rl.png",
    ):
        assert files[name].exists(), name
    pngs = [p for n, p in files.items() if n.endswith(".png")]
    assert len([n for n in files if n.startswith("maps/")]) == 2
    for p in pngs:
        with Image.open(p) as im:
            arr = np.asarray(im.convert("RGB"))
        assert arr.ndim == 3 and arr.shape[0] > 100 and arr.std() > 0  # decodable, not blank
    assert "Table 2" in files["tables.md"].read_text()


def test_cost_table_splits_wall_time_like_the_paper(tmp_path):
    from procompnav.eval.tables import Run, table_cost

    recs = [
        {
            "episode_id": "a",
            "steps": 10,
            "timings": {"total": 10.0, "llm": 2.0, "captioning": 1.0, "nli": 0.5},
        },
        {
            "episode_id": "b",
            "steps": 30,
            "timings": {"total": 20.0, "llm": 4.0, "captioning": 1.0, "nli": 0.5},
        },
    ]
    t = table_cost([Run("pcn", "procompnav", recs)])
    values = dict((label, vals[0]) for label, vals in t.rows)
    assert values["Total runtime (s)"] == 15.0 and values["Number of steps"] == 20.0
    assert values["MLLM/LLM inference time (s)"] == 4.0 and values["NLI inference time (s)"] == 0.5
    assert values["Exploration time (s)"] == 10.5


def test_textnav_records_get_table4_and_stay_out_of_the_coin_tables():
    from procompnav.eval.report import render_tables
    from procompnav.eval.tables import Run

    coin = R(0, "procompnav", "val_seen", True, 0.5, 2, 4, 100)
    tn = R(1, "procompnav", "val", False, 0.0, 0, 0, 1000) | {"episode_info": {"benchmark": "textnav"}}
    tables = render_tables([Run("pcn", "procompnav", [coin, tn])])
    ((label, (judge, sr, spl)),) = tables["table4_textnav"].rows
    assert (label, judge) == ("pcn", "Comp")
    assert (sr.estimate, sr.n, spl.estimate, spl.n) == (0.0, 1, 0.0, 1)
    assert [c.key for c in tables["table2_main"].columns][2:] == ["val_seen_sr", "val_seen_spl"]
    only_tn = render_tables([Run("pcn", "procompnav", [tn])])
    assert "table2_main" not in only_tn and "table4_textnav" in only_tn


# every LaTeX special character, and how it must come out as literal text
NASTY_LABEL = r"a\b {c} ~d ^e #f $g %h &i _j"
NASTY_TEX = r"a\textbackslash{}b \{c\} \textasciitilde{}d \textasciicircum{}e \#f \$g \%h \&i \_j"


def test_latex_escapes_every_special_character_in_labels_headers_and_text_cells():
    from procompnav.eval.tables import Column, Table

    table = Table(
        title="t",
        label_header=NASTY_LABEL,
        columns=[Column(NASTY_LABEL, NASTY_LABEL, "x", "text"), Column(NASTY_LABEL, "SR", "sr", "pct")],
        rows=[(NASTY_LABEL, [NASTY_LABEL, 0.5])],
    )
    tex = table.to_latex()
    assert tex.splitlines()[3] == rf"{NASTY_TEX} & \multicolumn{{2}}{{c}}{{{NASTY_TEX}}} \\"
    assert tex.splitlines()[5] == rf" & {NASTY_TEX} & SR \\"
    assert tex.splitlines()[7] == rf"{NASTY_TEX} & {NASTY_TEX} & 50.0 \\"
    assert NASTY_LABEL not in tex  # nothing left unescaped


def test_cost_table_escapes_run_labels_used_as_column_names(tmp_path):
    with RecordStore(tmp_path / "r") as store:
        store.append({**R(0, "procompnav", "val_seen", True, 0.5, 1, 2, 3), "timings": {"total": 1.0}})
    from procompnav.eval.tables import table_cost

    tex = table_cost(load_runs([tmp_path / "r"], labels=["tau_0.7 & 50%"])).to_latex()
    assert r"tau\_0.7 \& 50\%" in tex and "tau_0.7" not in tex


def _move_to_other_split(run_dir, split="val_unseen", dataset="prochouse:val_unseen"):
    """Make ``run_dir`` look like the same method run on another split (another dataset)."""
    import json

    from procompnav.eval.records import RECORDS_FILE

    meta_path = run_dir / "run.json"
    meta = json.loads(meta_path.read_text())
    meta["identity"]["dataset"] = dataset
    meta_path.write_text(json.dumps(meta))
    path = run_dir / RECORDS_FILE
    records = [json.loads(line) for line in path.read_text().splitlines()]
    path.write_text("".join(json.dumps({**r, "split": split}) + "\n" for r in records))


def test_one_label_spans_disjoint_splits_but_not_two_datasets_of_one_split(tmp_path, run_fake):
    run_fake(tmp_path / "seen", n=3)
    run_fake(tmp_path / "unseen", n=3)
    _move_to_other_split(tmp_path / "seen", split="val_seen", dataset="fake:coin")
    _move_to_other_split(tmp_path / "unseen")
    [row] = load_runs([tmp_path / "seen", tmp_path / "unseen"])
    assert len(row.records) == 6 and len({r["split"] for r in row.records}) == 2
    run_fake(tmp_path / "same_split", n=3)
    _move_to_other_split(tmp_path / "same_split", split="val_unseen", dataset="prochouse:val_unseen?seed=1")
    with pytest.raises(EvaluationError, match=r"different runs \(dataset"):
        load_runs([tmp_path / "unseen", tmp_path / "same_split"])
