"""Recursive Comparative Judgment: rounds of split, ask, prune (paper Sec. 4.3, Fig. 2).

:class:`RecursiveComparativeJudgment` runs the one RCJ loop (:func:`procompnav.core.rcj_driver.drive`)
with the strategy that ``rcj.policy`` names: ``"paper"`` (:mod:`procompnav.core.rcj_paper`, the
default; the authors' code's variant is the same strategy with their options) or ``"belief"``
(beyond the paper, :mod:`procompnav.core.rcj_belief`). TextNav (App. D) is a third strategy of the
same loop (:mod:`procompnav.core.textnav`). Decisions the paper leaves open, made by the paper
strategy and documented once:

* Budget exhausted, no attribute left, or ``max_rounds`` reached with |U| ≥ 2: a forced choice of
  the candidate of U most consistent with the collected facts (mean of s for Yes-facts and 1 − s
  for No-facts, one batched NLI call; ties and the no-fact case → smallest id), ``forced=True``.
  The authors' "previous answer on an unasked split" rule (authors' code §1.21, §8.2) is not used.
* No attribute from G_c: the proposer is asked once more on the whole pool U (for |G_c| = 1 the
  proposer itself returns distinctive properties); if that is empty too, the forced choice.
* The best attribute of G_c does not contrast (max contrast <= ``rcj.min_contrast``: G_r shares
  it, so the answer would prune nothing): each single candidate, in ascending id, is tried as the
  group (its distinctive attributes, as the authors' |G_c| = 1 prompt), the first usable split is
  asked (``attribute_source="distinctive"``); if none, the forced choice.
* A user answer with ``error`` set (or without a yes/no value) is recorded in its Round, is no
  fact, is not counted in NQ/RL (authors' code §4.3) and is never turned into Yes (unlike reference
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

from collections.abc import Callable, Sequence

from procompnav.core.config import RCJConfig
from procompnav.core.protocols import AttributeProposer, EntailmentModel, User
from procompnav.core.questions import HUMAN_QUESTION_TEMPLATE, QUESTION_TEMPLATE, make_question
from procompnav.core.rcj_belief import BeliefStrategy
from procompnav.core.rcj_driver import RCJResult, RCJStatus, RCJStrategy, candidate_similarity, drive
from procompnav.core.rcj_paper import PaperStrategy
from procompnav.core.types import Candidate, Fact, Round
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


class RecursiveComparativeJudgment:
    """Runs RCJ rounds on a candidate pool until a decision (paper Sec. 4.3; ``rcj.policy``).

    Args:
        config: the ``rcj`` config section.
        proposer: proposes attributes shared by a group's descriptions (paper App. J).
        entailment: the NLI model; may be ``None`` only with ``rcj.da_mode = "llm"`` (which ignores it).

    Raises:
        ConfigError: ``da_mode="nli"`` without an entailment model; ``policy="belief"`` with
            ``da_mode="llm"`` (the belief needs the NLI distribution).
    """

    def __init__(
        self,
        config: RCJConfig,
        proposer: AttributeProposer,
        entailment: EntailmentModel | None,
    ) -> None:
        if config.da_mode == "nli" and entailment is None:
            raise ConfigError("rcj.da_mode='nli' needs an entailment model; pass one or set rcj.da_mode=llm")
        if config.policy.name == "belief" and config.da_mode != "nli":
            raise ConfigError(
                "rcj.policy=belief needs rcj.da_mode=nli (its likelihoods come from the NLI model)"
            )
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
        prior_out: float | None = None,
        on_round: Callable[[Round], None] | None = None,
    ) -> RCJResult:
        """Run RCJ on ``candidates`` until a decision (bounded by ``rcj.max_rounds``).

        Args:
            candidates: the pool C (any order; ascending ids decide every tie).
            category: the target category c.
            user: answers the yes/no questions.
            facts: facts collected by earlier runs of this episode (used to pre-prune, or as
                evidence of the belief).
            questions_asked: valid questions already asked this episode (for the budget).
            prior_out: the belief policy's prior P(target not in the pool) for this run, e.g. from
                the agent's map (``agent.trigger = "early"``); ``None``: ``rcj.policy.prior_out``.
                The paper policy has no such hypothesis and ignores it.
            on_round: called with each round as soon as it is recorded (see ``rcj_driver.drive``).

        Returns:
            An :class:`RCJResult`.

        Raises:
            ValueError: duplicate candidate ids, or missing embeddings for the grouping.
            BackendError: a model back-end failed.
        """
        strategy: RCJStrategy
        if self.config.policy.name == "belief":
            assert self.entailment is not None
            strategy = BeliefStrategy(self.config, self.proposer, self.entailment, user, prior_out)
        else:
            strategy = PaperStrategy(self.config, self.proposer, self.entailment, user)
        return drive(strategy, candidates, category, self.config.max_rounds, facts, questions_asked, on_round)
