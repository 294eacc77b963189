"""Result tables in the paper's layouts (Tables 1-3), rendered as Markdown, CSV and LaTeX.

Tables are built from episode records only. Rates (SR, SPL) print as percentages with one decimal
like the paper; NQ and RL with one decimal; an undefined value (no episodes, or NQ of an agent
that never asks) prints as ``-``.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from procompnav.eval.metrics import aggregate

__all__ = [
    "AGENT_TRAITS",
    "Column",
    "Run",
    "Table",
    "split_title",
    "table_ablation",
    "table_cost",
    "table_textnav",
    "table_main",
    "table_user_burden",
]

# Paper Table 1 "Stage" (pool, compare) and Table 2 "Model Condition" (judge, interact) per agent.
AGENT_TRAITS: dict[str, dict[str, Any]] = {
    "aiuta": {"pool": False, "compare": False, "judge": "Indep", "interact": True},
    "pooled": {"pool": True, "compare": False, "judge": "Indep", "interact": True},
    "procompnav": {"pool": True, "compare": True, "judge": "Comp", "interact": True},
    "first-detection": {"pool": False, "compare": False, "judge": "Indep", "interact": False},
}

SPLIT_ORDER = ("val_seen", "val_seen_synonyms", "val_unseen")
SPLIT_TITLES = {"val_seen": "Val Seen", "val_seen_synonyms": "Val Seen Synonyms", "val_unseen": "Val Unseen"}


def split_title(split: str) -> str:
    """``val_seen_synonyms`` -> ``Val Seen Synonyms`` (the paper's column names)."""
    return SPLIT_TITLES.get(split, split.replace("_", " ").title() or "All")


@dataclass
class Run:
    """The records of one labelled run (several run dirs with one label are merged: shards)."""

    label: str
    agent: str
    records: list[dict[str, Any]]
    dirs: list[str] = field(default_factory=list)

    def splits(self) -> list[str]:
        """Splits present, in the paper's order first."""
        present = {str(r.get("split", "")) for r in self.records}
        return [s for s in SPLIT_ORDER if s in present] + sorted(present - set(SPLIT_ORDER))

    def subset(self, split: str | None) -> list[dict[str, Any]]:
        """Records of one split (``None``: all)."""
        return [r for r in self.records if split is None or str(r.get("split", "")) == split]


@dataclass(frozen=True)
class Column:
    """One table column: a group header (may be empty), a name, a value kind, a better direction."""

    group: str
    name: str
    key: str  # CSV column name
    kind: str = "num"  # "pct" (fraction printed x100), "num", "num2" (2 decimals), "mark" (bool), "text"
    better: str = ""  # "up", "down" or ""


@dataclass
class Table:
    """A table: title, the label column's header, columns, and rows of raw values."""

    title: str
    label_header: str
    columns: list[Column]
    rows: list[tuple[str, list[Any]]]

    # -- cell formatting -------------------------------------------------------------------------
    @staticmethod
    def _fmt(col: Column, value: Any, latex: bool = False) -> str:
        if col.kind == "mark":
            if latex:
                return r"\cmark" if value else r"\xmark"
            return "yes" if value else "no"
        if col.kind == "text":
            if value in (None, ""):
                return "--" if latex else "-"
            return _latex_escape(str(value)) if latex else str(value)
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return "--" if latex else "-"
        v = 100.0 * float(value) if col.kind == "pct" else float(value)
        return f"{v:.2f}" if col.kind == "num2" else f"{v:.1f}"

    def _header(self, col: Column, latex: bool) -> str:
        arrow = {"up": (" ↑", r" $\uparrow$"), "down": (" ↓", r" $\downarrow$")}.get(col.better, ("", ""))
        return (_latex_escape(col.name) + arrow[1]) if latex else (col.name + arrow[0])

    # -- renderers -------------------------------------------------------------------------------
    def to_markdown(self) -> str:
        """GitHub Markdown; grouped columns are named ``Group SR ↑``."""
        heads = [self.label_header] + [
            (f"{c.group} " if c.group else "") + self._header(c, latex=False) for c in self.columns
        ]
        lines = [f"**{self.title}**", "", "| " + " | ".join(heads) + " |"]
        lines.append("|" + "|".join([":---"] + [":---:"] * len(self.columns)) + "|")
        for label, values in self.rows:
            cells = [label] + [self._fmt(c, v) for c, v in zip(self.columns, values, strict=True)]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        """CSV with raw values (fractions, not percentages), one header row of keys."""
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(["label"] + [c.key for c in self.columns])
        for label, values in self.rows:
            out: list[Any] = []
            for v in values:
                if isinstance(v, float):
                    out.append("" if math.isnan(v) else f"{v:.6g}")
                elif isinstance(v, bool):
                    out.append(int(v))
                else:
                    out.append("" if v is None else v)
            writer.writerow([label, *out])
        return buf.getvalue()

    def to_latex(self) -> str:
        r"""A booktabs ``tabular`` with ``\multicolumn`` group headers as in the paper.

        Needs ``\usepackage{booktabs}`` and, for check marks, ``\cmark``/``\xmark`` macros
        (e.g. ``\newcommand{\cmark}{\ding{51}}`` with pifont), as the paper uses.
        """
        groups: list[tuple[str, int, int]] = []  # (name, first column index (1-based), span)
        for i, c in enumerate(self.columns, start=2):
            if groups and groups[-1][0] == c.group:
                name, first, span = groups[-1]
                groups[-1] = (name, first, span + 1)
            else:
                groups.append((c.group, i, 1))
        esc = _latex_escape
        lines = [f"% {self.title}", r"\begin{tabular}{l" + "c" * len(self.columns) + "}", r"\toprule"]
        if any(g for g, _, _ in groups):
            cells = [esc(self.label_header)]
            for name, _, span in groups:
                cells.append(rf"\multicolumn{{{span}}}{{c}}{{{esc(name)}}}" if span > 1 else esc(name))
            lines.append(" & ".join(cells) + r" \\")
            rules = "".join(rf"\cmidrule(lr){{{a}-{a + s - 1}}}" for g, a, s in groups if g)
            if rules:
                lines.append(rules)
            lines.append(" & ".join([""] + [self._header(c, latex=True) for c in self.columns]) + r" \\")
        else:
            lines.append(
                " & ".join([esc(self.label_header)] + [self._header(c, latex=True) for c in self.columns])
                + r" \\"
            )
        lines.append(r"\midrule")
        for label, values in self.rows:
            cells = [esc(label)] + [
                self._fmt(c, v, latex=True) for c, v in zip(self.columns, values, strict=True)
            ]
            lines.append(" & ".join(cells) + r" \\")
        lines += [r"\bottomrule", r"\end{tabular}"]
        return "\n".join(lines) + "\n"


# LaTeX's ten special characters, replaced in one pass: the braces that a replacement adds (a
# backslash becomes \textbackslash{}) must not be escaped again by a later replacement
_LATEX_SPECIALS = {
    "\\": r"\textbackslash{}",
    "{": r"\{",
    "}": r"\}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}
_LATEX_SPECIAL_RE = re.compile("|".join(re.escape(c) for c in _LATEX_SPECIALS))


def _latex_escape(text: str) -> str:
    r"""``text`` as literal LaTeX text: every special character escaped.

    Example:
        >>> print(_latex_escape(r"a_b & {c} ~ ^ \ 5% #1 $x$"))
        a\_b \& \{c\} \textasciitilde{} \textasciicircum{} \textbackslash{} 5\% \#1 \$x\$
    """
    return _LATEX_SPECIAL_RE.sub(lambda m: _LATEX_SPECIALS[m.group(0)], text)


def _splits(runs: Sequence[Run]) -> list[str]:
    present: set[str] = set()
    for run in runs:
        present |= set(run.splits())
    return [s for s in SPLIT_ORDER if s in present] + sorted(present - set(SPLIT_ORDER))


def _traits(agent: str) -> dict[str, Any]:
    return AGENT_TRAITS.get(agent, {"pool": None, "compare": None, "judge": "", "interact": None})


def table_user_burden(runs: Sequence[Run]) -> Table:
    """Paper Table 1: SR, RL, NQ per split and decision strategy, with the Pool/Compare stages."""
    splits = _splits(runs)
    cols = [Column("Stage", "Pool", "pool", "mark"), Column("Stage", "Compare", "compare", "mark")]
    for s in splits:
        t = split_title(s)
        cols += [
            Column(t, "SR", f"{s}_sr", "pct", "up"),
            Column(t, "RL", f"{s}_rl", "num", "down"),
            Column(t, "NQ", f"{s}_nq", "num", "down"),
        ]
    rows = []
    for run in runs:
        tr = _traits(run.agent)
        vals: list[Any] = [tr["pool"], tr["compare"]]
        for s in splits:
            m = aggregate(run.subset(s))
            vals += [m["sr"], m["rl"], m["nq"]]
        rows.append((run.label, vals))
    return Table("Table 1: user burden by decision strategy", "Decision Strategy", cols, rows)


def table_main(runs: Sequence[Run]) -> Table:
    """Paper Table 2: SR and SPL per split and method, with the Judge/Interact model conditions."""
    splits = _splits(runs)
    cols = [
        Column("Model Condition", "Judge", "judge", "text"),
        Column("Model Condition", "Interact", "interact", "mark"),
    ]
    for s in splits:
        t = split_title(s)
        cols += [Column(t, "SR", f"{s}_sr", "pct", "up"), Column(t, "SPL", f"{s}_spl", "pct", "up")]
    rows = []
    for run in runs:
        tr = _traits(run.agent)
        vals: list[Any] = [tr["judge"], tr["interact"]]
        for s in splits:
            m = aggregate(run.subset(s))
            vals += [m["sr"], m["spl"]]
        rows.append((run.label, vals))
    return Table("Table 2: main results", "Method", cols, rows)


def table_ablation(runs: Sequence[Run]) -> Table:
    """Paper Table 3 (and App. G/H) layout: SR, SPL, NQ, RL and steps per variant, all records."""
    cols = [
        Column("", "SR", "sr", "pct", "up"),
        Column("", "SPL", "spl", "pct", "up"),
        Column("", "NQ", "nq", "num", "down"),
        Column("", "RL", "rl", "num", "down"),
        Column("", "Steps", "steps", "num"),
    ]
    rows = []
    for run in runs:
        m = aggregate(run.records)
        rows.append((run.label, [m["sr"], m["spl"], m["nq"], m["rl"], m["steps"]]))
    splits = ", ".join(split_title(s) for s in _splits(runs)) or "no episodes"
    return Table(f"Ablations ({splits})", "Method", cols, rows)


def _mean_timing(records: Sequence[dict[str, Any]], *keys: str) -> float:
    if not records:
        return math.nan
    return sum(sum(float((r.get("timings") or {}).get(k) or 0.0) for k in keys) for r in records) / len(
        records
    )


def table_cost(runs: Sequence[Run]) -> Table:
    """Paper App. I layout: per-episode cost, one column per run (means over its records).

    MLLM/LLM time = ``llm`` + ``captioning`` (the captioner is the MLLM in the paper setting);
    exploration time = total - MLLM/LLM - NLI - user, as the paper splits its wall time.
    """
    # two decimals, as the paper's App. I table
    cols = [Column("", run.label, _slug_key(run.label), "num2") for run in runs]
    metrics: list[tuple[str, list[float]]] = []
    for name, fn in (
        ("Total runtime (s)", lambda rs: _mean_timing(rs, "total")),
        ("Number of steps", lambda rs: aggregate(rs)["steps"]),
        ("MLLM/LLM inference time (s)", lambda rs: _mean_timing(rs, "llm", "captioning")),
        ("NLI inference time (s)", lambda rs: _mean_timing(rs, "nli")),
        ("User time (s)", lambda rs: _mean_timing(rs, "user")),
        (
            "Exploration time (s)",
            lambda rs: _mean_timing(rs, "total") - _mean_timing(rs, "llm", "captioning", "nli", "user"),
        ),
    ):
        metrics.append((name, [fn(run.records) for run in runs]))
    return Table("Per-episode computational cost", "Metric", cols, metrics)


def _slug_key(label: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in label.lower()).strip("_") or "run"


def is_textnav(record: dict[str, Any]) -> bool:
    """Whether a record comes from a TextNav episode (``episode_info.benchmark``)."""
    return str((record.get("episode_info") or {}).get("benchmark", "")) == "textnav"


def coin_runs(runs: Sequence[Run]) -> list[Run]:
    """The runs restricted to their CoIN (non-TextNav) records; runs left empty are dropped."""
    out = [Run(r.label, r.agent, [x for x in r.records if not is_textnav(x)], r.dirs) for r in runs]
    return [r for r in out if r.records]


def table_textnav(runs: Sequence[Run]) -> Table:
    """Paper Table 4 layout (TextNav): SR and SPL per method with the Judgment column."""
    cols = [
        Column("", "Judgment", "judgment", "text"),
        Column("", "SR", "sr", "pct", "up"),
        Column("", "SPL", "spl", "pct", "up"),
    ]
    rows = []
    for run in runs:
        recs = [r for r in run.records if is_textnav(r)]
        if recs:
            m = aggregate(recs)
            rows.append((run.label, [_traits(run.agent)["judge"], m["sr"], m["spl"]]))
    return Table("Table 4: TextNav", "Method", cols, rows)
