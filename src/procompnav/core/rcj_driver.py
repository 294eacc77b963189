"""The one RCJ loop and what every RCJ strategy shares: the run state, the result, record helpers.

:func:`drive` owns the loop of Recursive Comparative Judgment (paper Sec. 4.3): it validates the
pool, keeps the book (facts, rounds, questions, tokens) and bounds the rounds by ``rcj.max_rounds``.
What happens inside a round is the strategy's: the paper's split-ask-prune (with the authors'
variants as options, :mod:`procompnav.core.rcj_paper`), the TextNav adaptation (App. D,
:mod:`procompnav.core.textnav`) and the belief policy (beyond the paper,
:mod:`procompnav.core.rcj_belief`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

from procompnav.core.similarity import similarity_matrix
from procompnav.core.types import Answer, Candidate, Fact, Round, answer_problem

__all__ = [
    "RCJResult",
    "RCJStatus",
    "RCJStrategy",
    "RunState",
    "candidate_similarity",
    "drive",
    "ids_of",
    "replace",
    "stack_embeddings",
    "with_answer",
]

RCJStatus = Literal["target_found", "forced_choice", "need_more_candidates", "user_error"]


@dataclass(frozen=True)
class RCJResult:
    """The outcome of one RCJ run.

    Attributes:
        status: ``"target_found"`` (|U| = 1, or the belief passed its threshold),
            ``"forced_choice"`` (a decision without certainty; see the strategy),
            ``"need_more_candidates"`` (resume pool construction, then call again) or
            ``"user_error"`` (the user back-end failed).
        selected: the chosen candidate id, or ``None`` for the last two statuses.
        forced: whether ``selected`` came from the forced choice rather than |U| = 1.
        pool: the active set U at the end (ids, ascending); ``()`` when no candidate is left.
        facts: every fact known at the end: those passed in plus the new ones, in order.
        rounds: one :class:`Round` per attempted question, in order.
        questions_asked: valid questions this episode (the ``questions_asked`` passed in + new).
        response_tokens: tokens of the valid answers of this run (for RL).
        prepruned_pool: the pool after pre-pruning with the input facts (``None``: not pre-pruned).
        reason: a short human-readable explanation of the status.
        belief: the belief policy's final belief, candidate id (as text) or ``"out"`` -> probability;
            ``None`` for the other strategies.
    """

    status: RCJStatus
    selected: int | None
    forced: bool
    pool: tuple[int, ...]
    facts: tuple[Fact, ...]
    rounds: tuple[Round, ...]
    questions_asked: int
    response_tokens: int
    prepruned_pool: tuple[int, ...] | None = None
    reason: str = ""
    belief: dict[str, float] | None = None


@dataclass
class RunState:
    """The mutable book of one run, shared by the driver and its strategy.

    Attributes:
        cands: the candidates, ascending by id; strategies address them by position.
        ids: their ids, in the same order.
        category: the target category c.
        facts: facts known so far (input facts first).
        asked: valid questions this episode so far.
        tokens: tokens of this run's valid answers.
        pool: the active set U as positions into ``cands``.
        prepruned: the pool after pre-pruning (``None``: not pre-pruned).
        rounds: the rounds recorded so far.
        unanswerable: attributes the user could not judge (set aside for the rest of the run).
        belief: the final belief to report (belief policy only).
    """

    cands: list[Candidate]
    ids: list[int]
    category: str
    facts: list[Fact]
    asked: int
    tokens: int = 0
    pool: list[int] = field(default_factory=list)
    prepruned: tuple[int, ...] | None = None
    rounds: list[Round] = field(default_factory=list)
    unanswerable: list[str] = field(default_factory=list)
    belief: dict[str, float] | None = None

    def result(
        self, status: RCJStatus, selected: int | None, pool: Sequence[int], reason: str, forced: bool = False
    ) -> RCJResult:
        """The run's result with ``pool`` given as positions into ``cands``."""
        return RCJResult(
            status=status,
            selected=selected,
            forced=forced,
            pool=ids_of(self.ids, pool),
            facts=tuple(self.facts),
            rounds=tuple(self.rounds),
            questions_asked=self.asked,
            response_tokens=self.tokens,
            prepruned_pool=self.prepruned,
            reason=reason,
            belief=self.belief,
        )


class RCJStrategy(Protocol):
    """What happens inside the RCJ loop; :func:`drive` calls the three steps in order."""

    def prepare(self, run: RunState) -> None:
        """Set up the run before the pool is checked (e.g. facts that hold from the start)."""
        ...

    def begin(self, run: RunState) -> RCJResult | None:
        """Start on a non-empty pool (e.g. pre-pruning); a result ends the run at once."""
        ...

    def round(self, run: RunState) -> RCJResult | None:
        """One round; a result ends the run, ``None`` continues with the next round."""
        ...

    def finish(self, run: RunState) -> RCJResult:
        """The decision when ``rcj.max_rounds`` rounds ran without one."""
        ...


def drive(
    strategy: RCJStrategy,
    candidates: Sequence[Candidate],
    category: str,
    max_rounds: int,
    facts: Sequence[Fact] = (),
    questions_asked: int = 0,
    on_round: Callable[[Round], None] | None = None,
) -> RCJResult:
    """Run RCJ rounds of ``strategy`` on ``candidates`` until a decision, at most ``max_rounds``.

    Args:
        strategy: the policy (paper, belief, TextNav) that plans, asks and decides each round.
        candidates: the pool C (any order; ascending ids decide ties).
        category: the target category c.
        max_rounds: the bound on rounds (``rcj.max_rounds``).
        facts: facts collected by earlier runs of the episode.
        questions_asked: valid questions already asked this episode (for the budget).
        on_round: called with each :class:`Round` the strategy recorded, after each of its steps
            (a paper or belief round records one, so a person watching sees a round, e.g. its
            belief, right after its answer); the same rounds, in the same order, are the
            result's ``rounds``.

    Raises:
        ValueError: duplicate candidate ids.
    """
    cands = sorted(candidates, key=lambda c: c.id)
    ids = [c.id for c in cands]
    if len(set(ids)) != len(ids):
        raise ValueError(f"candidate ids must be unique, got {ids}")
    run = RunState(cands=cands, ids=ids, category=category, facts=list(facts), asked=questions_asked)
    shown = 0

    def flush() -> None:
        nonlocal shown
        if on_round is not None:
            for rnd in run.rounds[shown:]:
                on_round(rnd)
        shown = len(run.rounds)

    strategy.prepare(run)
    if not cands:
        return run.result("need_more_candidates", None, [], "the pool is empty")
    run.pool = list(range(len(cands)))
    early = strategy.begin(run)
    flush()
    if early is not None:
        return early
    for _ in range(max_rounds):
        outcome = strategy.round(run)
        flush()
        if outcome is not None:
            return outcome
    final = strategy.finish(run)
    flush()
    return final


def stack_embeddings(cands: Sequence[Candidate], attr: str) -> np.ndarray | None:
    """The ``attr`` embeddings of ``cands`` stacked (N, D); ``None`` when no candidate has one.

    Raises:
        ValueError: some but not all candidates have one.
    """
    embs = [getattr(c, attr) for c in cands]
    if all(e is None for e in embs):
        return None
    missing = [c.id for c, e in zip(cands, embs, strict=True) if e is None]
    if missing:
        raise ValueError(f"candidates {missing} have no {attr}; every candidate needs one")
    return np.stack([np.asarray(e, dtype=np.float64).ravel() for e in embs])


def candidate_similarity(cands: Sequence[Candidate], mode: str = "text+image") -> np.ndarray:
    """S (N, N) of candidates from their embeddings, in the given order (see ``similarity_matrix``).

    Raises:
        ValueError: a candidate lacks an embedding that ``mode`` needs.
    """
    text = stack_embeddings(cands, "text_embedding") if mode != "image" else None
    img = stack_embeddings(cands, "image_embedding") if mode != "text" else None
    if mode != "image" and text is None:
        raise ValueError(f"rcj.similarity={mode!r} needs a text_embedding on every candidate; none has one")
    if mode != "text" and img is None:
        raise ValueError(f"rcj.similarity={mode!r} needs an image_embedding on every candidate; none has one")
    return similarity_matrix(text, img, mode)


def ids_of(ids: Sequence[int], positions: Sequence[int]) -> tuple[int, ...]:
    """The ids at ``positions``, ascending."""
    return tuple(sorted(ids[p] for p in positions))


def replace(rnd: Round, **changes: Any) -> Round:
    """A copy of ``rnd`` with ``changes``."""
    return dataclasses.replace(rnd, **changes)


def with_answer(rnd: Round, answer: Answer) -> Round:
    """``rnd`` with the user's answer recorded (a failed answer as ``answer_error``)."""
    err = answer_problem("yes_no", answer.value, answer.error)
    if err is not None:
        return replace(rnd, answer=answer.text, answer_error=err)
    return replace(rnd, answer=answer.text, answer_value=answer.value, answer_tokens=answer.tokens)
