"""A study's answers against a simulated user's on the same episodes (``procompnav study compare``).

Both runs must play the same episodes with the same seed (``procompnav eval`` with the study's
``--dataset``, ``--agent``, ``--seed``, ``--preset`` and ``--set``): then the agent explores alike
and asks the same first question, and the runs part only where their answers differ. Answer
agreement is counted over the yes/no questions that both asked in an episode (the same attribute,
first time asked), a "don't know" excluded; SR and NQ are over the episodes in both runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from procompnav.core.types import answer_problem
from procompnav.errors import EvaluationError
from procompnav.eval.metrics import aggregate
from procompnav.eval.records import read_records
from procompnav.eval.rundir import read_run_meta

__all__ = ["Comparison", "compare", "compare_dirs", "comparison_table"]


@dataclass(frozen=True)
class Comparison:
    """One study run against one simulated run, over the episodes both played.

    Attributes:
        study / simulated: the runs' labels.
        episodes: episodes in both (same id and episode seed).
        questions: yes/no questions both asked (same attribute) with a valid answer from each.
        agree: of those, how many got the same answer.
        dont_know: the study's "don't know" answers in these episodes.
        sr_study / sr_simulated, nq_study / nq_simulated: on those episodes (NQ as ``aggregate``).
    """

    study: str
    simulated: str
    episodes: int
    questions: int
    agree: int
    dont_know: int
    sr_study: float
    sr_simulated: float
    nq_study: float
    nq_simulated: float

    @property
    def agreement(self) -> float:
        """``agree / questions`` (NaN when no question was asked in both)."""
        return self.agree / self.questions if self.questions else float("nan")


def _answers(record: dict[str, Any]) -> dict[str, bool]:
    """Each yes/no attribute's first valid answer in ``record``'s dialogue."""
    out: dict[str, bool] = {}
    for entry in record.get("dialogue") or ():
        if entry.get("kind") != "yes_no" or not entry.get("attribute"):
            continue
        if answer_problem("yes_no", entry.get("value"), entry.get("error")) is not None:
            continue
        out.setdefault(str(entry["attribute"]).strip().lower(), bool(entry["value"]))
    return out


def _key(record: dict[str, Any]) -> tuple[str, int]:
    return (str(record["episode_id"]), int(record.get("seed", 0)))


def compare(
    study: Sequence[dict[str, Any]], simulated: Sequence[dict[str, Any]], labels: tuple[str, str]
) -> Comparison:
    """Compare two runs' records on the episodes both played (see the module docstring)."""
    sim = {_key(r): r for r in simulated}
    pairs = [(r, sim[_key(r)]) for r in study if _key(r) in sim]
    questions = agree = dont_know = 0
    for mine, theirs in pairs:
        a, b = _answers(mine), _answers(theirs)
        shared = set(a) & set(b)
        questions += len(shared)
        agree += sum(1 for k in shared if a[k] == b[k])
        dont_know += sum(1 for e in mine.get("dialogue") or () if e.get("dont_know"))
    ms, mo = aggregate([p[0] for p in pairs]), aggregate([p[1] for p in pairs])
    return Comparison(
        study=labels[0],
        simulated=labels[1],
        episodes=len(pairs),
        questions=questions,
        agree=agree,
        dont_know=dont_know,
        sr_study=ms["sr"],
        sr_simulated=mo["sr"],
        nq_study=ms["nq"],
        nq_simulated=mo["nq"],
    )


def _label(path: Path) -> str:
    return str(read_run_meta(path).get("label") or path.name)


def compare_dirs(study_dirs: Sequence[str | Path], simulated_dirs: Sequence[str | Path]) -> list[Comparison]:
    """Every study run dir against every simulated one; with several study dirs, also all of them pooled.

    Raises:
        EvaluationError: a directory holds no records, or no episode is in both runs of a pair.
    """
    studies = [(Path(d), read_records(d)) for d in study_dirs]
    rows = []
    for sim_dir in map(Path, simulated_dirs):
        sim_records = read_records(sim_dir)
        pooled: list[Comparison] = []
        for path, records in studies:
            row = compare(records, sim_records, (_label(path), _label(sim_dir)))
            if row.episodes == 0:
                raise EvaluationError(
                    f"{path} and {sim_dir} share no episode (same episode id and seed): run "
                    "`procompnav eval` with the study's --dataset, --agent, --seed, --preset and --set"
                )
            pooled.append(row)
        rows += pooled
        if len(pooled) > 1:  # every participant's episodes, each paired with the simulated one
            everyone = [r for _, records in studies for r in records]
            rows.append(compare(everyone, sim_records, (f"all {len(pooled)} participants", _label(sim_dir))))
    return rows


def _pct(x: float) -> str:
    return "–" if x != x else f"{100 * x:.1f}"


def _num(x: float) -> str:
    return "–" if x != x else f"{x:.2f}"


def comparison_table(rows: Sequence[Comparison]) -> str:
    """The comparisons as a Markdown table (rates in %)."""
    lines = [
        "| Study | Simulated user | Episodes | Shared questions | Agreement % | Don't know "
        "| SR study | SR simulated | NQ study | NQ simulated |",
        "|:---|:---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.study} | {r.simulated} | {r.episodes} | {r.questions} | {_pct(r.agreement)} | "
            f"{r.dont_know} | {_pct(r.sr_study)} | {_pct(r.sr_simulated)} | {_num(r.nq_study)} | "
            f"{_num(r.nq_simulated)} |"
        )
    return "\n".join(lines)
