r"""Result tables in the paper's layouts (Tables 1-4), rendered as Markdown, CSV and LaTeX.

Tables are built from episode records only. Rates (SR, SPL) print as percentages with one decimal
like the paper; NQ and RL with one decimal; an undefined value (no episodes, or NQ of an agent
that never asks) prints as ``-``.

Every SR, SPL, NQ and RL cell carries its sample size and a 95 % percentile bootstrap interval
over *houses* (:func:`procompnav.eval.metrics.metric_intervals`: a drawn house, ``scene_id``,
brings all its episodes; 2000 resamples, seed 0 unless :class:`Intervals` says otherwise):
Markdown ``61.0 [51.2, 70.4] (n=100, 20 houses)``, ``[no CI: 1 house]`` where one house leaves
nothing to resample, ``(n=100)`` without a house count where records have no ``scene_id`` (the
episodes are resampled then, and the table's title says so); CSV one
column each for the value, ``_lo``, ``_hi``, the sample size (``n``, ``val_seen_n``; NQ's own
``nq_n``, the episodes with interaction) and the houses (``houses``, ``val_seen_houses``); LaTeX
``61.0 {\scriptsize [51.2, 70.4]}`` with each row's sample sizes in a trailing ``%`` comment, so the
paper's layout is kept. A table with interval cells says so in its title ("95 % CI, houses
resampled").
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from procompnav.core.stats import DEFAULT_LEVEL, DEFAULT_RESAMPLES, Interval
from procompnav.errors import ConfigError
from procompnav.eval.metrics import aggregate, interval, metric_intervals
from procompnav.eval.untrusted import latex_comment, latex_text, markdown_text

__all__ = [
    "AGENT_TRAITS",
    "Cell",
    "Column",
    "Intervals",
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
    """The records of one labelled run (several run dirs with one label are merged: shards).

    ``worlds`` maps an episode id to the ProcHouse world (dataset seed) of the run dir it came
    from, for runs over several worlds (:mod:`procompnav.eval.world_tables`); empty when unknown.
    """

    label: str
    agent: str
    records: list[dict[str, Any]]
    dirs: list[str] = field(default_factory=list)
    worlds: dict[str, int] = field(default_factory=dict)

    def splits(self) -> list[str]:
        """Splits present, in the paper's order first."""
        present = {str(r.get("split", "")) for r in self.records}
        return [s for s in SPLIT_ORDER if s in present] + sorted(present - set(SPLIT_ORDER))

    def subset(self, split: str | None) -> list[dict[str, Any]]:
        """Records of one split (``None``: all)."""
        return [r for r in self.records if split is None or str(r.get("split", "")) == split]


@dataclass(frozen=True)
class Intervals:
    """How the tables' confidence intervals are computed (percentile bootstrap over houses).

    Attributes:
        resamples: bootstrap resamples per cell (Efron & Tibshirani 1993 advise >= 1000).
        level: coverage of each interval, in (0, 1).
        seed: seeds every cell's resampling (the same seed for each cell, so cells over the
            same episodes resample them alike).
        by_house: resample houses (``scene_id``), each with all its episodes, the default; False
            resamples episodes as if independent (narrower where a house's episodes resemble
            each other: kept to show by how much).
    """

    resamples: int = DEFAULT_RESAMPLES
    level: float = DEFAULT_LEVEL
    seed: int = 0
    by_house: bool = True

    def __post_init__(self) -> None:
        if self.resamples < 1:
            raise ConfigError(f"Intervals.resamples={self.resamples} must be >= 1 (e.g. 2000)")
        if not 0.0 < self.level < 1.0:
            raise ConfigError(f"Intervals.level={self.level} must be in (0, 1) (e.g. 0.95)")

    def of(self, records: Sequence[dict[str, Any]]) -> dict[str, Interval]:
        """SR, SPL, NQ and RL of ``records`` with their intervals."""
        return metric_intervals(
            records, resamples=self.resamples, level=self.level, seed=self.seed, by_house=self.by_house
        )

    def mean(
        self, values: Sequence[float], houses: Sequence[str] | None, den: Sequence[float] | None = None
    ) -> Interval:
        """``mean(values)`` (or ``sum(values) / sum(den)``) over episodes in ``houses`` (None: no house ids)."""
        where = houses if self.by_house else None
        return interval(values, where, den, resamples=self.resamples, level=self.level, seed=self.seed)

    def describe(self) -> str:
        """One sentence saying how the intervals were made (for report headers)."""
        unit = (
            "houses resampled (cluster bootstrap: a drawn house, scene_id, brings all its episodes; "
            "a cell without a house count comes from records without a scene_id and resamples episodes)"
            if self.by_house
            else "episodes resampled as if independent"
        )
        return (
            f"value [{100 * self.level:g} % CI] (n, houses): percentile bootstrap, {unit}, "
            f"{self.resamples} resamples, seed {self.seed}; NQ's n counts episodes with interaction"
        )


@dataclass(frozen=True)
class Column:
    """One table column: a group header (may be empty), a name, a value kind, a better direction.

    A column with an ``n_key`` holds :class:`~procompnav.core.stats.Interval` cells: the CSV gets
    ``key``, ``key_lo``, ``key_hi`` and, once per row group, the sample size as ``n_key``.
    """

    group: str
    name: str
    key: str  # CSV column name
    # "pct" (fraction printed x100), "dpct" (a signed difference of fractions, x100), "num",
    # "num2" (2 decimals), "dnum"/"dnum2" (a signed difference, 1/2 decimals), "ratio" (a
    # factor, 1.54x), "int", "p" (a p-value), "mark" (bool), "text"; a Cell value overrides it
    kind: str = "num"
    better: str = ""  # "up", "down" or ""
    n_key: str = ""  # CSV column of the cells' sample size; set: cells are Intervals


@dataclass(frozen=True)
class Cell:
    """A value printed with its own kind instead of its column's (a table with one metric per row).

    Attributes:
        value: the raw value (an :class:`~procompnav.core.stats.Interval`, a number or None).
        kind: a :class:`Column` kind, e.g. ``"pct"`` for a rate in a row of rates.
    """

    value: Any
    kind: str


def _unwrap(col: Column, value: Any) -> tuple[Column, Any]:
    if isinstance(value, Cell):
        return dataclasses.replace(col, kind=value.kind), value.value
    return col, value


_SIGNED = ("dpct", "dnum", "dnum2")  # kinds of a difference: printed with their sign
_TWO_DECIMALS = ("num2", "dnum2")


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
        col, value = _unwrap(col, value)
        if col.kind == "mark":
            if latex:
                return r"\cmark" if value else r"\xmark"
            return "yes" if value else "no"
        if col.kind == "text":
            if value in (None, ""):
                return "--" if latex else "-"
            return _latex_escape(str(value)) if latex else str(value)
        if isinstance(value, Interval):
            iv = value.scaled(100.0) if col.kind in ("pct", "dpct") else value
            if math.isnan(iv.estimate):
                return "--" if latex else "-"
            digits = 2 if col.kind in _TWO_DECIMALS + ("ratio",) else 1
            sign = "+" if col.kind in _SIGNED else ""  # a difference shows its sign
            times = "x" if col.kind == "ratio" else ""
            ends = (
                f"[{iv.lo:{sign}.{digits}f}, {iv.hi:{sign}.{digits}f}]"
                if iv.available
                else ("[no CI: 1 house]" if iv.clusters == 1 else "[no CI]")  # nothing to resample
            )
            if latex:
                return rf"{iv.estimate:{sign}.{digits}f}{times} {{\scriptsize {ends}}}"
            return f"{iv.estimate:{sign}.{digits}f}{times} {ends} ({_size(iv)})"
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return "--" if latex else "-"
        if col.kind == "int":
            return str(int(value))
        if col.kind == "p":  # a p-value: three significant digits, tiny ones as < 0.001
            return ("$<$0.001" if latex else "<0.001") if value < 1e-3 else f"{float(value):.3g}"
        v = 100.0 * float(value) if col.kind in ("pct", "dpct") else float(value)
        if col.kind == "ratio":
            return f"{v:.2f}x"
        sign = "+" if col.kind in _SIGNED else ""
        return f"{v:{sign}.{2 if col.kind in _TWO_DECIMALS else 1}f}"

    def titled(self) -> str:
        """The title, followed by how its interval cells were made when it has any.

        "95 % CI, houses resampled"; "episodes resampled" where no cell had house ids (records
        without ``scene_id``, or ``Intervals(by_house=False)``); both where the cells differ.
        """
        ivs = [
            v.value if isinstance(v, Cell) else v
            for _, values in self.rows
            for v in values
            if isinstance(v.value if isinstance(v, Cell) else v, Interval)
        ]
        ivs = [iv for iv in ivs if iv.n]
        if not ivs:
            return self.title
        levels = "/".join(f"{100 * lv:g} %" for lv in sorted({iv.level for iv in ivs}))
        by_house = {bool(iv.clusters) for iv in ivs}
        how = {
            frozenset({True}): "houses resampled",
            frozenset({False}): "episodes resampled",
        }.get(frozenset(by_house), "houses resampled; cells without a house count resampled episodes")
        return f"{self.title} ({levels} CI, {how})"

    def _header(self, col: Column, latex: bool) -> str:
        arrow = {"up": (" ↑", r" $\uparrow$"), "down": (" ↓", r" $\downarrow$")}.get(col.better, ("", ""))
        return (_latex_escape(col.name) + arrow[1]) if latex else (col.name + arrow[0])

    # -- renderers -------------------------------------------------------------------------------
    def to_markdown(self) -> str:
        """GitHub Markdown; grouped columns are named ``Group SR ↑``."""
        heads = [self.label_header] + [
            (f"{c.group} " if c.group else "") + self._header(c, latex=False) for c in self.columns
        ]
        lines = [
            f"**{_md_escape(self.titled())}**",
            "",
            "| " + " | ".join(_md_escape(h) for h in heads) + " |",
        ]
        lines.append("|" + "|".join([":---"] + [":---:"] * len(self.columns)) + "|")
        for label, values in self.rows:
            cells = [label] + [self._fmt(c, v) for c, v in zip(self.columns, values, strict=True)]
            lines.append("| " + " | ".join(_md_escape(c) for c in cells) + " |")
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        """CSV with raw values (fractions, not percentages), one header row of keys.

        An interval column ``sr`` gives ``sr``, ``sr_lo``, ``sr_hi``, preceded by its sample
        size column (``n``) and its houses (``houses``; empty where episodes were resampled)
        where that ``n_key`` first appears.
        """
        header = ["label"]
        seen: set[str] = set()
        for c in self.columns:
            if c.n_key and c.n_key not in seen:
                seen.add(c.n_key)
                header += [c.n_key, _houses_key(c.n_key)]
            header += [c.key, f"{c.key}_lo", f"{c.key}_hi"] if c.n_key else [c.key]
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(header)
        for label, values in self.rows:
            out: list[Any] = []
            seen = set()
            for c, v in zip(self.columns, values, strict=True):
                v = v.value if isinstance(v, Cell) else v
                if c.n_key:
                    iv = v if isinstance(v, Interval) else Interval(math.nan, math.nan, math.nan, 0)
                    if c.n_key not in seen:
                        seen.add(c.n_key)
                        out += [iv.n, iv.clusters or ""]  # houses; empty: episodes resampled
                    out += [_csv_value(iv.estimate), _csv_value(iv.lo), _csv_value(iv.hi)]
                else:
                    out.append(_csv_value(v))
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
        esc, title = _latex_escape, latex_comment(self.titled())  # a newline would end the comment
        lines = [f"% {title}", r"\begin{tabular}{l" + "c" * len(self.columns) + "}", r"\toprule"]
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
            pairs = list(zip(self.columns, values, strict=True))
            cells = [esc(label)] + [self._fmt(c, v, latex=True) for c, v in pairs]
            sizes: dict[str, str] = {}
            for c, v in pairs:
                v = v.value if isinstance(v, Cell) else v
                if c.n_key and isinstance(v, Interval):
                    sizes.setdefault(c.n_key, f"{v.n} ({_houses(v.clusters)})" if v.clusters else str(v.n))
            note = (" % " + latex_comment(", ".join(f"{k}={n}" for k, n in sizes.items()))) if sizes else ""
            lines.append(" & ".join(cells) + r" \\" + note)
        lines += [r"\bottomrule", r"\end{tabular}"]
        return "\n".join(lines) + "\n"


def _houses(count: int) -> str:
    return f"{count} house" if count == 1 else f"{count} houses"


def _size(iv: Interval) -> str:
    """``n=100, 20 houses`` (a house-level interval) or ``n=100`` (episodes resampled: the title says so)."""
    return f"n={iv.n}, {_houses(iv.clusters)}" if iv.clusters else f"n={iv.n}"


def _houses_key(n_key: str) -> str:
    """The CSV column of the houses next to a sample size column: ``n`` -> ``houses``, ``x_n`` -> ``x_houses``."""
    if n_key == "n":
        return "houses"
    return n_key[:-2] + "_houses" if n_key.endswith("_n") else n_key + "_houses"


def _md_escape(cell: str) -> str:
    r"""A Markdown table cell as text: one line, ``|`` as ``\|``, no raw HTML (:func:`markdown_text`)."""
    return markdown_text(cell)


def _csv_value(v: Any) -> Any:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    if isinstance(v, bool):
        return int(v)
    return "" if v is None else v


def _latex_escape(text: str) -> str:
    """``text`` as literal LaTeX text on one line (:func:`procompnav.eval.untrusted.latex_text`)."""
    return latex_text(text)


def _splits(runs: Sequence[Run]) -> list[str]:
    present: set[str] = set()
    for run in runs:
        present |= set(run.splits())
    return [s for s in SPLIT_ORDER if s in present] + sorted(present - set(SPLIT_ORDER))


def _traits(agent: str) -> dict[str, Any]:
    return AGENT_TRAITS.get(agent, {"pool": None, "compare": None, "judge": "", "interact": None})


def table_user_burden(runs: Sequence[Run], ci: Intervals | None = None) -> Table:
    """Paper Table 1: SR, RL, NQ per split and decision strategy, with the Pool/Compare stages.

    Each SR/RL/NQ cell is an :class:`~procompnav.core.stats.Interval` (``ci``, default
    :class:`Intervals`).
    """
    ci = ci or Intervals()
    splits = _splits(runs)
    cols = [Column("Stage", "Pool", "pool", "mark"), Column("Stage", "Compare", "compare", "mark")]
    for s in splits:
        t = split_title(s)
        cols += [
            Column(t, "SR", f"{s}_sr", "pct", "up", n_key=f"{s}_n"),
            Column(t, "RL", f"{s}_rl", "num", "down", n_key=f"{s}_n"),
            Column(t, "NQ", f"{s}_nq", "num", "down", n_key=f"{s}_nq_n"),
        ]
    rows = []
    for run in runs:
        tr = _traits(run.agent)
        vals: list[Any] = [tr["pool"], tr["compare"]]
        for s in splits:
            m = ci.of(run.subset(s))
            vals += [m["sr"], m["rl"], m["nq"]]
        rows.append((run.label, vals))
    return Table("Table 1: user burden by decision strategy", "Decision Strategy", cols, rows)


def table_main(runs: Sequence[Run], ci: Intervals | None = None) -> Table:
    """Paper Table 2: SR and SPL per split and method, with the Judge/Interact model conditions.

    Each SR/SPL cell is an :class:`~procompnav.core.stats.Interval` (``ci``, default
    :class:`Intervals`).
    """
    ci = ci or Intervals()
    splits = _splits(runs)
    cols = [
        Column("Model Condition", "Judge", "judge", "text"),
        Column("Model Condition", "Interact", "interact", "mark"),
    ]
    for s in splits:
        t = split_title(s)
        cols += [
            Column(t, "SR", f"{s}_sr", "pct", "up", n_key=f"{s}_n"),
            Column(t, "SPL", f"{s}_spl", "pct", "up", n_key=f"{s}_n"),
        ]
    rows = []
    for run in runs:
        tr = _traits(run.agent)
        vals: list[Any] = [tr["judge"], tr["interact"]]
        for s in splits:
            m = ci.of(run.subset(s))
            vals += [m["sr"], m["spl"]]
        rows.append((run.label, vals))
    return Table("Table 2: main results", "Method", cols, rows)


def table_ablation(runs: Sequence[Run], ci: Intervals | None = None) -> Table:
    """Paper Table 3 (and App. G/H) layout: SR, SPL, NQ, RL and steps per variant, all records.

    SR, SPL, NQ and RL cells are :class:`~procompnav.core.stats.Interval` (``ci``); steps a mean.
    """
    ci = ci or Intervals()
    cols = [
        Column("", "SR", "sr", "pct", "up", n_key="n"),
        Column("", "SPL", "spl", "pct", "up", n_key="n"),
        Column("", "NQ", "nq", "num", "down", n_key="nq_n"),
        Column("", "RL", "rl", "num", "down", n_key="n"),
        Column("", "Steps", "steps", "num"),
    ]
    rows = []
    for run in runs:
        m = ci.of(run.records)
        steps = aggregate(run.records)["steps"]
        rows.append((run.label, [m["sr"], m["spl"], m["nq"], m["rl"], steps]))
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


def table_textnav(runs: Sequence[Run], ci: Intervals | None = None) -> Table:
    """Paper Table 4 layout (TextNav): SR and SPL per method with the Judgment column.

    SR and SPL cells are :class:`~procompnav.core.stats.Interval` (``ci``).
    """
    ci = ci or Intervals()
    cols = [
        Column("", "Judgment", "judgment", "text"),
        Column("", "SR", "sr", "pct", "up", n_key="n"),
        Column("", "SPL", "spl", "pct", "up", n_key="n"),
    ]
    rows = []
    for run in runs:
        recs = [r for r in run.records if is_textnav(r)]
        if recs:
            m = ci.of(recs)
            rows.append((run.label, [_traits(run.agent)["judge"], m["sr"], m["spl"]]))
    return Table("Table 4: TextNav", "Method", cols, rows)
