"""The participant as the agent's :class:`~procompnav.core.protocols.User`: answers come from the page.

:class:`BrowserUser` runs in the agent's thread. Each question first goes to the episode's replay
(the journal's answers of an interrupted play of the same episode, :mod:`procompnav.study.journal`);
a question the replay does not hold waits, without a timeout, for the participant's answer from the
browser. Nothing else ever answers: a page that is closed leaves the question waiting, and a
server that stops raises :class:`StudyInterrupted` in the agent, whose episode is then dropped
(never recorded) and played again next time from its start.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any, Protocol

from procompnav.core.types import Answer, Candidate, Question, checked_answer
from procompnav.users.human import short_question
from procompnav.users.tokens import count_tokens

__all__ = [
    "ANSWERS",
    "DONT_KNOW",
    "AnswerSource",
    "BrowserUser",
    "StudyInterrupted",
    "answer_from_entry",
    "question_text",
]

logger = logging.getLogger(__name__)

#: What a participant can answer to a yes/no question (the page's buttons and keys y / n / d).
DONT_KNOW = "dont_know"
ANSWERS = ("yes", "no", DONT_KNOW)


class StudyInterrupted(Exception):
    """The study stopped (server shutdown, the participant left) while the agent waited for an answer.

    Not a :class:`~procompnav.errors.ProCompNavError` on purpose: the agent's dialogue must not turn
    it into a failed answer and go on; the episode ends and is dropped.
    """


class AnswerSource(Protocol):
    """Where a :class:`BrowserUser` gets new answers (the study's shared state)."""

    def ask(self, question: Question, text: str, index: int) -> dict[str, Any]:
        """Show ``text`` and block until the participant answers; return the journal entry.

        Raises:
            StudyInterrupted: the study stopped first.
        """
        ...

    def show_candidates(self, candidates: Sequence[Candidate]) -> None:
        """Show the candidates the agent compares (their collages)."""
        ...


def question_text(question: Question) -> str:
    """The question as the participant reads it (a yes/no one in the terminal demo's short sentence)."""
    if question.kind == "yes_no" and question.attribute:
        return short_question(question.category, question.attribute)
    return " ".join(question.text.split())


def answer_from_entry(kind: str, entry: dict[str, Any]) -> Answer:
    """The agent's :class:`Answer` for a journal entry; "don't know" is never a yes or a no.

    A "don't know" is an ``unanswerable`` answer with an ``error``: it carries no information,
    counts in neither NQ nor RL, and RCJ sets the attribute aside and asks another one.

    Example:
        >>> answer_from_entry("yes_no", {"answer": "yes"}).value
        True
        >>> answer_from_entry("yes_no", {"answer": "dont_know"}).unanswerable
        True
    """
    reply = str(entry["answer"])
    if kind == "yes_no":
        if reply == DONT_KNOW:
            return Answer(text="don't know", error="the participant answered don't know", unanswerable=True)
        if reply in ("yes", "no"):
            return Answer(text=reply, value=reply == "yes", tokens=count_tokens(reply))
        return checked_answer(kind, Answer(text=reply))  # never happens from the page: an error, not a yes
    if reply == DONT_KNOW:
        return Answer(text="don't know", error="the participant answered don't know", unanswerable=True)
    return Answer(text=reply, tokens=count_tokens(reply))


class BrowserUser:
    """One episode's participant, answering through the page (or from the replay of an earlier play).

    Args:
        source: where new answers come from (the study's shared state).
        replay: journal entries of an interrupted play of this episode, by question index.

    Attributes:
        entries: the journal entry of every question asked so far, in order (the i-th answers the
            i-th entry of the episode's dialogue).
        replayed: how many questions the replay answered.
        replay_stopped_at: the index where the agent asked something the replay did not hold
            (``None``: it held every question it was asked for).
    """

    def __init__(self, source: AnswerSource, replay: Sequence[dict[str, Any]] = ()) -> None:
        self.source = source
        self._replay = list(replay)
        self.entries: list[dict[str, Any]] = []
        self.replayed = 0
        self.replay_stopped_at: int | None = None

    def show_candidates(self, candidates: Sequence[Candidate]) -> None:
        """Forward the agent's candidates to the page."""
        self.source.show_candidates(candidates)

    def answer(self, question: Question) -> Answer:
        """The participant's answer to ``question``: replayed, else asked on the page (blocks)."""
        index = len(self.entries)
        text = question_text(question)
        entry = self._replayed(question, text, index)
        if entry is None:
            entry = self.source.ask(question, text, index)
        self.entries.append(entry)
        return answer_from_entry(question.kind, entry)

    def _replayed(self, question: Question, text: str, index: int) -> dict[str, Any] | None:
        if index >= len(self._replay):
            return None
        entry = self._replay[index]
        same = (
            entry.get("kind") == question.kind
            and entry.get("question") == text
            and entry.get("attribute") == question.attribute
        )
        if not same:  # the play went another way: the participant answers from here on
            logger.warning(
                "replay of %s stopped at question %d: asked %r, the journal holds %r",
                entry.get("episode_id"),
                index,
                text,
                entry.get("question"),
            )
            self.replay_stopped_at = index
            self._replay = self._replay[:index]
            return None
        self.replayed += 1
        return entry
