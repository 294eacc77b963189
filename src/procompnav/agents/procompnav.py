"""The ProCompNav agent: build a candidate pool, then Recursive Comparative Judgment with the user.

Stage 1 (paper Sec. 4.2) explores until |C| >= N_min (5; 3 on TextNav, authors' code §0.4), the trigger
step (400; 600 on TextNav, paper Sec. 5.1) or, optionally, until no frontier is left (reference
§2.16). Stage 2 (paper Sec. 4.3) runs the core RCJ driver on the pool's candidates. A No with an
empty remainder ("need_more_candidates", Sec. 4.3.4) resumes stage 1 until one more candidate has
joined the pool, then RCJ runs again on the whole pool, pre-pruned by the facts collected so far.
With ``rcj.policy=belief`` (beyond the paper) the same path is taken when the belief puts
P(target not in the pool) above ``rcj.policy.resume_probability``; the facts are its evidence.
The identified candidate is approached and the agent stops there.

Decisions the paper leaves open (documented here once):

* A trigger with an empty pool keeps exploring (``agent.zero_candidate_policy``); the authors'
  code stops at once (authors' code §2.17). Exploration exhausted with an empty pool -> STOP.
* Waiting for one more candidate when exploration is exhausted (nothing new can appear): a
  forced choice of the pool candidate most consistent with the facts.
* A user that fails (RCJ status "user_error"): a forced choice among the remaining active set,
  by consistency with the facts collected so far; the failure is in the dialogue and the record.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

from procompnav.agents.base import Agent, EpisodeState
from procompnav.agents.config import EarlyTriggerConfig
from procompnav.agents.record import jsonable
from procompnav.core.matching import consistency_scores, most_consistent
from procompnav.core.rcj import RCJResult, RecursiveComparativeJudgment
from procompnav.core.textnav import TextNavRCJ
from procompnav.core.types import Candidate, Fact, Round
from procompnav.sim.types import Action

__all__ = ["ProCompNavAgent"]

log = logging.getLogger(__name__)


class ProCompNavAgent(Agent):
    """Pool construction + RCJ (paper Sec. 4); the TextNav variant on episodes with a text goal."""

    name = "procompnav"
    prefix = "pool_stage"  # pool construction (Sec. 4.2) until the first trigger, as pooled matching
    own_notes = ("rcj_runs",)

    def begin(self, state: EpisodeState) -> None:
        self.facts: tuple[Fact, ...] = ()
        self.questions_asked = 0
        self.runs = 0
        self.wait_for: int | None = None  # pool size to reach before the next RCJ run
        self.goal_attributes: list[str] | None = None
        # agent.trigger = "early": the belief's prior on "not in the pool" comes from the map
        self.early = self.cfg.agent.trigger.name == "early" and not state.is_textnav
        state.notes["rcj_runs"] = []

    def decide(self, state: EpisodeState, changed: Sequence[int]) -> Action:
        if self.wait_for is not None:  # re-exploration after "need_more_candidates"
            if self.early:  # the early trigger's estimate reads the map at every step
                self._settle_mature(state)
                self.read_map(state)
            if self.pool_size(state) < self.wait_for:
                if self.exhausted(state):
                    why = "exploration exhausted"
                elif self.budget_low(state):  # agent.trigger = "early" only
                    why = "step budget"
                else:
                    return self.explore(state)
                if self._last_chance(state):
                    return self._compare(state, last=True)
                return self._forced_on_pool(state, f"{why} while re-exploring")
            self.wait_for = None
        else:
            action = self.pool_stage(state)
            if action is not None:
                return action
        return self._compare(state)

    def after_pool_stage(self, state: EpisodeState) -> Action:
        """Stage 2 where the pool stage first ends (a resume from the prefix cache)."""
        return self._compare(state)

    # -- stage 2 ---------------------------------------------------------------------------------
    def _compare(self, state: EpisodeState, last: bool = False) -> Action:
        """One RCJ run on the pool; ``last``: no more exploring, whatever the run concludes."""
        cands = self.candidates(state)  # the accepted ones, if verifying
        state.dialogue.show_candidates(cands)
        state.emit("rcj_start", pool=[c.id for c in cands], run=self.runs)
        with state.timer("rcj"):
            result = self._run_rcj(state, cands)
        self._record(state, result)
        self.runs += 1
        # CoIN: the user's answers; TextNav: the goal attributes as Yes-facts (for forced choices)
        self.facts = result.facts
        self.questions_asked = result.questions_asked
        if result.status == "forced_choice" and self._explore_on(state, result):
            self._resume(state, result.reason)
            return self.explore(state)
        if result.status in ("target_found", "forced_choice"):
            assert result.selected is not None
            reason = result.reason if result.status == "forced_choice" else ""
            return self.go_to(state, result.selected, result.status, reason)
        if result.status == "user_error":
            return self._forced(state, cands, result.pool or tuple(c.id for c in cands), "user_error")
        if last:  # "not in the pool", but no steps or frontiers are left to look elsewhere
            return self._forced_on_pool(state, "no exploring left after the last comparison")
        # need_more_candidates: resume pool construction until one more candidate has joined
        self._resume(state, result.reason)
        if self.exhausted(state):
            return self._forced_on_pool(state, "exploration exhausted")
        return self.explore(state)

    def _resume(self, state: EpisodeState, reason: str) -> None:
        """Explore on from now until the pool has grown by one candidate, then compare again."""
        self.wait_for = self.pool_size(state) + 1
        state.emit("re_explore", pool=self.pool_size(state), reason=reason)

    def _last_chance(self, state: EpisodeState) -> bool:
        """Early trigger: questions are left for one last comparison before the forced choice.

        An early comparison may have explored on without asking (its prior said "elsewhere");
        when steps or frontiers run out, the belief then gets the remaining budget with
        ``rcj.policy.prior_out`` (the estimate no longer matters: there is nowhere else to look).
        """
        return self.early and self.questions_asked < self.cfg.rcj.question_budget

    def _settle_mature(self, state: EpisodeState) -> None:
        """Early trigger with ``pool.verification``: check mature pending candidates while re-exploring.

        The agent does not walk up to a candidate while it explores on, so one seen from afar may
        never gather the evidence ``pool.verification`` asks for and would keep the agent waiting
        until the step budget runs out. Once mature (``pool.maturity_steps``) it gets its category
        check at once, as pending candidates do when a trigger ends the pool stage.
        """
        if state.vetting is None:
            return
        with state.timer("pool_verification"):  # settle skips the candidates already judged
            state.vetting.settle(
                state.pool,
                state.models.category_verifier,
                state.step,
                state.pool.mature_ids(state.step),
                "mature while exploring on",
            )

    def _explore_on(self, state: EpisodeState, result: RCJResult) -> bool:
        """Early trigger: whether an uncertain stop of the belief policy explores on instead.

        Yes while P(target not in the pool) >= ``agent.trigger.resume_forced_out`` and steps and
        frontiers are left (the budget rule and exhaustion end it with a forced choice).
        """
        early = self.cfg.agent.trigger
        if not self.early or result.belief is None or not isinstance(early, EarlyTriggerConfig):
            return False
        p_out = float(result.belief.get("out", 0.0))
        if p_out < early.resume_forced_out:
            return False
        return not (self.exhausted(state) or self.budget_low(state))

    def _run_rcj(self, state: EpisodeState, cands: list[Candidate]) -> RCJResult:
        m = state.models

        def show(rnd: Round) -> None:  # each round as it happens, after its answer (a person watches)
            state.emit("round", **self._round_entry(state, rnd))

        if state.is_textnav:
            goal = state.episode.text_goal.text  # type: ignore[union-attr]
            if self.goal_attributes is None:
                self.goal_attributes = self._goal_attributes(state, goal)
            return TextNavRCJ(self.cfg.rcj, m.entailment, m.verifier).run(
                cands, state.category, goal, self.goal_attributes, on_round=show
            )
        driver = RecursiveComparativeJudgment(self.cfg.rcj, m.proposer, m.entailment)
        prior_out = self.prior_out(state)
        if self.early:  # the prior of each run; None: rcj.policy.prior_out (the map says complete)
            state.notes.setdefault("prior_out", []).append(None if prior_out is None else round(prior_out, 4))
        return driver.run(
            cands,
            state.category,
            state.dialogue,
            self.facts,
            self.questions_asked,
            prior_out=prior_out,
            on_round=show,
        )

    def _goal_attributes(self, state: EpisodeState, goal: str) -> list[str]:
        """Attributes parsed once from the text goal (paper App. D (1), authors' code §1.29)."""
        proposer = state.models.proposer
        # the LLM proposer has the authors' text-goal prompt (authors' code §1.29)
        from_goal = getattr(proposer, "goal_attributes", None)
        if callable(from_goal):
            attrs = list(from_goal(goal, state.category))
        else:  # one "description" -> the proposer's distinctive-property variant (authors' code §1.6)
            attrs = list(proposer.propose([goal], state.category, ()))
        state.notes["goal_attributes"] = attrs
        return attrs

    # -- forced choices ----------------------------------------------------------------------------
    def _forced_on_pool(self, state: EpisodeState, reason: str) -> Action:
        cands = self.candidates(state)
        return self._forced(state, cands, tuple(c.id for c in cands), reason)

    def _forced(self, state: EpisodeState, cands: list[Candidate], ids: Sequence[int], reason: str) -> Action:
        """Go to the candidate of ``ids`` most consistent with the facts (ties -> smallest id)."""
        chosen_cands = [c for c in cands if c.id in set(ids)] or cands
        chosen_ids = [c.id for c in chosen_cands]
        facts = list(self.facts)
        if facts and state.models.entailment is not None:
            with state.timer("rcj"):
                cons = consistency_scores(
                    state.models.entailment, [c.description for c in chosen_cands], facts, state.category
                )
            chosen = most_consistent(chosen_ids, cons)
        else:
            chosen = min(chosen_ids)
        state.notes.setdefault("forced", []).append({"step": state.step, "reason": reason, "chosen": chosen})
        return self.go_to(state, chosen, "forced_choice", reason)

    # -- the record ------------------------------------------------------------------------------
    def _round_entry(self, state: EpisodeState, rnd: Round) -> dict[str, Any]:
        """The record's entry of one round (also the ``round`` event's payload)."""
        entry: dict[str, Any] = jsonable(rnd)
        if entry.get("belief") is None:  # only the belief policy traces its belief
            entry.pop("belief", None)
        entry.update(run=self.runs, step=state.step)
        return entry

    def _record(self, state: EpisodeState, result: RCJResult) -> None:
        # (the "round" events went out as the rounds happened, see _run_rcj)
        state.rounds.extend(self._round_entry(state, rnd) for rnd in result.rounds)
        state.notes["rcj_runs"].append(
            {
                "run": self.runs,
                "step": state.step,
                "status": result.status,
                "selected": result.selected,
                "forced": result.forced,
                "pool": list(result.pool),
                "prepruned_pool": None if result.prepruned_pool is None else list(result.prepruned_pool),
                "facts": [{"attribute": f.attribute, "answer": f.answer} for f in result.facts],
                "reason": result.reason,
            }
        )
        if result.belief is not None:  # rcj.policy=belief: the final belief of this run
            state.notes["rcj_runs"][-1]["belief"] = dict(result.belief)
