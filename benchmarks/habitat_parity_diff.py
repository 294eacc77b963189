"""Where two runs of one agent on the same episodes part: ProcHouse simulator vs habitat-sim.

Reads two run directories (``procompnav eval ... --set sim.backend=prochouse`` and ``=habitat``)
and prints, over the episodes both recorded without error:

* d0 (``extra.shortest_path``): the habitat/ProcHouse ratio (navmesh vs 8-connected grid);
* the first step where the trajectories differ (position or heading by more than ``--tol``), how
  many episodes never differ, and why they first differ: the start (moved onto the navmesh), a
  forward step that moved apart (the collision and sliding rules), or different actions (the
  agent saw different observations: rendering, depth, ids);
* how many end the same way (termination, success), and the steps;
* the simulator's share of the time: ``timings.render`` per step of each run.

Usage: python benchmarks/habitat_parity_diff.py RUN_PROCHOUSE RUN_HABITAT
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path


def _records(run: Path) -> dict[str, dict]:
    out = {}
    for line in (run / "episodes.jsonl").read_text(encoding="utf-8").splitlines():
        r = json.loads(line)
        out[r["episode_id"]] = r
    return out


def _first_divergence(a: list, b: list, tol: float) -> int | None:
    for i, (p, q) in enumerate(zip(a, b, strict=False)):
        if math.hypot(p[0] - q[0], p[1] - q[1]) > tol or abs(math.remainder(p[2] - q[2], 2 * math.pi)) > tol:
            return i
    return None if len(a) == len(b) else min(len(a), len(b))


def _action(p: list, q: list) -> str:
    """The action between two consecutive poses: forward (moved), turn (heading changed) or none."""
    if math.hypot(q[0] - p[0], q[1] - p[1]) > 1e-4:
        return "forward"
    return "turn" if abs(math.remainder(q[2] - p[2], 2 * math.pi)) > 1e-4 else "none"


def _cause(a: list, b: list, k: int) -> str:
    """Why step ``k`` differs: the start, the same forward step moved apart, or different actions."""
    if k == 0:
        return "start"
    if k >= min(len(a), len(b)):
        return "length"
    act_a, act_b = _action(a[k - 1], a[k]), _action(b[k - 1], b[k])
    if act_a == act_b == "forward" or {act_a, act_b} == {"forward", "none"}:
        return "movement"  # one command, two collision/sliding rules
    return "decision"  # the agents chose differently: their observations differed


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("native", type=Path)
    ap.add_argument("habitat", type=Path)
    ap.add_argument(
        "--tol", type=float, default=1e-3, help="poses differ beyond this (m, rad); float32 rounding is ~1e-6"
    )
    args = ap.parse_args()
    a, b = _records(args.native), _records(args.habitat)
    ids = [i for i in a if i in b and not a[i]["error"] and not b[i]["error"]]
    name_a, name_b = args.native.parent.name, args.habitat.parent.name  # runs/<backend>/<agent>
    errors = {
        name_a: sum(bool(r["error"]) for r in a.values()),
        name_b: sum(bool(r["error"]) for r in b.values()),
    }
    print(f"{args.native.name}: {len(ids)} episodes in both without error; error records {errors}")
    ratios = [
        b[i]["extra"]["shortest_path"] / a[i]["extra"]["shortest_path"]
        for i in ids
        if a[i]["extra"].get("shortest_path")
    ]
    if ratios:
        q = statistics.quantiles(ratios, n=10)
        print(
            f"d0 {name_b}/{name_a}: median {statistics.median(ratios):.3f} "
            f"(10-90 %: {q[0]:.3f}-{q[-1]:.3f}, min {min(ratios):.3f}, max {max(ratios):.3f})"
        )
    first = [_first_divergence(a[i]["trajectory"], b[i]["trajectory"], args.tol) for i in ids]
    parted = sorted(f for f in first if f is not None)
    print(
        f"trajectories identical: {len(ids) - len(parted)}/{len(ids)}; first differing step "
        + (f"median {statistics.median(parted):.0f} (min {parted[0]}, max {parted[-1]})" if parted else "-")
    )
    causes: dict[str, int] = {}
    for i, f in zip(ids, first, strict=True):
        if f is not None:
            c = _cause(a[i]["trajectory"], b[i]["trajectory"], f)
            causes[c] = causes.get(c, 0) + 1
    print(f"first difference by cause: {dict(sorted(causes.items()))}")
    same_end = sum(a[i]["termination"] == b[i]["termination"] for i in ids)
    same_success = sum(a[i]["success"] == b[i]["success"] for i in ids)
    print(f"same termination {same_end}/{len(ids)}, same success {same_success}/{len(ids)}")
    for name, runs in ((name_a, a), (name_b, b)):
        steps = sum(runs[i]["steps"] for i in ids)
        render = sum(runs[i]["timings"].get("render", 0.0) for i in ids)
        total = sum(runs[i]["timings"].get("total", 0.0) for i in ids)
        print(
            f"{name:>9}: {steps} steps, simulator {1000 * render / max(steps, 1):.1f} ms/step "
            f"({steps / max(render, 1e-9):.0f} steps/s), {100 * render / max(total, 1e-9):.0f} % of episode time"
        )


if __name__ == "__main__":
    main()
