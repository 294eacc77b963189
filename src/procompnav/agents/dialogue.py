"""The agent's side of the conversation: every question and answer, counted for NQ and RL."""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any

from procompnav.agents.timing import Timer
from procompnav.core.types import Answer, Candidate, Question, checked_answer
from procompnav.errors import ProCompNavError

__all__ = ["Dialogue", "ProgressFn"]

log = logging.getLogger(__name__)

ProgressFn = Callable[[str, dict[str, Any]], None]


class Dialogue:
    """Wraps a :class:`~procompnav.core.protocols.User`; implements the same ``answer`` method.

    Each call is recorded as ``{step, kind, question, attribute, answer, value, tokens, error,
    unanswerable}``.
    NQ counts valid answers only (:func:`~procompnav.core.types.answer_problem`: no error, and a
    yes/no answer needs a parsed value); RL sums their tokens
    (paper Sec. 5.1). A user that fails (an :class:`Answer` with ``error``, or a raised
    :class:`~procompnav.errors.ProCompNavError`) is recorded with its message and never counted,
    and its answer is never turned into a default "yes" (docs/architecture.md "Errors"; unlike authors' code §1.20).

    Args:
        user: the user back-end.
        timer: where the time spent waiting for the user is added (key ``"user"``).
        step: returns the current episode step, for the record.
        progress: optional ``callback(event, payload)``; events "question", "answer".
    """

    def __init__(
        self,
        user: Any,
        timer: Timer,
        step: Callable[[], int],
        progress: ProgressFn | None = None,
    ) -> None:
        self.user = user
        self.timer = timer
        self._step = step
        self.progress = progress
        self.entries: list[dict[str, Any]] = []
        self.nq = 0
        self.rl = 0

    @property
    def step_source(self) -> Callable[[], int]:
        """The callable that gives the episode's current step (read when an entry is written)."""
        return self._step

    def _emit(self, event: str, payload: dict[str, Any]) -> None:
        if self.progress is not None:
            self.progress(event, payload)

    def show_candidates(self, candidates: Sequence[Candidate]) -> None:
        """Forward the candidates to a user that can look at them (the human demo)."""
        show = getattr(self.user, "show_candidates", None)
        if callable(show):
            show(candidates)

    def answer(self, question: Question) -> Answer:
        """Ask the user, record the exchange, and return the (possibly failed) answer."""
        step = self._step()
        self._emit("question", {"step": step, "kind": question.kind, "question": question.text})
        with self.timer("user"):
            try:
                answer = self.user.answer(question)
            except ProCompNavError as exc:  # a back-end that gave up after its retries
                log.warning("user failed on %r: %s", question.text, exc)
                answer = Answer(text=getattr(exc, "raw", ""), error=f"{type(exc).__name__}: {exc}")
        answer = checked_answer(question.kind, answer)  # the one validity rule (core.types)
        valid = answer.error is None
        if valid:
            self.nq += 1
            self.rl += int(answer.tokens)
        entry = {
            "step": step,
            "kind": question.kind,
            "question": question.text,
            "attribute": question.attribute,
            "answer": answer.text,
            "value": answer.value,
            "tokens": int(answer.tokens) if valid else 0,
            "error": answer.error,
            # True: the user cannot judge this attribute (the agent asks another); False with an
            # error: the user itself failed (timeout, garbage after its retries)
            "unanswerable": bool(answer.error is not None and answer.unanswerable),
        }
        self.entries.append(entry)
        self._emit("answer", dict(entry))
        return answer
