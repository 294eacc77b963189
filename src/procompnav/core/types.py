"""Value types of the method: candidates, facts, questions, answers and RCJ rounds (paper Sec. 4)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = [
    "NOT_YES_NO",
    "Answer",
    "BeliefTrace",
    "Candidate",
    "Fact",
    "Question",
    "Round",
    "answer_problem",
    "checked_answer",
]


@dataclass(frozen=True, eq=False)
class Candidate:
    """One candidate instance c_i = (I_i, d_i) of the pool (paper Sec. 4.2).

    Attributes:
        id: stable candidate id within an episode (ascending ids decide ties, as the authors' code).
        description: the multi-view description d_i.
        text_embedding: embedding of ``description``, shape (D_t,); need not be normalised.
        image_embedding: embedding of the candidate's image(s), shape (D_i,); need not be normalised.
        position: world position of the candidate (x, y, z) in metres, or ``None``.
        collage_path: where the multi-view collage I_i was written, if it was.
    """

    id: int
    description: str
    text_embedding: np.ndarray | None = None
    image_embedding: np.ndarray | None = None
    position: tuple[float, float, float] | None = None
    collage_path: str | None = None


@dataclass(frozen=True)
class Fact:
    """An attribute-value pair the user confirmed or denied for the target (a, yes/no)."""

    attribute: str
    answer: bool


@dataclass(frozen=True)
class Question:
    """A question to the user about the target instance.

    Attributes:
        text: the question as the user reads it.
        kind: ``"yes_no"`` for RCJ's binary questions, ``"open"`` for independent matching.
        category: the target category c the question is about.
        attribute: the discriminative attribute a* of a yes/no question.
    """

    text: str
    kind: Literal["yes_no", "open"]
    category: str
    attribute: str | None = None


@dataclass(frozen=True)
class Answer:
    """The user's answer.

    Attributes:
        text: what the user said, verbatim.
        value: ``True``/``False`` for a parsed yes/no answer, ``None`` for open answers.
        tokens: response length in tokens (for RL), counted by the user's documented tokenizer.
        error: set when the user back-end failed; such an answer carries no information and is
            recorded, never turned into a default "yes".
        unanswerable: with ``error``, the failure belongs to this question, not to the back-end
            (e.g. the attribute names nothing the user can judge): RCJ records it, sets the
            attribute aside and asks another one instead of stopping.
    """

    text: str
    value: bool | None = None
    tokens: int = 0
    error: str | None = None
    unanswerable: bool = False


#: Why a yes/no answer without a parsed value carries no information (see :func:`answer_problem`).
NOT_YES_NO = "reply is neither yes nor no"


def answer_problem(kind: str, value: bool | None, error: str | None) -> str | None:
    """Why an answer to a question of ``kind`` is not valid; ``None`` when it is (the one rule).

    An answer that carries an ``error`` is not valid; a ``"yes_no"`` answer is valid only with a
    parsed ``value``; an ``"open"`` answer needs no value. Only valid answers are facts, count
    towards NQ and add their tokens to RL (paper Sec. 5.1). Every user, the agents' dialogue, the
    RCJ strategies and the record readers (a dialogue entry's ``kind``/``value``/``error``) apply
    this rule, so it is written once.

    Example:
        >>> answer_problem("yes_no", True, None), answer_problem("open", None, None)
        (None, None)
        >>> answer_problem("yes_no", None, None)
        'reply is neither yes nor no'
    """
    if error is not None:
        return error
    if kind == "yes_no" and value is None:
        return NOT_YES_NO
    return None


def checked_answer(kind: str, answer: Answer) -> Answer:
    """``answer`` under :func:`answer_problem`: an invalid one carries its reason in ``error``.

    A valid answer, or one that already carries an ``error``, comes back as it is; a yes/no answer
    without a value gets ``error`` :data:`NOT_YES_NO` (never a default "yes", docs/architecture.md "Errors").
    """
    problem = answer_problem(kind, answer.value, answer.error)
    if problem is None or answer.error is not None:
        return answer
    return Answer(text=answer.text, tokens=answer.tokens, error=problem)


@dataclass(frozen=True)
class BeliefTrace:
    """Why the belief policy asked what it asked, for a Round (``rcj.policy = "belief"``).

    Beliefs map a candidate id (as text) or ``"out"`` (the target is not in the pool yet) to its
    probability.

    Attributes:
        before: the belief before the answer.
        after: the belief after it (equal to ``before`` when nothing was asked).
        gain: expected information gain of the question asked, in bits.
        runners_up: the next best questions as (attribute, expected gain), best first.
        epsilon: the user error rate used (its posterior mean when it is estimated).
        kind: ``"info_gain"``, ``"contrast"`` or ``"confirmation"``: why this question; ``"stop"``
            for a round that asked nothing.
        answer_probability: P(the answer given) under ``before``; ``None`` when nothing was asked.
    """

    before: dict[str, float]
    after: dict[str, float]
    gain: float
    runners_up: tuple[tuple[str, float], ...] = ()
    epsilon: float = 0.0
    kind: str = "info_gain"
    answer_probability: float | None = None


@dataclass(frozen=True)
class Round:
    """Everything one RCJ round decided, for the episode record (paper Sec. 4.3).

    Candidate sets hold candidate ids, in ascending order; ``scores`` maps candidate id to
    s(d, a) under the attribute asked; ``contrast`` is aligned with ``attributes``.
    """

    pool: tuple[int, ...]
    core: tuple[int, ...]
    remainder: tuple[int, ...]
    attributes: tuple[str, ...] = ()
    contrast: tuple[float, ...] = ()
    chosen_attribute: str | None = None
    scores: dict[int, float] = field(default_factory=dict)
    refined_core: tuple[int, ...] = ()
    refined_remainder: tuple[int, ...] = ()
    fallback_attribute: bool = False
    question: str | None = None
    answer: str | None = None
    answer_value: bool | None = None
    pruned_pool: tuple[int, ...] = ()
    note: str = ""
    # added by core (defaults keep the original signature):
    refinement_outcome: str = ""  # one of core.refinement.OUTCOME_* ("" when no attribute was chosen)
    attribute_source: str = (
        ""  # whose descriptions the attributes came from: "core", "pool", "goal", "distinctive"
    )
    answer_error: str | None = None  # Answer.error of a failed user answer; such an answer is no fact
    answer_tokens: int = 0  # Answer.tokens of a valid answer (counts towards RL)
    belief: BeliefTrace | None = None  # rcj.policy=belief only; the agent's record omits it when None
