"""Time the pure core: core-set peeling, entailment scoring and a whole RCJ run with stub models.

Usage: python benchmarks/bench_core.py [--sizes 5 10 20 50] [--pairs 1000000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from procompnav.core import (
    Answer,
    Candidate,
    RCJConfig,
    RecursiveComparativeJudgment,
    core_set,
    entailment_score,
    similarity_matrix,
)


def best_of(fn, *args, repeat: int = 5) -> float:
    """Best wall time of ``repeat`` calls of ``fn(*args)``, in seconds."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    return min(times)


class Crisp:
    """Entail iff the attribute word occurs in the description."""

    def logits(self, premises, hypotheses):
        has = np.array(
            [h.split(" has the attribute ", 1)[1] in p for p, h in zip(premises, hypotheses, strict=True)]
        )
        out = np.zeros((len(premises), 3))
        out[:, 0] = np.where(has, 6.0, -6.0)
        return out


class Shared:
    def propose(self, descriptions, category, exclude):
        sets = [set(d.split()) for d in descriptions]
        return sorted(set.intersection(*sets) - set(exclude))[:10]


class Truthful:
    def __init__(self, words):
        self.words = words

    def answer(self, question):
        yes = question.attribute in self.words
        return Answer("yes" if yes else "no", yes, 1)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--sizes", type=int, nargs="+", default=[5, 10, 20, 50], help="pool sizes of the core set"
    )
    ap.add_argument("--rcj-sizes", type=int, nargs="+", default=[5, 10, 20], help="pool sizes of the RCJ run")
    ap.add_argument("--pairs", type=int, default=1_000_000, help="NLI logit triples scored at once")
    ap.add_argument("--repeat", type=int, default=5, help="calls per measurement (the best is printed)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    for n in args.sizes:
        t = rng.normal(size=(n, 384))
        i = rng.normal(size=(n, 1024))
        s = similarity_matrix(t, i)
        sim_ms = best_of(similarity_matrix, t, i, repeat=args.repeat) * 1e3
        print(f"similarity_matrix n={n:3d} (384+1024 dims): {sim_ms:8.3f} ms")
        print(
            f"core_set          n={n:3d}:                  {best_of(core_set, s, repeat=args.repeat) * 1e3:8.3f} ms"
        )
    logits = rng.normal(size=(args.pairs, 3))
    score_ms = best_of(entailment_score, logits, repeat=args.repeat) * 1e3
    print(f"entailment_score  {args.pairs:.0e} pairs:                 {score_ms:8.3f} ms")

    vocab = [f"w{k}" for k in range(12)]
    for n in args.rcj_sizes:
        sets = [set(rng.choice(vocab, size=6, replace=False)) for _ in range(n)]
        cands = [
            Candidate(k, " ".join(sorted(w)), rng.normal(size=384), rng.normal(size=1024))
            for k, w in enumerate(sets)
        ]
        rcj = RecursiveComparativeJudgment(RCJConfig(question_budget=10), Shared(), Crisp())
        user = Truthful(sets[0])
        dt = best_of(rcj.run, cands, "cabinet", user, repeat=args.repeat)
        res = rcj.run(cands, "cabinet", user)
        print(
            f"RCJ run           n={n:3d}: {dt * 1e3:8.3f} ms  ({len(res.rounds)} rounds, status {res.status})"
        )


if __name__ == "__main__":
    main()
