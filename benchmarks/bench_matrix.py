"""Per-episode time by component for each agent, and the time of a full benchmark matrix from it.

Runs a small sample (``--episodes`` per agent and split, ``procompnav benchmark``'s library
function, resumable: a second call with the same ``--out`` only reads the records), then prints
for each agent the mean seconds per episode by component (from each record's ``timings``) and
its process CPU seconds (``runtime.cpu_s``, which other processes on a busy machine do not
inflate the way they inflate wall time), and extrapolates the matrix
``agents x splits x --full-episodes`` run with ``--full-workers`` workers on as many idle cores::

    T = sum over agents and splits of full_episodes x (CPU s per episode) / workers
        + cells x (per-cell start-up: worker spawn, imports, GL context, models)

A split that was not sampled takes the agent's mean over the sampled ones. The sample runs as
``procompnav benchmark`` does, with the pool stage shared between procompnav and pooled
(``--no-share-prefix``: each plays every episode from its start), so pooled's CPU seconds are
those of the episodes it really played: its own decision and approach after loading the state. Dataset generation
(once per split size, cached) is not included. Usage::

    nice python benchmarks/bench_matrix.py --episodes 5                 # 4 agents, val_seen
    python benchmarks/bench_matrix.py --splits val_seen val_unseen --episodes 3 --out /tmp/bm
    python benchmarks/bench_matrix.py --out /tmp/bm --episodes 5        # again: reads only
    python benchmarks/bench_matrix.py --from-runs runs/pcn runs/aiuta   # records of earlier evals

Components: ``render`` (simulator reset/step: rasterising RGB, depth and instance ids),
``mapping`` (explorer.observe: occupancy/value map update and frontiers, with the value
scorer's embeddings), ``planning`` (frontier choice and path planning), ``detection``,
``pool_update`` (back-projection, association, views), ``pool_build`` (captions and
embeddings of candidates), ``rcj`` (comparative judgment, with its NLI, LLM and user calls);
``other`` is the rest of ``total`` (agent bookkeeping; slightly negative when spans overlap).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
from collections import defaultdict  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

TOP_LEVEL = ("render", "mapping", "planning", "detection", "pool_update", "pool_build", "rcj")
NESTED = ("embedding", "captioning", "llm", "nli", "user")  # inside the spans above
SPLITS = ("val_seen", "val_seen_synonyms", "val_unseen")
AGENTS = ("procompnav", "pooled", "aiuta", "first-detection")


def _mean(xs: list[float]) -> float:
    return statistics.fmean(xs) if xs else float("nan")


def _cell_overhead(run_dir: Path, records: list[dict[str, Any]]) -> float | None:
    """Run wall time not spent in episodes: spawn, imports, GL context, models, tail imbalance.

    ``None`` when the run's ``summary.json`` is of a resume that ran fewer episodes than the
    records hold (its wall time no longer covers them).
    """
    try:
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    wall = summary.get("wall_time_s")
    workers = int((summary.get("config") or {}).get("eval", {}).get("workers") or 1)
    busy = sum(float((r.get("runtime") or {}).get("wall_s") or 0.0) for r in records) / workers
    if wall is None or float(wall) < busy:
        return None
    return float(wall) - busy


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", nargs="+", default=list(AGENTS))
    ap.add_argument("--splits", nargs="+", default=["val_seen"], help="splits to sample")
    ap.add_argument("--episodes", type=int, default=5, help="sample episodes per agent and split")
    ap.add_argument("--workers", type=int, default=1, help="workers of the sample run")
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--full-splits", nargs="+", default=list(SPLITS), help="splits of the full matrix")
    ap.add_argument("--full-episodes", type=int, default=300, help="episodes per split of the full matrix")
    ap.add_argument("--full-workers", type=int, default=2, help="workers (= idle cores) of the full matrix")
    ap.add_argument("--budget-min", type=float, default=60.0, help="the matrix's time budget, minutes")
    ap.add_argument("--out", default=None, help="sample matrix directory (default: a temporary one)")
    ap.add_argument(
        "--no-share-prefix",
        action="store_true",
        help="pooled plays every episode from its start (not on from procompnav's saved pool stage)",
    )
    ap.add_argument(
        "--from-runs",
        nargs="+",
        default=None,
        metavar="RUN_DIR",
        help="time these runs' records, run nothing",
    )
    args = ap.parse_args()

    from procompnav.eval.benchmark import matrix_cells, run_matrix
    from procompnav.eval.records import read_records

    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    dirs: list[Path] = []
    if args.from_runs:
        dirs = [Path(d) for d in args.from_runs]
        for d in dirs:
            for r in read_records(d):
                groups[(str(r.get("agent")), str(r.get("split")))].append(r)
        args.agents = [a for a in args.agents if any(k[0] == a for k in groups)]
        print(f"records of {', '.join(map(str, dirs))}")
    else:
        out = Path(args.out or tempfile.mkdtemp(prefix="bench_matrix_"))
        run_matrix(
            args.agents,
            args.splits,
            [args.preset],
            out,
            episodes=args.episodes,
            workers=args.workers,
            overrides=args.overrides,
            progress=False,
            report=False,
            share_prefix=not args.no_share_prefix,
        )
        for cell in matrix_cells(args.agents, args.splits, [args.preset]):
            dirs.append(cell.run_dir(out))
            groups[(cell.agent, cell.split)] = read_records(cell.run_dir(out))[: args.episodes]
        print(f"sample: {out} ({args.episodes} episodes per agent and split, preset {args.preset})")
    header = ["agent", "n", "wall s", "CPU s", *TOP_LEVEL, "other", "| " + " ".join(NESTED), "steps"]
    print("\nmean seconds per episode (wall, by component; CPU = process CPU time)")
    print("  ".join(f"{h:>11}" for h in header))
    cpu_by: dict[tuple[str, str], float] = {}
    overheads: list[float] = []
    shares: dict[str, dict[str, float]] = {}
    for d in dirs:
        ov = _cell_overhead(d, read_records(d))
        if ov is not None:
            overheads.append(ov)
    for agent in args.agents:
        recs: list[dict[str, Any]] = []
        for (a, split), cell_recs in groups.items():
            if a != agent:
                continue
            recs += cell_recs
            cpu_by[(agent, split)] = _mean(
                [float((r.get("runtime") or {}).get("cpu_s") or 0.0) for r in cell_recs]
            )
        comp: dict[str, list[float]] = defaultdict(list)
        for r in recs:
            t = r.get("timings") or {}
            for k in (*TOP_LEVEL, *NESTED, "total"):
                comp[k].append(float(t.get(k) or 0.0))
            comp["other"].append(
                float(t.get("total") or 0.0) - sum(float(t.get(k) or 0.0) for k in TOP_LEVEL)
            )
            comp["cpu"].append(float((r.get("runtime") or {}).get("cpu_s") or 0.0))
            comp["steps"].append(float(r.get("steps") or 0))
        means = {k: _mean(v) for k, v in comp.items()}
        total = means.get("total", float("nan"))
        shares[agent] = {k: means[k] / total for k in (*TOP_LEVEL, "other")} if total else {}
        row = [agent, str(len(recs)), f"{total:.2f}", f"{means.get('cpu', 0):.2f}"]
        row += [f"{means.get(k, 0):.2f}" for k in (*TOP_LEVEL, "other")]
        row += ["| " + " ".join(f"{means.get(k, 0):.3f}" for k in NESTED), f"{means.get('steps', 0):.0f}"]
        print("  ".join(f"{c:>11}" for c in row))
    print("\nshare of wall time by component")
    for agent, sh in shares.items():
        print(f"  {agent:<16} " + "  ".join(f"{k} {100 * v:4.1f}%" for k, v in sh.items()))

    overhead = _mean(overheads) if overheads else 0.0
    if not overheads:
        print("\n(per-cell start-up not measured: the runs' summaries are of resumes; counted as 0)")
    cells = len(args.agents) * len(args.full_splits)
    work = 0.0
    print(
        f"\nfull matrix: {len(args.agents)} agents x {len(args.full_splits)} splits x {args.full_episodes} episodes"
    )
    for agent in args.agents:
        sampled = [v for (a, _), v in cpu_by.items() if a == agent]
        fallback = _mean(sampled)
        agent_work = sum(args.full_episodes * cpu_by.get((agent, s), fallback) for s in args.full_splits)
        work += agent_work
        print(f"  {agent:<16} {agent_work / 60:7.1f} CPU min")
    wall = work / args.full_workers + cells * overhead
    print(
        f"  work {work / 60:.1f} CPU min; with {args.full_workers} workers on idle cores about "
        f"{wall / 60:.1f} min (+ {cells} cells x {overhead:.1f} s start-up included); "
        f"budget {args.budget_min:.0f} min: {'within' if wall / 60 <= args.budget_min else 'OVER'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
