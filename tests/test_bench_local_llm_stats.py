"""benchmarks/bench_local_llm.py reports with the report's statistics (eval.paired, eval.tables)."""

import importlib.util
import sys
from pathlib import Path

import pytest

from procompnav.core.stats import cluster_paired_diff

pytest.importorskip("httpx")  # the script imports the remote chat client


def _bench():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_local_llm.py"
    spec = importlib.util.spec_from_file_location("bench_local_llm", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_local_llm", module)
    spec.loader.exec_module(module)
    return module


def rec(i, success, nq, rl):
    return {
        "episode_id": f"val_seen-{i}",
        "scene_id": f"prochouse-s{i // 2}",
        "split": "val_seen",
        "agent": "procompnav",
        "seed": 0,
        "success": success,
        "spl": 0.5 * success,
        "nq": nq,
        "rl": rl,
        "timings": {"total": 1.0, "llm": 0.5},
    }


def test_a_value_a_record_lacks_leaves_its_pair_out_instead_of_counting_as_zero(capsys):
    bench = _bench()
    offline = [rec(i, i % 2 == 0, 2, 4) for i in range(8)]
    llm = [rec(i, i % 3 == 0, 3, 6) for i in range(8)]
    del llm[0]["nq"]  # the llm arm did not record NQ in its first episode
    out = bench.paired(offline, llm)
    nq = out["paired_nq"]
    assert nq["n"] == 7 and nq["value"] == pytest.approx(1.0)  # as 0 it would be (7 - 2) / 8
    assert nq["houses"] == 4
    sr = out["paired_success"]
    houses = [f"prochouse-s{i // 2}" for i in range(8)]
    expected = cluster_paired_diff(
        [float(i % 3 == 0) for i in range(8)], [float(i % 2 == 0) for i in range(8)], houses
    )
    assert (sr["value"], sr["lo"], sr["hi"], sr["n"]) == (expected.estimate, expected.lo, expected.hi, 8)
    assert "llm - offline, paired nq (val_seen): +1.00 [" in capsys.readouterr().out


def test_summary_gives_house_level_intervals(capsys):
    bench = _bench()
    summary = bench.summarize("offline", [rec(i, i < 5, 1, 2) for i in range(10)], 3.0)
    assert summary["sr"]["value"] == 0.5 and summary["sr"]["houses"] == 5 and summary["sr"]["n"] == 10
    assert "SR 50.0 [" in capsys.readouterr().out
