"""RCJ adapted to TextNav: goal-derived attributes, no user, a text verifier (paper App. D).

Each round splits U into (G_c, G_r) by the core set, picks a* among the fixed goal attributes by
contrast, refines, and keeps U ← G_c (the goal's attributes hold for the target). When G_r is
empty the verifier decides: |U| = 1 → verify the sole candidate; |G_c| ≥ 2 → verify the G_c
member with the highest s(d, a*) (ties → smallest id). Accept → selected; reject →
``"need_more_candidates"`` (resume pool construction). Every non-terminal round removes at least
one candidate, so at most N rounds run (also bounded by ``rcj.max_rounds``).

:class:`TextNavStrategy` is a strategy of the one RCJ loop (:func:`procompnav.core.rcj_driver.drive`);
:class:`TextNavRCJ` runs it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

import numpy as np

from procompnav.core.attributes import clean_attributes, contrast
from procompnav.core.config import RCJConfig
from procompnav.core.entailment import score_matrix
from procompnav.core.protocols import EntailmentModel, TextGoalVerifier
from procompnav.core.rcj_driver import RCJResult, RunState, candidate_similarity, drive
from procompnav.core.refinement import refine_split
from procompnav.core.similarity import core_set
from procompnav.core.types import Candidate, Fact, Round

__all__ = ["TextNavRCJ", "TextNavStrategy"]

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
        on_round: Callable[[Round], None] | None = None,
    ) -> RCJResult:
        """Select the candidate matching the text ``goal``, or ask for more candidates.

        Args:
            candidates: the pool (any order; ascending ids decide ties).
            category: the target category c.
            goal: the detailed text goal (for the verifier).
            attributes: the attribute set parsed once from ``goal`` (by the proposer). Empty →
                the goal text itself is the single attribute (authors' code, authors' code §1.29).
            on_round: called with each round as soon as it is recorded (see ``rcj_driver.drive``).

        Returns:
            An :class:`RCJResult` with status ``"target_found"``, ``"need_more_candidates"``
            (rejected by the verifier, or refinement emptied G_c) or ``"forced_choice"``
            (``max_rounds`` reached: the candidate with the highest mean goal-attribute score).
            ``facts`` holds the goal attributes as Yes-facts; no question is asked.
        """
        strategy = TextNavStrategy(self.config, self.entailment, self.verifier, goal, attributes)
        return drive(strategy, candidates, category, self.config.max_rounds, on_round=on_round)


class TextNavStrategy:
    """Goal-derived attributes, U <- G_c every round, a verifier instead of the user (paper App. D).

    Args:
        config: the ``rcj`` section.
        entailment: the NLI model.
        verifier: the text-goal verifier.
        goal: the detailed text goal.
        attributes: the attribute set parsed from ``goal`` (empty: the goal itself).
    """

    def __init__(
        self,
        config: RCJConfig,
        entailment: EntailmentModel,
        verifier: TextGoalVerifier,
        goal: str,
        attributes: Sequence[str],
    ) -> None:
        self.config = config
        self.entailment = entailment
        self.verifier = verifier
        self.goal = goal
        self.attrs = clean_attributes(attributes, (), config.max_attributes) or [goal.strip()]
        self.s_all = np.zeros((len(self.attrs), 0))
        self.sim: np.ndarray | None = None

    def prepare(self, run: RunState) -> None:
        """The goal's attributes hold for the target: they are the run's (Yes-)facts."""
        run.facts = [Fact(a, True) for a in self.attrs]

    def begin(self, run: RunState) -> RCJResult | None:
        """Score the fixed attribute set on the whole pool: one NLI call for the run."""
        cfg = self.config
        descs = [c.description for c in run.cands]
        self.s_all = score_matrix(self.entailment, descs, self.attrs, run.category, cfg.hypothesis_template)
        self.sim = candidate_similarity(run.cands, cfg.similarity) if len(run.cands) >= 3 else None
        return None

    def round(self, run: RunState) -> RCJResult | None:
        """Split U, pick a* among the goal attributes, refine, keep G_c; verify when G_r is empty."""
        cfg, ids, pool, s_all, attrs = self.config, run.ids, run.pool, self.s_all, self.attrs
        if len(pool) == 1:
            return self._decide_single(run)
        sim = self.sim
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
        run.rounds.append(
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
            return run.result("need_more_candidates", None, [], "refinement emptied the core set")
        if not rem_r:
            best = max(core_r, key=lambda i: (s_all[a, i], -ids[i]))
            return self._verify(run, core_r, best)
        run.pool = core_r
        return None

    def finish(self, run: RunState) -> RCJResult:
        """``max_rounds`` reached: decide a sole candidate as at the loop's head, else the best mean."""
        pool = run.pool
        if len(pool) == 1:  # the last round isolated one candidate
            return self._decide_single(run)
        mean = self.s_all[:, pool].mean(axis=0)
        chosen = max(range(len(pool)), key=lambda k: (mean[k], -run.ids[pool[k]]))
        return run.result("forced_choice", run.ids[pool[chosen]], pool, "max_rounds reached", forced=True)

    def _decide_single(self, run: RunState) -> RCJResult:
        pool = run.pool
        if not self.config.textnav_verify_single:
            return run.result("target_found", run.ids[pool[0]], pool, "one candidate left (not verified)")
        return self._verify(run, pool, pool[0])

    def _verify(self, run: RunState, pool: list[int], index: int) -> RCJResult:
        cand = run.cands[index]
        pool_ids = tuple(sorted(run.ids[i] for i in pool))
        accepted = bool(self.verifier.verify(self.goal, cand.description, run.category))
        note = f"verifier {'accepted' if accepted else 'rejected'} candidate {cand.id}"
        logger.debug(note)
        run.rounds.append(Round(pool=pool_ids, core=pool_ids, remainder=(), pruned_pool=pool_ids, note=note))
        if accepted:
            return run.result("target_found", run.ids[index], [index], note)
        return run.result("need_more_candidates", None, pool, note)
