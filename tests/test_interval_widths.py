"""scripts/interval_widths.py: house-level against episode-level interval widths."""

import importlib.util
from pathlib import Path

from procompnav.eval.records import RecordStore


def _script():
    path = Path(__file__).resolve().parents[1] / "scripts" / "interval_widths.py"
    spec = importlib.util.spec_from_file_location("interval_widths", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rec(house, k, agent, success):
    return {
        "episode_id": f"val_seen-{house}-{k}",
        "scene_id": f"prochouse-s{house}",
        "object_category": "chair",
        "agent": agent,
        "seed": 0,
        "split": "val_seen",
        "success": success,
        "spl": 0.5 * success,
    }


def test_prints_both_intervals_and_their_width_ratio(tmp_path, capsys):
    # 6 houses x 5 episodes; the run wins every episode of houses 0-2 and none of 3-5: a house effect
    for agent, won in (("pooled", lambda h, k: k < 2), ("procompnav", lambda h, k: h < 3)):
        with RecordStore(tmp_path / agent) as store:
            for h in range(6):
                for k in range(5):
                    store.append(rec(h, k, agent, won(h, k)))
    script = _script()
    assert script.main([str(tmp_path / "pooled"), str(tmp_path / "procompnav")]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if "| ΔSR |" in line)
    assert row.startswith("| procompnav | pooled | val_seen | 30 (6) | ΔSR | +10.0 [")
    assert float(row.rstrip(" |").rsplit("|", 1)[1]) > 1.1  # houses all-or-nothing: wider
    assert "| pooled | 30 (6) | SR | 40.0 [" in out
    assert script.main([str(tmp_path / "nothing")]) == 2
    assert "error:" in capsys.readouterr().err
