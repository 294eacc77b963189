"""Fit the early trigger's estimate of P(target in the counted pool) on exploration traces.

Development tool (not used by any agent at run time). Reads traces written by
``scripts/trigger_traces.py`` (comparison switched off, one row per step) and fits a logistic model
of "the target is among the counted candidates" on what the agent itself can read at that step
(``agents/trigger.py:in_pool_features``: counted candidates, step, steps since the counted pool
last grew). Prints the weights in the order of
``agent.trigger.in_pool_weights``, the log-loss and a calibration table, fitted on the first trace
directory and, when more are given, checked on the others (held out); ``--all`` then fits on all
of them together (the weights printed last).

Fit on development episodes only (the project's are ``?seed=7``), never on the evaluation
episodes (``?seed=0``, the default).

Example:
    PYTHONPATH=src python scripts/fit_in_pool.py /tmp/traces_vs7 /tmp/traces_vu7 --all [--verified]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from procompnav.agents.config import IN_POOL_FEATURES
from procompnav.agents.trigger import in_pool_features

SAMPLE_EVERY = 5  # steps between rows used (neighbouring steps are nearly the same sample)
L2 = 1e-3  # ridge on the weights (not the intercept), for a well-posed Newton step


def samples(trace_dir: Path, verified: bool) -> tuple[np.ndarray, np.ndarray]:
    """(features, labels) of every SAMPLE_EVERY-th step with at least one counted candidate."""
    xs: list[list[float]] = []
    ys: list[float] = []
    for line in (trace_dir / "episodes.jsonl").open():
        record = json.loads(line)
        if record.get("error") or "trace" not in record.get("extra", {}) or record.get("target_id") is None:
            continue  # an episode that failed has no usable trace
        trace = record["extra"]["trace"]
        col = {name: k for k, name in enumerate(trace["columns"])}
        target = int(record["target_id"])
        best, grew_at = 0, 0
        for row in trace["rows"]:
            counted = row[col["accepted_inst" if verified else "mature_inst"]]
            step = int(row[col["step"]])
            if len(counted) > best:
                best, grew_at = len(counted), step
            if not counted or step % SAMPLE_EVERY:
                continue
            xs.append(in_pool_features(len(counted), step, step - grew_at))
            ys.append(float(target in counted))
    return np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)


def fit(x: np.ndarray, y: np.ndarray, iters: int = 50) -> np.ndarray:
    """Logistic regression by Newton's method (IRLS) with a small ridge."""
    w = np.zeros(x.shape[1])
    ridge = np.full(x.shape[1], L2 * len(y))
    ridge[0] = 0.0
    for _ in range(iters):
        p = 1.0 / (1.0 + np.exp(-x @ w))
        grad = x.T @ (p - y) + ridge * w
        hess = (x * (p * (1 - p))[:, None]).T @ x + np.diag(ridge)
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.abs(step).max() < 1e-9:
            break
    return w


def report(name: str, x: np.ndarray, y: np.ndarray, w: np.ndarray) -> None:
    p = np.clip(1.0 / (1.0 + np.exp(-x @ w)), 1e-6, 1 - 1e-6)
    loss = -np.mean(y * np.log(p) + (1 - y) * np.log(1 - p))
    base = np.clip(y.mean(), 1e-6, 1 - 1e-6)
    loss0 = -(base * np.log(base) + (1 - base) * np.log(1 - base))
    print(
        f"{name}: {len(y)} rows, target in pool {100 * y.mean():.1f} %, log-loss {loss:.3f} (constant {loss0:.3f})"
    )
    edges = np.linspace(0, 1, 11)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (p >= lo) & (p < hi if hi < 1 else p <= hi)
        if sel.any():
            print(
                f"  predicted {lo:.1f}-{hi:.1f}: {sel.sum():6d} rows, observed {100 * y[sel].mean():5.1f} %"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("traces", nargs="+", type=Path, help="trace directories (first: fit; others: held out)")
    ap.add_argument("--verified", action="store_true", help="count accepted candidates (pool.verification)")
    ap.add_argument("--all", action="store_true", help="fit on all directories together (after the checks)")
    a = ap.parse_args()
    data = [samples(d, a.verified) for d in a.traces]
    for d, (_, y) in zip(a.traces, data, strict=True):
        if not len(y):
            print(
                f"error: {d} has no step with a counted candidate to fit on; trace more or longer "
                "episodes (scripts/trigger_traces.py)",
                file=sys.stderr,
            )
            raise SystemExit(2)
    print("features:", ", ".join(IN_POOL_FEATURES))
    w = fit(*data[0])
    print(f"fit on {a.traces[0]}:", "[" + ", ".join(f"{v:.3f}" for v in w) + "]")
    report(f"fit {a.traces[0]}", *data[0], w)
    for other, (x, y) in zip(a.traces[1:], data[1:], strict=True):
        report(f"held out {other}", x, y, w)
    if a.all and len(data) > 1:
        x = np.concatenate([x for x, _ in data])
        y = np.concatenate([y for _, y in data])
        w = fit(x, y)
        report("all together", x, y, w)
    print("agent.trigger.in_pool_weights:", "[" + ", ".join(f"{v:.3f}" for v in w) + "]")


if __name__ == "__main__":
    main()
