"""Pooled independent matching: ProCompNav's pool, then AIUTA-style open questions and scoring.

Paper App. A: once the pool is collected, a first pass asks one open-ended question per candidate,
each conditioned on the facts gathered so far; a second pass scores every candidate's description
against the final facts; a tie at the top score is broken by ``agent.pooled_tie_break``. The first
pass stops at the episode's question budget (``rcj.question_budget`` = 4, paper Sec. 5.1; paper
Table 1 reports NQ 3.4-3.7 for this baseline, below one question per candidate of a 5+ pool).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

from procompnav.agents.base import Agent, EpisodeState
from procompnav.core.matching import AIUTA_NO_FACTS_SCORE, consistency_scores, most_consistent, tied_best
from procompnav.core.types import Candidate, Fact, Question
from procompnav.sim.types import Action

__all__ = ["PooledMatchingAgent"]

log = logging.getLogger(__name__)


class PooledMatchingAgent(Agent):
    """The "Pooled Independent Matching" baseline (paper Table 1 (b), App. A)."""

    name = "pooled"
    prefix = "pool_stage"  # ProCompNav's pool construction (App. A) until the first trigger

    def begin(self, state: EpisodeState) -> None:
        self.facts = state.episode.text_goal.text if state.episode.text_goal is not None else ""
        self.answers: list[str] = []

    def decide(self, state: EpisodeState, changed: Sequence[int]) -> Action:
        action = self.pool_stage(state)
        if action is not None:
            return action
        return self.after_pool_stage(state)

    def after_pool_stage(self, state: EpisodeState) -> Action:
        """Match the pool once the pool stage ends: open questions, then scores (App. A)."""
        cands = self.candidates(state)
        state.dialogue.show_candidates(cands)
        chosen = self._match(state, cands)
        return self.go_to(state, chosen, "matched")

    def _match(self, state: EpisodeState, cands: list[Candidate]) -> int:
        reasoner, category = state.models.reasoner, state.category
        entry: dict[str, object] = {"kind": "pooled", "step": state.step, "pool": [c.id for c in cands]}
        state.rounds.append(entry)
        budget = self.cfg.rcj.question_budget
        if not state.is_textnav:  # pass 1: one open question per candidate, facts accumulate
            for cand in cands:
                if state.dialogue.nq >= budget:
                    break
                # the LLM reasoner has a question-only prompt conditioned on the facts (paper App. A);
                # the offline one asks the same way through ``question``
                ask = getattr(reasoner, "open_question", None) or reasoner.question
                text = str(ask(cand.description, self.facts, category))
                answer = state.dialogue.answer(Question(text=text, kind="open", category=category))
                if answer.error is not None:
                    continue
                self.answers.append(answer.text)
                self.facts = str(reasoner.update_facts(self.facts, text, answer.text, category))
        entry["facts"] = self.facts
        # pass 2: consistency of every description with the final facts
        scores = {c.id: float(reasoner.score(c.description, self.facts, category)) for c in cands}
        entry["scores"] = scores
        top = tied_best({k: v for k, v in scores.items() if v != AIUTA_NO_FACTS_SCORE}) or [
            c.id for c in cands
        ]
        entry["tied"] = top
        if len(top) == 1:
            return top[0]
        tied = [c for c in cands if c.id in top]
        chosen = self._tie_break(state, tied)
        entry["tie_break"] = {"rule": self.cfg.agent.pooled_tie_break, "chosen": chosen}
        return chosen

    def _tie_break(self, state: EpisodeState, tied: list[Candidate]) -> int:
        rule = self.cfg.agent.pooled_tie_break
        ids = [c.id for c in tied]
        if rule == "first":
            return min(ids)
        select = getattr(state.models.reasoner, "select", None)
        if rule == "reasoner" and callable(select):
            index = int(select([c.description for c in tied], self.facts, state.category))
            if 0 <= index < len(tied):
                return tied[index].id
            log.warning("reasoner.select returned %d for %d candidates; using entailment", index, len(tied))
        # "entailment": every user answer (or the text goal) is a Yes-fact; the tied candidate whose
        # description best entails them wins (ties -> smallest id)
        facts = [Fact(a, True) for a in (self.answers or [self.facts]) if a.strip()]
        if not facts or state.models.entailment is None:
            return min(ids)
        cons = consistency_scores(
            state.models.entailment, [c.description for c in tied], facts, state.category
        )
        return most_consistent(ids, cons)
