"""Wall time of whole episodes on ProcHouse with the offline models, split by component.

Pinned to one CPU core (single-threaded BLAS). Prints the median and p90 episode wall time (and
process CPU time, which other processes on a busy machine do not inflate), the mean seconds per
component, and SR / SPL / NQ / RL / termination counts per agent. NQ is averaged over episodes
with at least one question, RL over all episodes (paper Sec. 5.1, authors' code §6.5).

Usage::

    python benchmarks/bench_episode.py                       # procompnav, 10 episodes
    python benchmarks/bench_episode.py --agents procompnav pooled aiuta first-detection -n 30
    python benchmarks/bench_episode.py --set sim.width=128 --set sim.height=128
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import Counter, defaultdict  # noqa: E402


def p90(xs: list[float]) -> float:
    """The 90th percentile (nearest rank) of ``xs``."""
    k = len(xs) - 1
    return sorted(xs)[min(k, int(round(0.9 * k)))]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", nargs="+", default=["procompnav"])
    parser.add_argument("-n", "--episodes", type=int, default=10)
    parser.add_argument("--dataset", default="prochouse:val_seen?n=10")
    parser.add_argument("--set", dest="sets", action="append", default=[], help="section.field=value")
    parser.add_argument("--all-cores", action="store_true", help="do not pin to one core")
    parser.add_argument("--out", default="", help="append every record as a JSON line to this file")
    args = parser.parse_args()
    if not args.all_cores and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    from procompnav.agents.episode import run_episode
    from procompnav.agents.models import build_models
    from procompnav.config import load_config
    from procompnav.sim.datasets import load_dataset

    cfg0 = load_config(None, args.sets)
    t0 = time.perf_counter()
    ds = load_dataset(args.dataset)
    episodes = ds.episodes[: args.episodes]
    print(f"dataset {args.dataset}: {len(episodes)} episodes loaded in {time.perf_counter() - t0:.2f} s")
    t0 = time.perf_counter()
    models = build_models(cfg0)
    print(f"models built in {time.perf_counter() - t0:.2f} s")
    sim = ds.make_simulator(cfg0.sim)
    for name in args.agents:
        cfg = load_config(None, [*args.sets, f"agent.name={name}"])
        walls: list[float] = []
        cpus: list[float] = []
        parts: dict[str, float] = defaultdict(float)
        records = []
        for i, ep in enumerate(episodes):
            t, c = time.perf_counter(), time.process_time()
            rec = run_episode(cfg, ep, sim, models, seed=i)
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
            records.append(rec)
            if args.out:
                with open(args.out, "a", encoding="utf-8") as fh:
                    fh.write(json.dumps(rec.to_dict()) + "\n")
            for k, v in rec.timings.items():
                parts[k] += v
            if rec.error:
                print(f"  episode {ep.episode_id}: ERROR {rec.error.splitlines()[0]}", file=sys.stderr)
        n = len(records)
        sr = sum(r.success for r in records) / n
        spl = sum(r.spl for r in records) / n
        asked = [r.nq for r in records if r.nq > 0]
        nq = sum(asked) / len(asked) if asked else 0.0  # paper: per episode with interaction
        rl = sum(r.rl for r in records) / n  # paper: tokens per episode (authors' code §6.5)
        dsr = sum(r.distractor_success for r in records) / n
        print(f"\n== {name}: {n} episodes ==")
        print(
            f"wall per episode: median {statistics.median(walls):.2f} s, p90 {p90(walls):.2f} s, "
            f"max {max(walls):.2f} s"
        )
        # CPU seconds of this process (all threads): the cost without other processes' contention
        print(f"CPU per episode:  median {statistics.median(cpus):.2f} s, p90 {p90(cpus):.2f} s")
        print(
            f"SR {100 * sr:.1f}  SPL {100 * spl:.1f}  NQ {nq:.2f}  RL {rl:.2f}  distractor-SR {100 * dsr:.1f}"
        )
        print(
            f"steps: mean {statistics.mean(r.steps for r in records):.1f}; "
            f"pool size: mean {statistics.mean(r.pool_size for r in records):.2f}; "
            f"target in pool: {sum(any(c['is_target'] for c in r.candidates) for r in records)}/{n}"
        )
        print("termination:", dict(Counter(r.termination for r in records)))
        print("mean seconds per episode by component (components nest: rcj includes nli/llm/user):")
        for k in sorted(parts, key=lambda k: -parts[k]):
            print(f"  {k:12s} {parts[k] / n:8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
