"""Evaluation throughput and worker memory: N ProcHouse episodes with K workers.

    python benchmarks/bench_eval.py                       # 100 episodes, 2 workers, real agent
    python benchmarks/bench_eval.py --episodes 10 --workers 1 --agent aiuta
    python benchmarks/bench_eval.py --fake                # the harness alone (fake episodes)

Prints wall time, episodes per minute, mean per-episode seconds by component, and the peak RSS of
each worker process (from resource.getrusage in the worker, stored in each record's ``runtime``).
Targets (issue): 100 episodes with 2 workers <= 5 min on a 2-core laptop; <= 1.5 GB per worker.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections import defaultdict
from typing import Any

from procompnav.config import load_config
from procompnav.eval.records import read_records
from procompnav.eval.runner import evaluate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--agent", default="procompnav")
    ap.add_argument("--dataset", default="prochouse:val_seen")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--fake", action="store_true", help="fake episodes: measures the harness only")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()

    cfg = load_config(None, args.overrides)
    out = args.out or tempfile.mkdtemp(prefix="bench_eval_")
    kwargs: dict[str, Any] = {}
    dataset = args.dataset
    if args.fake:
        from procompnav.eval.fakes import FakeDataset, fake_build_models, fake_run_episode

        dataset = FakeDataset(n=args.episodes)
        kwargs = {"episode_fn": fake_run_episode, "models_fn": fake_build_models}
    t0 = time.perf_counter()
    s = evaluate(
        cfg, dataset, args.agent, out, episodes=args.episodes, workers=args.workers, progress=True, **kwargs
    )
    wall = time.perf_counter() - t0
    recs = read_records(out)
    rss: dict[int, float] = defaultdict(float)
    for r in recs:
        rt = r.get("runtime") or {}
        rss[rt.get("pid", 0)] = max(rss[rt.get("pid", 0)], float(rt.get("max_rss_mb") or 0))
    comp: dict[str, float] = defaultdict(float)
    for r in recs:
        for k, v in (r.get("timings") or {}).items():
            comp[k] += float(v) / max(len(recs), 1)
    print(f"run dir: {out}")
    print(f"episodes: {s.episodes}  errors: {s.errors}  workers: {args.workers}  agent: {args.agent}")
    print(
        f"wall: {wall:.1f} s  ({60.0 * s.episodes / wall:.1f} episodes/min, {wall / max(s.episodes, 1):.2f} s/episode)"
    )
    print(f"SR {100 * s.sr:.1f}  SPL {100 * s.spl:.1f}  NQ {s.nq:.2f}  RL {s.rl:.1f}")
    cpu = sum(float((r.get("runtime") or {}).get("cpu_s") or 0.0) for r in recs)
    print(
        f"worker CPU: {cpu:.1f} s in all, {cpu / max(len(recs), 1):.2f} s/episode; on {args.workers} idle cores "
        f"{s.episodes} episodes would take about {cpu / args.workers:.0f} s"
    )
    steps = sum(int(r.get("steps") or 0) for r in recs) / max(len(recs), 1)
    print(f"mean steps/episode: {steps:.1f}")
    print(
        "mean seconds per episode by component: " + ", ".join(f"{k} {v:.2f}" for k, v in sorted(comp.items()))
    )
    for pid, mb in sorted(rss.items()):
        print(f"worker pid {pid}: peak RSS {mb:.0f} MiB")


if __name__ == "__main__":
    main()
