"""How much wider the report's house-level intervals are than the episode-level ones it used to give.

    PYTHONPATH=src python scripts/interval_widths.py RUN_DIR... [--labels L...] [--baseline LABEL]

Reads the runs as ``procompnav report`` does (one row per label: shards, splits and worlds of one
method merge) and prints, as a Markdown table, every run against the reference (default: the
first run) per split and over all splits: ΔSR, ΔSPL and SPL run / ref with the interval that
resamples houses (the report's) and the one that resamples episodes as if independent
(``Intervals(by_house=False)``), and the ratio of their widths; then each run's own SR and SPL
the same way. Same seed and resamples as the report (2000, seed 0).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _fmt(iv, scale: float, sign: str = "") -> str:
    digits = 2 if scale == 1.0 else 1
    iv = iv.scaled(scale)
    return f"{iv.estimate:{sign}.{digits}f} [{iv.lo:{sign}.{digits}f}, {iv.hi:{sign}.{digits}f}]"


def _ratio(house, episode) -> str:
    width = episode.hi - episode.lo
    return f"{(house.hi - house.lo) / width:.2f}" if width > 0 else "-"


def _comparisons(runs, baseline, ci):
    """(run, split) -> PairedComparison per split and, with several splits, over all of them."""
    from procompnav.eval.paired import MatchedSplit, compare_pairs, matched_splits

    matches, _ = matched_splits(runs, baseline)
    if len({m.split for m in matches}) > 1:
        pooled: dict[str, MatchedSplit] = {}
        for m in matches:
            pooled.setdefault(m.run.label, MatchedSplit(m.run, m.ref, "all", [])).pairs.extend(m.pairs)
        matches = [*matches, *pooled.values()]
    return {(m.run.label, m.split): compare_pairs(m, ci) for m in matches}


def widths(runs: Sequence, baseline: str | None = None) -> list[str]:
    """The Markdown lines of both tables (module docstring)."""
    from procompnav.eval.tables import Intervals

    house, episode = Intervals(), Intervals(by_house=False)
    by_house, by_episode = _comparisons(runs, baseline, house), _comparisons(runs, baseline, episode)
    lines = [
        "| Run | Reference | Split | n (houses) | Metric | houses resampled | episodes resampled | width ratio |",
        "|:---|:---|:---|:---:|:---|:---:|:---:|:---:|",
    ]
    for key, h in by_house.items():
        e = by_episode[key]
        for name, hv, ev, scale, sign in (
            ("ΔSR", h.sr_diff, e.sr_diff, 100.0, "+"),
            ("ΔSPL", h.spl_diff, e.spl_diff, 100.0, "+"),
            ("SPL run / ref", h.spl_ratio, e.spl_ratio, 1.0, ""),
        ):
            lines.append(
                f"| {h.label} | {h.reference} | {key[1]} | {hv.n} ({hv.clusters}) | {name} | "
                f"{_fmt(hv, scale, sign)} | {_fmt(ev, scale, sign)} | {_ratio(hv, ev)} |"
            )
    lines += [
        "",
        "| Run | n (houses) | Metric | houses resampled | episodes resampled | width ratio |",
        "|:---|:---:|:---|:---:|:---:|:---:|",
    ]
    for run in runs:
        h, e = house.of(run.records), episode.of(run.records)
        for name in ("sr", "spl"):
            lines.append(
                f"| {run.label} | {h[name].n} ({h[name].clusters}) | {name.upper()} | "
                f"{_fmt(h[name], 100.0)} | {_fmt(e[name], 100.0)} | {_ratio(h[name], e[name])} |"
            )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dirs", nargs="+")
    ap.add_argument("--labels", nargs="+", default=None, help="one label per run dir")
    ap.add_argument("--baseline", default=None, help="the reference run's label (default: the first run)")
    args = ap.parse_args(argv)
    from procompnav.errors import ProCompNavError
    from procompnav.eval.report import load_runs

    try:
        runs = load_runs(args.run_dirs, args.labels)
        print("\n".join(widths(runs, args.baseline)))
    except ProCompNavError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
