"""RCJ adapted to TextNav: goal-derived attributes, no user, a text verifier (paper App. D).

Each round splits U into (G_c, G_r) by the core set, picks a* among the fixed goal attributes by
contrast, refines, and keeps U ← G_c (the goal's attributes hold for the target). When G_r is
empty the verifier decides: |U| = 1 → verify the sole candidate; |G_c| ≥ 2 → verify the G_c
member with the highest s(d, a*) (ties → smallest id). Accept → selected; reject →
``"need_more_candidates"`` (resume pool construction). Every non-terminal round removes at least
one candidate, so at most N rounds run (also bounded by ``rcj.max_rounds``).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from procompnav.core.attributes import clean_attributes, contrast
from procompnav.core.config import RCJConfig
from procompnav.core.entailment import score_matrix
from procompnav.core.protocols import EntailmentModel, TextGoalVerifier
from procompnav.core.rcj import RCJResult, RCJStatus, candidate_similarity
from procompnav.core.refinement import refine_split
from procompnav.core.similarity import core_set
from procompnav.core.types import Candidate, Fact, Round

__all__ = ["TextNavRCJ"]

logger = logging.getLogger(__name__)


class TextNavRCJ:
    """The TextNav variant of the Recursive Comparison Stage (paper App. D).

    Args:
        config: the ``rcj`` section (``tau``, ``refinement``, ``refinement_mode``, ``similarity``,
            ``max_rounds``, ``textnav_two_way_refinement``, ``textnav_verify_single`` apply).
        entailment: the NLI model.
        verifier: text-only goal/candidate matcher (paper App. J "Text-goal Matching").
    """

    def __init__(self, config: RCJConfig, entailment: EntailmentModel, verifier: TextGoalVerifier) -> None:
        self.config = config
        self.entailment = entailment
        self.verifier = verifier

    def run(
        self,
        candidates: Sequence[Candidate],
        category: str,
        goal: str,
        attributes: Sequence[str],
    ) -> RCJResult:
        """Select the candidate matching the text ``goal``, or ask for more candidates.

        Args:
            candidates: the pool (any order; ascending ids decide ties).
            category: the target category c.
            goal: the detailed text goal (for the verifier).
            attributes: the attribute set parsed once from ``goal`` (by the proposer). Empty →
                the goal text itself is the single attribute (authors' code, reference §1.29).

        Returns:
            An :class:`RCJResult` with status ``"target_found"``, ``"need_more_candidates"``
            (rejected by the verifier, or refinement emptied G_c) or ``"forced_choice"``
            (``max_rounds`` reached: the candidate with the highest mean goal-attribute score).
            ``facts`` holds the goal attributes as Yes-facts; no question is asked.
        """
        cfg = self.config
        cands = sorted(candidates, key=lambda c: c.id)
        ids = [c.id for c in cands]
        if len(set(ids)) != len(ids):
            raise ValueError(f"candidate ids must be unique, got {ids}")
        attrs = clean_attributes(attributes, (), cfg.max_attributes) or [goal.strip()]
        facts = tuple(Fact(a, True) for a in attrs)
        rounds: list[Round] = []

        def result(
            status: RCJStatus, selected: int | None, pool: Sequence[int], reason: str, forced: bool = False
        ) -> RCJResult:
            return RCJResult(
                status=status,
                selected=selected,
                forced=forced,
                pool=tuple(sorted(ids[i] for i in pool)),
                facts=facts,
                rounds=tuple(rounds),
                questions_asked=0,
                response_tokens=0,
                reason=reason,
            )

        def verify(pool: list[int], index: int) -> RCJResult:
            accepted, rnd = self._verify(cands[index], tuple(sorted(ids[i] for i in pool)), goal, category)
            rounds.append(rnd)
            if accepted:
                return result("target_found", ids[index], [index], rnd.note)
            return result("need_more_candidates", None, pool, rnd.note)

        if not cands:
            return result("need_more_candidates", None, [], "the pool is empty")
        # the attribute set is fixed, so the whole (A, N) score matrix is one NLI call
        descs = [c.description for c in cands]
        s_all = score_matrix(self.entailment, descs, attrs, category, cfg.hypothesis_template)
        sim = candidate_similarity(cands, cfg.similarity) if len(cands) >= 3 else None
        pool = list(range(len(cands)))
        for _ in range(cfg.max_rounds):
            if len(pool) == 1:
                if not cfg.textnav_verify_single:
                    return result("target_found", ids[pool[0]], pool, "one candidate left (not verified)")
                return verify(pool, pool[0])
            sub = sim[np.ix_(pool, pool)] if sim is not None and len(pool) >= 3 else np.eye(len(pool))
            core_cols = core_set(sub)
            rem_cols = [k for k in range(len(pool)) if k not in core_cols]
            s = s_all[:, pool]
            res = refine_split(
                s,
                core_cols,
                rem_cols,
                cfg.tau,
                cfg.refinement,
                cfg.refinement_mode,
                two_way=cfg.textnav_two_way_refinement,
            )
            a = res.attribute
            core_r = [pool[k] for k in res.core]
            rem_r = [pool[k] for k in res.remainder]
            rounds.append(
                Round(
                    pool=tuple(ids[i] for i in pool),
                    core=tuple(ids[pool[k]] for k in core_cols),
                    remainder=tuple(ids[pool[k]] for k in rem_cols),
                    attributes=tuple(attrs),
                    contrast=tuple(float(x) for x in contrast(s, core_cols, rem_cols)),
                    chosen_attribute=attrs[a],
                    scores={ids[i]: float(s_all[a, i]) for i in pool},
                    refined_core=tuple(ids[i] for i in core_r),
                    refined_remainder=tuple(ids[i] for i in rem_r),
                    fallback_attribute=a != res.argmax_attribute,
                    pruned_pool=tuple(ids[i] for i in core_r),
                    refinement_outcome=res.outcome,
                    attribute_source="goal",
                )
            )
            if not core_r:
                # only with two-way refinement: no candidate supports a*
                return result("need_more_candidates", None, [], "refinement emptied the core set")
            if not rem_r:
                best = max(core_r, key=lambda i: (s_all[a, i], -ids[i]))
                return verify(core_r, best)
            pool = core_r
        if len(pool) == 1:  # the last round isolated one candidate: decide as at the loop's head
            if not cfg.textnav_verify_single:
                return result("target_found", ids[pool[0]], pool, "one candidate left (not verified)")
            return verify(pool, pool[0])
        mean = s_all[:, pool].mean(axis=0)
        chosen = max(range(len(pool)), key=lambda k: (mean[k], -ids[pool[k]]))
        return result("forced_choice", ids[pool[chosen]], pool, "max_rounds reached", forced=True)

    def _verify(
        self, cand: Candidate, pool_ids: tuple[int, ...], goal: str, category: str
    ) -> tuple[bool, Round]:
        accepted = bool(self.verifier.verify(goal, cand.description, category))
        note = f"verifier {'accepted' if accepted else 'rejected'} candidate {cand.id}"
        logger.debug(note)
        return accepted, Round(pool=pool_ids, core=pool_ids, remainder=(), pruned_pool=pool_ids, note=note)
