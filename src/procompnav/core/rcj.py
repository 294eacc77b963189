"""The Recursive Comparative Judgment driver: rounds of split, ask, prune (paper Sec. 4.3, Fig. 2).

The driver is a thin loop over the pure functions of ``procompnav.core``. Decisions the paper leaves
open are made here and documented once:

* Budget exhausted, no attribute left, or ``max_rounds`` reached with |U| ≥ 2: a forced choice of
  the candidate of U most consistent with the collected facts (mean of s for Yes-facts and 1 − s
  for No-facts, one batched NLI call; ties and the no-fact case → smallest id), ``forced=True``.
  The authors' "previous answer on an unasked split" rule (reference §1.21, §8.2) is not used.
* No attribute from G_c: the proposer is asked once more on the whole pool U (for |G_c| = 1 the
  proposer itself returns distinctive properties); if that is empty too, the forced choice.
* The best attribute of G_c does not contrast (max contrast <= ``rcj.min_contrast``: G_r shares
  it, so the answer would prune nothing): each single candidate, in ascending id, is tried as the
  group (its distinctive attributes, as the authors' |G_c| = 1 prompt), the first usable split is
  asked (``attribute_source="distinctive"``); if none, the forced choice.
* A user answer with ``error`` set (or without a yes/no value) is recorded in its Round, is no
  fact, is not counted in NQ/RL (reference §4.3) and is never turned into Yes (unlike reference
  §1.20): the run stops with status ``"user_error"``; the user back-end did its retries already.
  An answer marked ``unanswerable`` (the question, not the back-end, failed: an attribute the
  user cannot judge) is recorded the same way, but the attribute is set aside for the rest of the
  run and the round is asked again with another one (bounded by ``max_rounds``).
* A No with an empty G_r: status ``"need_more_candidates"`` with the facts; the caller adds a
  candidate and calls :meth:`RecursiveComparativeJudgment.run` again with the whole pool, which
  is first pre-pruned with the facts (paper Sec. 4.3.4).
* ``rcj.da_mode = "llm"`` (paper Table 3 "LLM-only DA (w/o NLI)"): no entailment model is used.
  The first attribute the proposer returns for G_c is asked, and the pool splits by the core-set
  grouping alone (no refinement, no pre-pruning, forced choice = smallest id).
"""

from __future__ import annotations

import dataclasses
import logging
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from procompnav.core.attributes import clean_attributes, contrast
from procompnav.core.config import RCJConfig
from procompnav.core.entailment import score_matrix
from procompnav.core.matching import fact_consistency, most_consistent
from procompnav.core.protocols import AttributeProposer, EntailmentModel, User
from procompnav.core.pruning import pre_prune, prune
from procompnav.core.questions import HUMAN_QUESTION_TEMPLATE, QUESTION_TEMPLATE, make_question
from procompnav.core.refinement import OUTCOME_DISABLED, refine_split
from procompnav.core.similarity import core_set, kmeans_core_set, similarity_matrix
from procompnav.core.types import Answer, Candidate, Fact, Round
from procompnav.errors import ConfigError

__all__ = [
    "HUMAN_QUESTION_TEMPLATE",
    "QUESTION_TEMPLATE",
    "RCJResult",
    "RCJStatus",
    "RecursiveComparativeJudgment",
    "candidate_similarity",
    "make_question",
]

logger = logging.getLogger(__name__)

RCJStatus = Literal["target_found", "forced_choice", "need_more_candidates", "user_error"]


@dataclass(frozen=True)
class RCJResult:
    """The outcome of one :meth:`RecursiveComparativeJudgment.run`.

    Attributes:
        status: ``"target_found"`` (|U| = 1), ``"forced_choice"`` (see module docstring),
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


def _stack(cands: Sequence[Candidate], attr: str) -> np.ndarray | None:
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
    text = _stack(cands, "text_embedding") if mode != "image" else None
    img = _stack(cands, "image_embedding") if mode != "text" else None
    if mode != "image" and text is None:
        raise ValueError(f"rcj.similarity={mode!r} needs a text_embedding on every candidate; none has one")
    if mode != "text" and img is None:
        raise ValueError(f"rcj.similarity={mode!r} needs an image_embedding on every candidate; none has one")
    return similarity_matrix(text, img, mode)


class RecursiveComparativeJudgment:
    """Runs RCJ rounds on a candidate pool until one candidate is left (paper Sec. 4.3).

    Args:
        config: the ``rcj`` config section.
        proposer: proposes attributes shared by a group's descriptions (paper App. J).
        entailment: the NLI model; may be ``None`` only with ``rcj.da_mode = "llm"`` (which ignores it).

    Raises:
        ConfigError: ``da_mode="nli"`` without an entailment model.
    """

    def __init__(
        self,
        config: RCJConfig,
        proposer: AttributeProposer,
        entailment: EntailmentModel | None,
    ) -> None:
        if config.da_mode == "nli" and entailment is None:
            raise ConfigError("rcj.da_mode='nli' needs an entailment model; pass one or set rcj.da_mode=llm")
        self.config = config
        self.proposer = proposer
        # "llm" mode is the w/o-NLI ablation: a model passed anyway is not used at all
        self.entailment = entailment if config.da_mode == "nli" else None

    def run(
        self,
        candidates: Sequence[Candidate],
        category: str,
        user: User,
        facts: Sequence[Fact] = (),
        questions_asked: int = 0,
    ) -> RCJResult:
        """Run RCJ on ``candidates`` until a decision (bounded by ``rcj.max_rounds``).

        Args:
            candidates: the pool C (any order; ascending ids decide every tie).
            category: the target category c.
            user: answers the yes/no questions.
            facts: facts collected by earlier runs of this episode (used to pre-prune).
            questions_asked: valid questions already asked this episode (for the budget).

        Returns:
            An :class:`RCJResult`.

        Raises:
            ValueError: duplicate candidate ids, or missing embeddings for the grouping.
            BackendError: a model back-end failed.
        """
        cfg = self.config
        cands = sorted(candidates, key=lambda c: c.id)
        ids = [c.id for c in cands]
        if len(set(ids)) != len(ids):
            raise ValueError(f"candidate ids must be unique, got {ids}")
        known = list(facts)
        state = _RunState(ids=ids, facts=known, asked=questions_asked)
        if not cands:
            return state.result("need_more_candidates", None, [], "the pool is empty")

        pool = list(range(len(cands)))  # positions into cands
        prepruned: tuple[int, ...] | None = None
        if cfg.pre_prune and known and self.entailment is not None:
            s = self._scores(cands, pool, [f.attribute for f in known], category)
            kept = [pool[k] for k in pre_prune(s, known, cfg.tau)]
            prepruned = tuple(ids[k] for k in kept)
            if kept:
                pool = kept
            elif cfg.pre_prune_empty_policy == "need_more_candidates":
                state.prepruned = prepruned
                return state.result("need_more_candidates", None, [], "pre-pruning removed every candidate")
            else:
                logger.info("pre-pruning removed every candidate; continuing with the unpruned pool")
        state.prepruned = prepruned

        unanswerable: list[str] = []  # attributes the user could not judge (set aside)
        for _ in range(cfg.max_rounds):
            if len(pool) == 1:
                return state.result("target_found", ids[pool[0]], pool, "one candidate left")
            if state.asked >= cfg.question_budget:
                return self._forced(state, cands, pool, category, "question budget exhausted")
            core = self._group(cands, pool)
            rem = [i for i in pool if i not in core]
            exclude = [
                a
                for a, n in Counter(f.attribute.strip().lower() for f in state.facts).items()
                if n >= cfg.max_same_attribute
            ] + unanswerable
            planned = self._discriminate(cands, pool, core, category, exclude)
            if planned is None:
                state.rounds.append(
                    Round(
                        pool=_t(ids, pool),
                        core=_t(ids, core),
                        remainder=_t(ids, rem),
                        note="no discriminative attribute proposed",
                    )
                )
                return self._forced(state, cands, pool, category, "no discriminative attribute")
            rnd, core_r, rem_r, attribute = planned
            question = make_question(category, attribute, cfg.question_style)
            answer = user.answer(question)
            rnd = _with_answer(_replace(rnd, question=question.text), answer)
            if answer.error is not None and answer.unanswerable:
                state.rounds.append(_replace(rnd, note=f"unanswerable, set aside: {answer.error}"))
                unanswerable.append(attribute.strip().lower())
                continue
            if answer.error is not None or answer.value is None:
                state.rounds.append(rnd)
                return state.result(
                    "user_error", None, pool, f"user gave no yes/no answer: {rnd.answer_error}"
                )
            state.asked += 1
            state.tokens += answer.tokens
            state.facts.append(Fact(attribute, answer.value))
            outcome = prune(core_r, rem_r, answer.value)
            pool = list(outcome.pool)
            state.rounds.append(
                _replace(
                    rnd,
                    pruned_pool=_t(ids, pool),
                    note=rnd.note or ("" if outcome.progress else "no progress"),
                )
            )
            logger.debug("RCJ round: asked %r -> %s, pool %s", attribute, answer.value, _t(ids, pool))
            if outcome.target_not_in_pool:
                return state.result("need_more_candidates", None, [], "No with an empty remainder set")
        if len(pool) == 1:
            return state.result("target_found", ids[pool[0]], pool, "one candidate left")
        return self._forced(state, cands, pool, category, "max_rounds reached")

    # -- steps ---------------------------------------------------------------------------------

    def _scores(
        self, cands: Sequence[Candidate], pool: Sequence[int], attrs: Sequence[str], category: str
    ) -> np.ndarray:
        assert self.entailment is not None
        descs = [cands[i].description for i in pool]
        return score_matrix(self.entailment, descs, attrs, category, self.config.hypothesis_template)

    def _group(self, cands: Sequence[Candidate], pool: list[int]) -> list[int]:
        """G_c of the current pool, as positions into ``cands``."""
        cfg = self.config
        if cfg.grouping == "kmeans" and len(pool) >= 2:
            attr = "text_embedding" if cfg.kmeans_modality == "text" else "image_embedding"
            emb = _stack([cands[i] for i in pool], attr)
            if emb is None:
                raise ValueError(
                    f"rcj.grouping=kmeans with kmeans_modality={cfg.kmeans_modality!r} needs {attr}"
                )
            local = kmeans_core_set(emb, seed=cfg.kmeans_seed, n_init=cfg.kmeans_n_init)
        elif len(pool) >= 3:
            # S of the current pool only: pre-pruned candidates need no embeddings
            local = core_set(candidate_similarity([cands[i] for i in pool], cfg.similarity))
        else:
            local = core_set(np.eye(len(pool)))  # n <= 2: the rule needs no similarity
        return [pool[k] for k in local]

    def _discriminate(
        self, cands: Sequence[Candidate], pool: list[int], core: list[int], category: str, exclude: list[str]
    ) -> tuple[Round, list[int], list[int], str] | None:
        """Propose and plan one round, trying single-candidate groups if G_c's attributes do not contrast.

        Returns ``None`` when no group yields an attribute with contrast above ``rcj.min_contrast``.
        """
        cfg = self.config
        groups: list[tuple[list[int], str]] = [(core, "")]
        if cfg.da_mode == "nli" and cfg.min_contrast > -1.0:
            groups += [([i], "distinctive") for i in pool if [i] != core]
        for group, label in groups:
            attrs, source = self._propose(cands, group, pool, category, exclude, fallback_to_pool=not label)
            if not attrs:
                continue
            rest = [i for i in pool if i not in group]
            planned = self._plan(cands, pool, group, rest, attrs, label or source, category)
            rnd = planned[0]
            best = max(rnd.contrast) if rnd.contrast else float("inf")  # da_mode=llm has no contrast
            if best > cfg.min_contrast:
                return planned
            logger.debug("attributes of group %s do not contrast (max %.3f); trying another", group, best)
        return None

    def _propose(
        self,
        cands: Sequence[Candidate],
        core: list[int],
        pool: list[int],
        category: str,
        exclude: list[str],
        fallback_to_pool: bool = True,
    ) -> tuple[list[str], str]:
        cfg = self.config
        for source, group in (("core", core), ("pool", pool)):
            if source == "pool" and (len(core) == len(pool) or not fallback_to_pool):
                break
            raw = self.proposer.propose([cands[i].description for i in group], category, exclude)
            attrs = clean_attributes(raw, exclude, cfg.max_attributes)
            if attrs:
                return attrs, source
        return [], ""

    def _plan(
        self,
        cands: Sequence[Candidate],
        pool: list[int],
        core: list[int],
        rem: list[int],
        attrs: list[str],
        source: str,
        category: str,
    ) -> tuple[Round, list[int], list[int], str]:
        cfg = self.config
        ids = [c.id for c in cands]
        col = {p: k for k, p in enumerate(pool)}
        base = Round(
            pool=_t(ids, pool),
            core=_t(ids, core),
            remainder=_t(ids, rem),
            attributes=tuple(attrs),
            attribute_source=source,
        )
        if cfg.da_mode == "llm":
            return (
                _replace(
                    base,
                    chosen_attribute=attrs[0],
                    refined_core=base.core,
                    refined_remainder=base.remainder,
                    refinement_outcome=OUTCOME_DISABLED,
                    note="da_mode=llm: first proposed attribute, core-set split",
                ),
                core,
                rem,
                attrs[0],
            )
        s = self._scores(cands, pool, attrs, category)  # (A, |U|)
        core_cols, rem_cols = [col[i] for i in core], [col[i] for i in rem]
        res = refine_split(s, core_cols, rem_cols, cfg.tau, cfg.refinement, cfg.refinement_mode)
        core_r, rem_r = [pool[k] for k in res.core], [pool[k] for k in res.remainder]
        rnd = _replace(
            base,
            contrast=tuple(float(x) for x in contrast(s, core_cols, rem_cols)),
            chosen_attribute=attrs[res.attribute],
            scores={ids[p]: float(s[res.attribute, k]) for k, p in enumerate(pool)},
            refined_core=_t(ids, core_r),
            refined_remainder=_t(ids, rem_r),
            fallback_attribute=res.attribute != res.argmax_attribute,
            refinement_outcome=res.outcome,
        )
        return rnd, core_r, rem_r, attrs[res.attribute]

    def _forced(
        self, state: _RunState, cands: Sequence[Candidate], pool: list[int], category: str, reason: str
    ) -> RCJResult:
        ids = state.ids
        if state.facts and self.entailment is not None:
            s = self._scores(cands, pool, [f.attribute for f in state.facts], category)
            chosen = most_consistent([ids[i] for i in pool], fact_consistency(s, state.facts))
        else:
            chosen = min(ids[i] for i in pool)
        return state.result("forced_choice", chosen, pool, reason, forced=True)


@dataclass
class _RunState:
    """Mutable book-keeping of one run (private)."""

    ids: list[int]
    facts: list[Fact]
    asked: int
    tokens: int = 0
    prepruned: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        self.rounds: list[Round] = []

    def result(
        self, status: RCJStatus, selected: int | None, pool: Sequence[int], reason: str, forced: bool = False
    ) -> RCJResult:
        return RCJResult(
            status=status,
            selected=selected,
            forced=forced,
            pool=_t(self.ids, pool),
            facts=tuple(self.facts),
            rounds=tuple(self.rounds),
            questions_asked=self.asked,
            response_tokens=self.tokens,
            prepruned_pool=self.prepruned,
            reason=reason,
        )


def _t(ids: Sequence[int], positions: Sequence[int]) -> tuple[int, ...]:
    return tuple(sorted(ids[p] for p in positions))


def _replace(rnd: Round, **changes: Any) -> Round:
    return dataclasses.replace(rnd, **changes)


def _with_answer(rnd: Round, answer: Answer) -> Round:
    if answer.error is not None or answer.value is None:
        err = answer.error or "the answer carries no yes/no value"
        return _replace(rnd, answer=answer.text, answer_error=err)
    return _replace(rnd, answer=answer.text, answer_value=answer.value, answer_tokens=answer.tokens)
