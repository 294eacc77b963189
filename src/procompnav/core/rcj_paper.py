"""The paper's RCJ policy: split the pool, ask about a discriminative attribute, prune (Sec. 4.3).

The authors' code's variant is this strategy with their options (``rcj.refinement_mode=reference``,
``max_same_attribute``, ``pre_prune_empty_policy``; preset ``reference_code``). The decisions the
paper leaves open are documented once in :mod:`procompnav.core.rcj`.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Sequence

import numpy as np

from procompnav.core.attributes import clean_attributes, contrast
from procompnav.core.config import RCJConfig
from procompnav.core.entailment import score_matrix
from procompnav.core.matching import fact_consistency, most_consistent
from procompnav.core.protocols import AttributeProposer, EntailmentModel, User
from procompnav.core.pruning import pre_prune, prune
from procompnav.core.questions import make_question
from procompnav.core.rcj_driver import (
    RCJResult,
    RunState,
    candidate_similarity,
    ids_of,
    replace,
    stack_embeddings,
    with_answer,
)
from procompnav.core.refinement import OUTCOME_DISABLED, refine_split
from procompnav.core.similarity import core_set, kmeans_core_set
from procompnav.core.types import Candidate, Fact, Round

__all__ = ["PaperStrategy", "core_group", "propose_attributes"]

logger = logging.getLogger(__name__)


def core_group(cfg: RCJConfig, cands: Sequence[Candidate], pool: list[int]) -> list[int]:
    """G_c of ``pool`` (positions into ``cands``), by ``rcj.grouping`` (paper Sec. 4.3.1)."""
    if cfg.grouping == "kmeans" and len(pool) >= 2:
        attr = "text_embedding" if cfg.kmeans_modality == "text" else "image_embedding"
        emb = stack_embeddings([cands[i] for i in pool], attr)
        if emb is None:
            raise ValueError(f"rcj.grouping=kmeans with kmeans_modality={cfg.kmeans_modality!r} needs {attr}")
        local = kmeans_core_set(emb, seed=cfg.kmeans_seed, n_init=cfg.kmeans_n_init)
    elif len(pool) >= 3:
        # S of the current pool only: pre-pruned candidates need no embeddings
        local = core_set(candidate_similarity([cands[i] for i in pool], cfg.similarity))
    else:
        local = core_set(np.eye(len(pool)))  # n <= 2: the rule needs no similarity
    return [pool[k] for k in local]


def propose_attributes(
    cfg: RCJConfig,
    proposer: AttributeProposer,
    cands: Sequence[Candidate],
    group: list[int],
    category: str,
    exclude: list[str],
) -> list[str]:
    """The cleaned proposals for the descriptions of ``group`` (paper Sec. 4.3.2 step i)."""
    raw = proposer.propose([cands[i].description for i in group], category, exclude)
    return clean_attributes(raw, exclude, cfg.max_attributes)


def excluded_attributes(cfg: RCJConfig, run: RunState) -> list[str]:
    """Attributes asked ``max_same_attribute`` times already, and those the user could not judge."""
    counts = Counter(f.attribute.strip().lower() for f in run.facts)
    return [a for a, n in counts.items() if n >= cfg.max_same_attribute] + run.unanswerable


class PaperStrategy:
    """Split, ask, prune until one candidate is left (paper Sec. 4.3, Fig. 2).

    Args:
        config: the ``rcj`` section.
        proposer: proposes attributes shared by a group's descriptions (paper App. J).
        entailment: the NLI model; ``None`` with ``rcj.da_mode = "llm"``.
        user: answers the yes/no questions.
    """

    def __init__(
        self, config: RCJConfig, proposer: AttributeProposer, entailment: EntailmentModel | None, user: User
    ) -> None:
        self.config = config
        self.proposer = proposer
        self.entailment = entailment
        self.user = user

    def prepare(self, run: RunState) -> None:
        """Nothing to set up: the facts are the caller's."""

    def begin(self, run: RunState) -> RCJResult | None:
        """Pre-prune an enlarged pool with the facts collected so far (paper Sec. 4.3.4)."""
        cfg = self.config
        known = run.facts
        if cfg.pre_prune and known and self.entailment is not None:
            s = self._scores(run.cands, run.pool, [f.attribute for f in known], run.category)
            kept = [run.pool[k] for k in pre_prune(s, known, cfg.tau)]
            prepruned = tuple(run.ids[k] for k in kept)
            run.prepruned = prepruned
            if kept:
                run.pool = kept
            elif cfg.pre_prune_empty_policy == "need_more_candidates":
                return run.result("need_more_candidates", None, [], "pre-pruning removed every candidate")
            else:
                logger.info("pre-pruning removed every candidate; continuing with the unpruned pool")
        return None

    def round(self, run: RunState) -> RCJResult | None:
        """Split U, ask about the discriminative attribute, prune by the answer."""
        cfg = self.config
        cands, ids, pool = run.cands, run.ids, run.pool
        if len(pool) == 1:
            return run.result("target_found", ids[pool[0]], pool, "one candidate left")
        if run.asked >= cfg.question_budget:
            return self._forced(run, "question budget exhausted")
        core = core_group(cfg, cands, pool)
        rem = [i for i in pool if i not in core]
        planned = self._discriminate(cands, pool, core, run.category, excluded_attributes(cfg, run))
        if planned is None:
            run.rounds.append(
                Round(
                    pool=ids_of(ids, pool),
                    core=ids_of(ids, core),
                    remainder=ids_of(ids, rem),
                    note="no discriminative attribute proposed",
                )
            )
            return self._forced(run, "no discriminative attribute")
        rnd, core_r, rem_r, attribute = planned
        question = make_question(run.category, attribute, cfg.question_style)
        answer = self.user.answer(question)
        rnd = with_answer(replace(rnd, question=question.text), answer)
        if answer.error is not None and answer.unanswerable:
            run.rounds.append(replace(rnd, note=f"unanswerable, set aside: {answer.error}"))
            run.unanswerable.append(attribute.strip().lower())
            return None
        if rnd.answer_error is not None:  # with_answer applied core.types.answer_problem
            run.rounds.append(rnd)
            return run.result("user_error", None, pool, f"user gave no yes/no answer: {rnd.answer_error}")
        assert answer.value is not None  # a valid yes/no answer (answer_problem) has a value
        run.asked += 1
        run.tokens += answer.tokens
        run.facts.append(Fact(attribute, answer.value))
        outcome = prune(core_r, rem_r, answer.value)
        run.pool = list(outcome.pool)
        run.rounds.append(
            replace(
                rnd,
                pruned_pool=ids_of(ids, run.pool),
                note=rnd.note or ("" if outcome.progress else "no progress"),
            )
        )
        logger.debug("RCJ round: asked %r -> %s, pool %s", attribute, answer.value, ids_of(ids, run.pool))
        if outcome.target_not_in_pool:
            return run.result("need_more_candidates", None, [], "No with an empty remainder set")
        return None

    def finish(self, run: RunState) -> RCJResult:
        """``max_rounds`` reached: the sole candidate, else the forced choice."""
        if len(run.pool) == 1:
            return run.result("target_found", run.ids[run.pool[0]], run.pool, "one candidate left")
        return self._forced(run, "max_rounds reached")

    # -- steps ---------------------------------------------------------------------------------

    def _scores(
        self, cands: Sequence[Candidate], pool: Sequence[int], attrs: Sequence[str], category: str
    ) -> np.ndarray:
        assert self.entailment is not None
        descs = [cands[i].description for i in pool]
        return score_matrix(self.entailment, descs, attrs, category, self.config.hypothesis_template)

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
        for source, group in (("core", core), ("pool", pool)):
            if source == "pool" and (len(core) == len(pool) or not fallback_to_pool):
                break
            attrs = propose_attributes(self.config, self.proposer, cands, group, category, exclude)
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
            pool=ids_of(ids, pool),
            core=ids_of(ids, core),
            remainder=ids_of(ids, rem),
            attributes=tuple(attrs),
            attribute_source=source,
        )
        if cfg.da_mode == "llm":
            return (
                replace(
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
        rnd = replace(
            base,
            contrast=tuple(float(x) for x in contrast(s, core_cols, rem_cols)),
            chosen_attribute=attrs[res.attribute],
            scores={ids[p]: float(s[res.attribute, k]) for k, p in enumerate(pool)},
            refined_core=ids_of(ids, core_r),
            refined_remainder=ids_of(ids, rem_r),
            fallback_attribute=res.attribute != res.argmax_attribute,
            refinement_outcome=res.outcome,
        )
        return rnd, core_r, rem_r, attrs[res.attribute]

    def _forced(self, run: RunState, reason: str) -> RCJResult:
        ids, pool = run.ids, run.pool
        if run.facts and self.entailment is not None:
            s = self._scores(run.cands, pool, [f.attribute for f in run.facts], run.category)
            chosen = most_consistent([ids[i] for i in pool], fact_consistency(s, run.facts))
        else:
            chosen = min(ids[i] for i in pool)
        return run.result("forced_choice", chosen, pool, reason, forced=True)
