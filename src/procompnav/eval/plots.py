r"""Report plots from records: the termination-step histogram (paper Fig. 4) and SR vs RL.

Every picture draws its text literally (:func:`drawn_literally`): a label, a category or an answer
holding ``$`` is text, not TeX for matplotlib's mathtext (where ``$\frac{1}{2$`` raised).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from procompnav.agents.record import TARGET_STAGES
from procompnav.eval.metrics import aggregate, termination_histogram
from procompnav.eval.pool_tables import STAGE_TITLES, target_stage_summary
from procompnav.eval.tables import Run, split_title
from procompnav.eval.untrusted import one_line

__all__ = [
    "drawn_literally",
    "max_steps_of",
    "plot_sr_vs_rl",
    "plot_target_stages",
    "plot_termination_histogram",
]

DEFAULT_MAX_STEPS = 500  # paper Sec. 5.1: CoIN episodes end at 500 steps


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")  # files only; never open a window (headless servers, CI)
    import matplotlib.pyplot as plt

    return plt


_F = TypeVar("_F", bound=Callable[..., Any])


def drawn_literally(draw: _F) -> _F:
    """Run ``draw`` (a function that makes and saves a figure) with every text drawn as typed.

    Inside it matplotlib parses no ``$...$`` mathtext and uses no TeX (``text.parse_math`` and
    ``text.usetex`` off), so model and user text can neither crash a report nor be drawn as
    other symbols. The caller's own matplotlib settings are left as they were.
    """

    @functools.wraps(draw)
    def literal(*args: Any, **kwargs: Any) -> Any:
        import matplotlib

        with matplotlib.rc_context({"text.parse_math": False, "text.usetex": False}):
            return draw(*args, **kwargs)

    return literal  # type: ignore[return-value]


def max_steps_of(records: Sequence[dict[str, Any]]) -> int:
    """The step limit of the episodes (from ``episode_info``), the paper's 500 if unknown."""
    limits = [int((r.get("episode_info") or {}).get("max_steps") or 0) for r in records]
    limits = [x for x in limits if x > 0]
    return max(limits) if limits else DEFAULT_MAX_STEPS


@drawn_literally
def plot_termination_histogram(runs: Sequence[Run], path: str | Path, bin_width: int = 100) -> Path:
    """Paper Fig. 4: terminated episodes per step bin and cumulative successes, one colour per run.

    Bars (left axis) count terminated episodes, lines (right axis) the cumulative successful
    episodes; the max-step bin is separate.

    Args:
        runs: labelled runs (each run's records of all splits).
        path: PNG file to write.
        bin_width: bin width in steps (paper: 100).
    """
    plt = _pyplot()
    max_steps = max([max_steps_of(r.records) for r in runs] or [DEFAULT_MAX_STEPS])
    fig, ax = plt.subplots(figsize=(7.0, 4.0), dpi=120)
    ax2 = ax.twinx()
    n = max(len(runs), 1)
    width = 0.8 / n
    labels: list[str] = []
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, run in enumerate(runs):
        labels, counts, succ = termination_histogram(run.records, max_steps, bin_width)
        x = np.arange(len(labels))
        color = colors[k % len(colors)]
        ax.bar(
            x - 0.4 + width * (k + 0.5),
            counts,
            width=width,
            color=color,
            alpha=0.55,
            label=f"{one_line(run.label)} (terminated)",
        )
        ax2.plot(x, np.cumsum(succ), marker="o", color=color, label=f"{one_line(run.label)} (cum. successes)")
    ax.set_xticks(np.arange(len(labels)))
    ax.set_xticklabels(labels, rotation=30, ha="right")
    ax.set_xlabel("termination step")
    ax.set_ylabel("terminated episodes")
    ax2.set_ylabel("cumulative successful episodes")
    ax2.set_ylim(bottom=0)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    ax.set_title("Episode termination steps")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    plt.close(fig)
    return out


@drawn_literally
def plot_sr_vs_rl(runs: Sequence[Run], path: str | Path) -> Path:
    """SR (%) against RL (tokens per episode), one marker per run and split."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=120)
    markers = "osD^vP*X"
    rls: list[float] = []
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, run in enumerate(runs):
        for j, split in enumerate(run.splits()):
            m = aggregate(run.subset(split))
            rls.append(m["rl"])
            ax.scatter(
                [m["rl"]],
                [100.0 * m["sr"]],
                color=colors[k % len(colors)],
                marker=markers[j % len(markers)],
                label=one_line(f"{run.label} / {split_title(split)}"),
                clip_on=False,  # a marker at SR 100 or RL 0 is drawn whole, over the frame
            )
    positive = [v for v in rls if v > 0]
    if positive and max(positive) / min(positive) > 20:
        ax.set_xscale("log")  # open-ended answers cost ~100x the tokens of yes/no ones (paper Table 1)
    ax.set_ylim(0, 105)  # SR is a percentage: the same axis for every report, 100 inside it
    ax.set_xlabel("RL (user-response tokens per episode, lower is better)")
    ax.set_ylabel("SR (%)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Success rate vs user burden")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    plt.close(fig)
    return out


# one colour per TARGET_STAGES entry: reached (green), lost at the check (red), waiting (orange),
# missed by the detector (purple), not found by exploring yet (grey)
_STAGE_COLORS = ("#2ca02c", "#d62728", "#ff7f0e", "#9467bd", "#9a9a9a")


@drawn_literally
def plot_target_stages(runs: Sequence[Run], path: str | Path) -> Path:
    """Where the target was at the first trigger: one stacked bar per run (``table_target_stage``).

    Each bar is 100 % of the run's episodes that compared, split into ``TARGET_STAGES``; shares of
    at least 4 % are written on the bar.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 0.9 + 0.45 * len(runs)), dpi=120)
    summaries = [target_stage_summary(run.records) for run in runs]
    for k, s in enumerate(summaries):
        left = 0.0
        for stage, color in zip(TARGET_STAGES, _STAGE_COLORS, strict=True):
            share = 0.0 if np.isnan(s[stage]) else 100.0 * s[stage]
            ax.barh(k, share, left=left, color=color, label=STAGE_TITLES[stage] if k == 0 else None)
            if share >= 4.0:
                ax.text(
                    left + share / 2, k, f"{share:.0f}", ha="center", va="center", fontsize=7, color="white"
                )
            left += share
    ax.set_yticks(
        range(len(runs)),
        [f"{one_line(run.label)} (n={int(s['episodes'])})" for run, s in zip(runs, summaries, strict=True)],
    )
    ax.invert_yaxis()  # the first run on top, as in the table
    ax.set_xlim(0, 100)
    ax.set_xlabel("episodes that compared (%)")
    ax.set_title("Where the target was at the comparison trigger")
    ax.legend(
        fontsize=7,
        ncol=len(TARGET_STAGES),
        loc="upper center",
        bbox_to_anchor=(0.5, -0.35 - 0.05 / max(1, len(runs))),
        frameon=False,
    )
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)
    return out
