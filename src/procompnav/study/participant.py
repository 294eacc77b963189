"""A participant's run directory: opened (created or resumed), its records annotated, its summary.

``OUT/<participant>/`` is a run directory of ``procompnav eval`` (``episodes.jsonl``, ``run.json``,
``config.yaml``, ``summary.json``) plus ``study.json`` (protocol, episode list and this
participant's order, consent), ``answers.jsonl`` (the journal, :mod:`procompnav.study.journal`),
``targets/`` and ``collages/``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from procompnav.agents.record import jsonable
from procompnav.cfg import override
from procompnav.errors import EvaluationError
from procompnav.eval.metrics import aggregate
from procompnav.eval.records import RecordStore
from procompnav.eval.rundir import (
    SUMMARY_FILE,
    check_run_dir,
    identity_diff,
    read_run_meta,
    run_identity,
    versions,
    write_atomic,
)
from procompnav.study.journal import AnswerJournal
from procompnav.study.protocol import StudyProtocol, episode_order
from procompnav.study.user import DONT_KNOW

__all__ = [
    "STUDY_FILE",
    "STUDY_USER",
    "TERMINATIONS",
    "Participant",
    "annotate",
    "open_participant",
    "result_view",
    "utc_now",
    "write_summary",
]

STUDY_FILE = "study.json"
#: ``run.json``'s ``user`` of a study's run directory (eval writes the user kind there).
STUDY_USER = "study"

#: How the result screen explains an episode's ``termination``.
TERMINATIONS = {
    "target_found": "the answers singled one out",
    "forced_choice": "it had to choose without being sure",
    "max_steps": "it ran out of steps",
    "stopped_no_candidates": "it found no candidate",
    "user_error": "an answer was missing",
    "error": "the robot failed (recorded as an error)",
}


def utc_now() -> str:
    """The current UTC time as ``2026-12-24T10:53:43Z``."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


@dataclass
class Participant:
    """An open participant: their run directory, records (locked for writing), journal and order.

    Attributes:
        cfg: the study's config with this participant's collage folder.
        resumed: the directory existed (the participant came back).
    """

    pid: str
    run_dir: Path
    order: list[str]
    meta: dict[str, Any]
    store: RecordStore
    journal: AnswerJournal
    resumed: bool
    cfg: Any

    def done(self) -> set[str]:
        """Ids of the episodes recorded."""
        return {str(r["episode_id"]) for r in self.store}

    def save_meta(self) -> None:
        """Rewrite ``study.json`` (atomically)."""
        write_atomic(self.run_dir / STUDY_FILE, json.dumps(self.meta, indent=2, sort_keys=True))


def open_participant(
    pid: str,
    run_dir: Path,
    cfg: Any,
    dataset: str,
    seed: int,
    protocol: StudyProtocol,
    episode_ids: Sequence[str],
) -> Participant:
    """Create or resume ``pid``'s run directory and take its records' lock.

    Raises:
        EvaluationError: another server writes there, or the participant started the study with
            another configuration, protocol or episode list (the message names what differs).
    """
    agent = str(cfg.agent.name)
    own = override(cfg, {"agent.collage_dir": str((run_dir / "collages").resolve())})
    # the collage folder lies inside the participant's directory: not part of the identity
    identity = run_identity(
        override(cfg, {"agent.collage_dir": "RUN_DIR/collages"}), dataset, agent, seed, STUDY_USER, None
    )
    store = RecordStore(run_dir, fsync=cfg.eval.fsync)
    store.open()  # its lock first: a second server on this directory fails here
    try:
        meta_path = run_dir / STUDY_FILE
        resumed = meta_path.exists()
        diffs = identity_diff(read_run_meta(run_dir).get("identity", {}), identity) if resumed else []
        if diffs:
            raise EvaluationError(
                f"participant {pid} started this study with another configuration ({'; '.join(diffs[:3])}); "
                "use the same --agent, --seed, --preset and --set, another --out, or another participant id"
            )
        check_run_dir(run_dir, identity, own, f"human {pid}", force=False)
        if resumed:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
            _check_same_study(meta, pid, meta_path, protocol, episode_ids)
        else:
            meta = {
                "participant": pid,
                "protocol": protocol.as_dict(),
                "dataset": dataset,
                "episodes": list(episode_ids),
                "order": episode_order(list(episode_ids), protocol, pid),
                "created": utc_now(),
                "consent": None,
            }
            write_atomic(meta_path, json.dumps(meta, indent=2, sort_keys=True))
    except BaseException:
        store.close()
        raise
    return Participant(pid, run_dir, list(meta["order"]), meta, store, AnswerJournal(run_dir), resumed, own)


def _check_same_study(
    meta: dict[str, Any], pid: str, path: Path, protocol: StudyProtocol, episode_ids: Sequence[str]
) -> None:
    now = protocol.as_dict()
    before = meta.get("protocol", {})
    for key in sorted(set(now) | set(before)):
        if before.get(key) != now.get(key):
            raise EvaluationError(
                f"participant {pid} started this study with another protocol ({key}: "
                f"{before.get(key)!r}, now {now.get(key)!r}; see {path}); "
                "use the same --protocol, another --out, or another participant id"
            )
    if list(meta.get("episodes", [])) != list(episode_ids):
        raise EvaluationError(
            f"participant {pid} started this study on other episodes (see {path}); use the same "
            "--dataset and protocol episodes, another --out, or another participant id"
        )


def write_summary(p: Participant, dataset: str, seed: int) -> None:
    """``summary.json`` of the participant's recorded episodes (eval's metrics, with participant)."""
    order = set(p.order)
    records = [r for r in p.store if str(r["episode_id"]) in order]
    data = {
        **aggregate(records),
        "participant": p.pid,
        "dataset": dataset,
        "agent": str(p.cfg.agent.name),
        "label": f"human {p.pid}",
        "seed": int(seed),
        "user": STUDY_USER,
        "episodes_in_order": len(p.order),
        "answers": sum(len(r.get("dialogue") or ()) for r in records),
        "config": p.cfg.to_dict(),
        "versions": versions(),
    }
    write_atomic(p.run_dir / SUMMARY_FILE, json.dumps(jsonable(data), indent=2, sort_keys=True))


def annotate(
    record: dict[str, Any],
    answers: Sequence[dict[str, Any]],
    pid: str,
    position: int,
    replayed: int,
    replay_stopped_at: int | None,
) -> None:
    """Put the participant, the response times and the replay facts into an episode's record.

    The i-th dialogue entry is the i-th question the user was asked (the agent's dialogue records
    every call), so each gets the times of ``answers[i]``, the journal entry that answered it.

    Raises:
        EvaluationError: the counts differ (the record would pair answers with the wrong questions).
    """
    dialogue = record.get("dialogue") or []
    if len(dialogue) != len(answers):
        raise EvaluationError(
            f"episode {record['episode_id']}: {len(dialogue)} dialogue entries but {len(answers)} "
            "answers; the record would mix up answers, so it is not written"
        )
    for entry, answer in zip(dialogue, answers, strict=True):
        entry["participant"] = pid
        entry["question_shown"] = answer.get("question")  # the sentence the participant read
        for key in ("response_s", "open_s", "served", "robot_s", "answered_at"):
            entry[key] = answer.get(key)
        entry["dont_know"] = answer.get("answer") == DONT_KNOW
    record.setdefault("extra", {})["study"] = {
        "participant": pid,
        "position": position,
        "replayed_answers": replayed,
        "replay_stopped_at": replay_stopped_at,
    }


def result_view(record: dict[str, Any]) -> dict[str, Any]:
    """What the result screen says about a recorded episode."""
    dialogue = record.get("dialogue") or []
    termination = str(record.get("termination") or "")
    distance = record.get("distance_to_goal")
    return {
        "success": bool(record.get("success")),
        "distractor": bool(record.get("distractor_success")),
        "candidate": record.get("selected_candidate"),
        "termination": termination,
        "why": TERMINATIONS.get(termination, termination),
        "distance_m": None if distance is None else round(float(distance), 2),
        "questions": len(dialogue),
        "dont_know": sum(1 for e in dialogue if e.get("dont_know")),
        "error": bool(record.get("error")),
    }
