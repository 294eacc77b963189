"""The per-episode record: one JSON line of ``episodes.jsonl`` (metrics, dialogue, RCJ rounds).

Record layout 2 (:data:`RECORD_VERSION`): the dialogue is the one record of questions and answers.
An RCJ round that asked a question holds ``dialogue_index`` (the position of its entry in
``dialogue``) instead of a copy of the question and answer, and an RCJ run's facts that are
answers of the dialogue are ``fact_entries`` (dialogue positions) instead of ``facts``. Layout 1
(records without ``record_version``) repeated them: each round carried ``question``, ``answer``,
``answer_value``, ``answer_error`` and ``answer_tokens``, each run its ``facts``.
:func:`upgrade_record` turns a layout-1 record into layout 2 (the record readers apply it), and
:func:`round_answer` reads a round's question and answer back from the dialogue.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from procompnav.core.types import answer_problem

__all__ = [
    "RECORD_VERSION",
    "ROUND_ANSWER_FIELDS",
    "TARGET_STAGES",
    "EpisodeRecord",
    "jsonable",
    "link_to_dialogue",
    "round_answer",
    "upgrade_record",
]

#: The layout of the records this version writes (see the module docstring); layout 1 had none.
RECORD_VERSION = 2

#: Where the target was at the first trigger (``extra.pool_quality.target_stage``), from the
#: farthest along to the least: on a candidate of the comparison pool; on a candidate the category
#: check rejected; on a candidate still waiting for evidence; in view by then (covering the
#: detector's minimum share of a frame) but no candidate's majority instance; not in view yet.
TARGET_STAGES = ("in_pool", "rejected", "pending", "seen_not_detected", "not_seen")

#: A layout-1 round's copy of its question and answer: round field -> dialogue entry field.
ROUND_ANSWER_FIELDS = {
    "question": "question",
    "answer": "answer",
    "answer_value": "value",
    "answer_error": "error",
    "answer_tokens": "tokens",
}


def jsonable(value: Any) -> Any:
    """Turn ``value`` into plain strict-JSON data (the package's one JSON serialiser).

    NaN/inf -> ``None``, tuples and sets -> lists, numpy -> Python, dataclasses -> dicts, keys ->
    strings, anything else (a path) -> its ``str``. Records, the run summary and the demo's record
    are written through it.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in value]
    return str(value)


@dataclass
class EpisodeRecord:
    """Everything one episode produced (contract ``episode.py``; docs/architecture.md "Evaluation and records").

    Attributes:
        nq: questions the user answered validly (a user error is not counted).
        rl: response length: tokens of the valid answers (paper Sec. 5.1), counted by the user's
            tokenizer (``procompnav.users.tokens`` for oracle/human, the server's usage for VLM).
        dialogue: one dict per question: step, question, answer, tokens, kind, error, attribute,
            value, unanswerable -- the one record of the questions and answers.
        rounds: the RCJ rounds (``core.types.Round`` as dicts) with the agent's ``run``/``step``;
            a round that asked a question holds ``dialogue_index`` instead of its answer fields.
        termination: "target_found" | "forced_choice" | "max_steps" | "stopped_no_candidates" |
            "matched" | "best_scored" | "first_detection" | "rejected_all" | "error".
        timings: seconds by component (render, mapping, perception, captioning, embedding, nli, llm,
            user, rcj, total); components may nest (rcj includes its nli/llm/user time).
        trajectory: agent poses (x, y, yaw) of every observation, metres and radians.
        candidates: one dict per pool candidate: id, position, description, first_seen_step,
            views, instance_id (majority ground-truth id of its views, 0 if unknown), is_target;
            with ``pool.verification`` also its verdict (status, reason, step).
        extra: ``pool_quality`` (ground truth of the pool at the first comparison trigger, see
            ``agents.episode.pool_quality``), ``notes``, ``pool_stats`` and other per-agent facts.
        record_version: the record layout (:data:`RECORD_VERSION`; see the module docstring).
    """

    episode_id: str
    scene_id: str
    agent: str
    split: str = ""
    object_category: str = ""
    success: bool = False
    spl: float = 0.0
    distance_to_goal: float = float("nan")
    distractor_success: bool = False
    steps: int = 0
    nq: int = 0
    rl: int = 0
    dialogue: list[dict[str, Any]] = field(default_factory=list)
    pool_size: int = 0
    rounds: list[dict[str, Any]] = field(default_factory=list)
    termination: str = ""
    error: str | None = None
    timings: dict[str, float] = field(default_factory=dict)
    trajectory: list[tuple[float, float, float]] = field(default_factory=list)
    candidates: list[dict[str, Any]] = field(default_factory=list)
    selected_candidate: int | None = None
    target_id: int | None = None
    seed: int = 0
    extra: dict[str, Any] = field(default_factory=dict)
    record_version: int = RECORD_VERSION

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict with the contract's keys (NaN -> null, tuples -> lists)."""
        return {f.name: jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EpisodeRecord:
        """Inverse of :meth:`to_dict`; unknown keys go to ``extra`` (older/newer record versions).

        A layout-1 record is read as layout 2 (:func:`upgrade_record`).
        """
        data = upgrade_record(data)
        names = {f.name for f in dataclasses.fields(cls)}
        kwargs = {k: v for k, v in data.items() if k in names}
        extra = dict(kwargs.get("extra") or {})
        extra.update({k: v for k, v in data.items() if k not in names})
        kwargs["extra"] = extra
        if kwargs.get("distance_to_goal") is None:
            kwargs["distance_to_goal"] = float("nan")
        if kwargs.get("spl") is None:
            kwargs["spl"] = 0.0
        kwargs["trajectory"] = [tuple(p) for p in kwargs.get("trajectory") or []]
        for key in ("dialogue", "rounds", "candidates"):
            kwargs[key] = list(kwargs.get(key) or [])
        kwargs["timings"] = dict(kwargs.get("timings") or {})
        return cls(**kwargs)


def _answer_view(entry: dict[str, Any]) -> dict[str, Any]:
    """A dialogue entry as a round recorded it: value and tokens only of a valid answer."""
    problem = answer_problem(str(entry.get("kind", "")), entry.get("value"), entry.get("error"))
    return {
        "question": entry.get("question"),
        "answer": entry.get("answer"),
        "answer_value": entry.get("value") if problem is None else None,
        "answer_error": problem,
        "answer_tokens": int(entry.get("tokens") or 0) if problem is None else 0,
    }


def _link_round(
    rnd: dict[str, Any], dialogue: list[dict[str, Any]], start: int
) -> tuple[dict[str, Any], int]:
    """``rnd`` with its answer copy replaced by ``dialogue_index``; the next dialogue position.

    A round that asked nothing loses its empty answer fields; a round whose copy does not match
    the next entry with its question keeps the copy (the reader shows what the record says).
    """
    if not any(k in rnd for k in ROUND_ANSWER_FIELDS):
        return rnd, start
    if rnd.get("question") is None:
        if all(rnd.get(k) in (None, 0) for k in ROUND_ANSWER_FIELDS):
            return {k: v for k, v in rnd.items() if k not in ROUND_ANSWER_FIELDS}, start
        return rnd, start
    for i in range(start, len(dialogue)):
        if dialogue[i].get("question") == rnd["question"]:
            view = _answer_view(dialogue[i])
            if all(rnd.get(k, 0 if k == "answer_tokens" else None) == view[k] for k in ROUND_ANSWER_FIELDS):
                linked = {k: v for k, v in rnd.items() if k not in ROUND_ANSWER_FIELDS}
                linked["dialogue_index"] = i
                return linked, i + 1
            break
    return rnd, start


def _link_facts(run: dict[str, Any], dialogue: list[dict[str, Any]]) -> dict[str, Any]:
    """An RCJ run's ``facts`` as ``fact_entries`` when each is the next valid yes/no answer."""
    facts = run.get("facts")
    if not isinstance(facts, list):
        return run
    answers = [
        i
        for i, e in enumerate(dialogue)
        if e.get("kind") == "yes_no" and answer_problem("yes_no", e.get("value"), e.get("error")) is None
    ]
    if len(facts) > len(answers):
        return run
    for fact, i in zip(facts, answers, strict=False):
        entry = dialogue[i]
        if not isinstance(fact, dict) or (fact.get("attribute"), fact.get("answer")) != (
            entry.get("attribute"),
            entry.get("value"),
        ):
            return run  # e.g. TextNav's goal attributes: facts no one was asked about
    linked = {k: v for k, v in run.items() if k != "facts"}
    linked["fact_entries"] = answers[: len(facts)]
    return linked


def link_to_dialogue(
    dialogue: list[dict[str, Any]], rounds: list[dict[str, Any]], notes: dict[str, Any]
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Rounds and notes of layout 2: answers they repeat become positions in ``dialogue``.

    Rounds are matched to dialogue entries in order, by their question; RCJ runs' facts
    (``notes["rcj_runs"]``) to the valid yes/no answers, in order. Nothing that does not match
    is dropped.
    """
    out: list[dict[str, Any]] = []
    pos = 0
    for rnd in rounds:
        linked, pos = _link_round(rnd, dialogue, pos) if isinstance(rnd, dict) else (rnd, pos)
        out.append(linked)
    runs = notes.get("rcj_runs") if isinstance(notes, dict) else None
    if isinstance(runs, list):
        notes = {**notes, "rcj_runs": [_link_facts(r, dialogue) if isinstance(r, dict) else r for r in runs]}
    return out, notes


def upgrade_record(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` in the current layout (:data:`RECORD_VERSION`); a current record comes back as is.

    Raises:
        ValueError: the record is of a newer layout than this version reads.
    """
    version = data.get("record_version", 1)
    if version == RECORD_VERSION:
        return data
    if not isinstance(version, int) or isinstance(version, bool) or not 1 <= version <= RECORD_VERSION:
        raise ValueError(
            f"episode record {data.get('episode_id')!r} has record_version {version!r}; this version of "
            f"procompnav reads layouts 1 to {RECORD_VERSION}: a newer procompnav wrote it, upgrade to read it"
        )
    dialogue = list(data.get("dialogue") or [])
    extra = dict(data.get("extra") or {})
    rounds, notes = link_to_dialogue(dialogue, list(data.get("rounds") or []), dict(extra.get("notes") or {}))
    if "notes" in extra:
        extra["notes"] = notes
    out = {**data, "rounds": rounds, "record_version": RECORD_VERSION}
    if "extra" in data:
        out["extra"] = extra
    return out


def round_answer(record: dict[str, Any], rnd: dict[str, Any]) -> dict[str, Any] | None:
    """The question and answer of ``rnd`` (keys of :data:`ROUND_ANSWER_FIELDS`), ``None`` if it asked none.

    Reads the round's dialogue entry (layout 2), or the copy a round kept (layout 1, or a copy
    that matched no entry).
    """
    index = rnd.get("dialogue_index")
    dialogue = record.get("dialogue") or []
    if isinstance(index, int) and 0 <= index < len(dialogue):
        return _answer_view(dialogue[index])
    if rnd.get("question") is not None:
        return {k: rnd.get(k, 0 if k == "answer_tokens" else None) for k in ROUND_ANSWER_FIELDS}
    return None
