"""The answer journal: every answer a participant gives, on disk before the robot hears it.

``RUN_DIR/answers.jsonl`` holds one JSON line per answer, flushed and fsynced before the agent
receives it. An episode is recorded in ``episodes.jsonl`` only when it ends; if the server stops
first (a crash, Ctrl-C, a participant who leaves), the episode is played again from its start with
the same seed and the journal's answers replayed for the questions it asks again (the agent is
deterministic for a seed and the answers), so nobody answers twice and nothing is lost.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

from procompnav.errors import EvaluationError

__all__ = ["JOURNAL_FILE", "AnswerJournal"]

logger = logging.getLogger(__name__)

JOURNAL_FILE = "answers.jsonl"


class AnswerJournal:
    """Append-only log of one participant's answers (``RUN_DIR/answers.jsonl``).

    Each entry has ``participant``, ``episode_id``, ``seed`` (the episode seed), ``index`` (the
    question's position in the episode's dialogue), ``kind``, ``question``, ``attribute``,
    ``answer`` (``"yes"``, ``"no"``, ``"dont_know"``, or the text of an open answer) and the times
    (``response_s``, ``open_s``, ``served``, ``robot_s``; see docs/study.md).
    """

    def __init__(self, run_dir: str | Path) -> None:
        self.path = Path(run_dir) / JOURNAL_FILE

    def append(self, entry: dict[str, Any]) -> None:
        """Write ``entry`` as one line, flushed and fsynced (it is on disk when this returns)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(entry, sort_keys=True, allow_nan=False) + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def entries(self) -> list[dict[str, Any]]:
        """Every entry in file order; a truncated last line (a crash mid-write) is dropped.

        Raises:
            EvaluationError: a line other than the last is not a JSON object.
        """
        if not self.path.exists():
            return []
        lines = self.path.read_text(encoding="utf-8").split("\n")
        out: list[dict[str, Any]] = []
        for i, line in enumerate(lines):
            if not line.strip():
                continue
            try:
                entry = json.loads(line)
                if not isinstance(entry, dict) or "episode_id" not in entry or "index" not in entry:
                    raise ValueError("not an answer entry")
            except ValueError as exc:
                if i >= len(lines) - 2 and not "".join(lines[i + 1 :]).strip():
                    logger.warning(
                        "%s: dropping a truncated last line (the server stopped mid-write)", self.path
                    )
                    break
                raise EvaluationError(
                    f"{self.path}: line {i + 1} is not an answer entry ({exc}); restore the file"
                ) from None
            out.append(entry)
        return out

    def replay(self, episode_id: str, seed: int) -> list[dict[str, Any]]:
        """The answers of an unfinished play of ``episode_id`` (with ``seed``), by question index.

        An entry at index ``i`` replaces an earlier one at ``i`` and drops those after it: it was
        given when the replay stopped matching (the agent asked something else at ``i``).
        """
        answers: list[dict[str, Any]] = []
        for entry in self.entries():
            if str(entry["episode_id"]) != str(episode_id) or int(entry.get("seed", -1)) != int(seed):
                continue
            index = int(entry["index"])
            if index > len(answers):  # a gap cannot be written; keep what is consistent
                logger.warning(
                    "%s: answer %d of %s has no answer before it; ignored", self.path, index, episode_id
                )
                continue
            del answers[index:]
            answers.append(entry)
        return answers
