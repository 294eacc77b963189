"""The belief policy of RCJ (``rcj.policy = "belief"``, preset ``robust``): beyond the paper.

The paper's RCJ (Sec. 4.3.4) prunes for good: one answer removes a group, and a description that
leaves out a fact the target has loses the target. This strategy keeps a probability for every
candidate plus one for "the target is not in the pool yet" (:mod:`procompnav.core.belief`):

* **Prior**: uniform over the candidates, ``rcj.policy.prior_out`` (or the caller's ``prior_out``,
  e.g. the early trigger's estimate from the map) on "not in the pool"; the facts of earlier runs
  of the episode are evidence, applied at the start of every run (the soft counterpart of the
  paper's pre-pruning).
* **Likelihood**: P(target has a | candidate) from the NLI distribution with entailment, neutral
  and contradiction kept apart (neutral = the description is silent = ``rcj.policy.neutral_yes``,
  or with ``neutral_mode = "omission"`` Bayes from the captioner's omission rate and the
  pool's share of a; not "no"); the user errs with probability ε (``rcj.policy.epsilon``, or
  estimated from the answers with ``rcj.policy.estimate_epsilon``). "Not in the pool" answers
  yes with ``out_yes``. Bayes update after every answer.
* **Questions**: the attributes the proposer offers for the core set of the likely candidates, for
  the whole likely set and for single likely candidates; the one with the largest expected
  information gain is asked.
* **Stop** (at each round's head, in this order): P(not in pool) >= ``resume_probability``
  -> ``"need_more_candidates"`` (the agent resumes exploration and calls again with the facts);
  the top candidate's probability (with ``group_identical``, its group of candidates with
  the same description, which no question can split) >= ``stop_probability`` ->
  ``"target_found"``; the budget used, or no question gains more than ``min_gain`` bits, or
  ``max_rounds`` -> ``"forced_choice"`` of the top candidate. Ties go to the smallest id.
* **Confirmation**: an answer that contradicts a top candidate held with at least
  ``confirm_evidence`` is asked once more (the same attribute; the user's errors are taken
  as independent), if the budget allows and, with ``confirm_if_best``, only if the repeat
  gains at least as much as the best new question.
* A user back-end failure ends the run with ``"user_error"`` and ``pool`` = the top candidate
  (the belief's choice); an unanswerable attribute is set aside, as in the paper strategy.

Every asked round records a :class:`~procompnav.core.types.BeliefTrace`: the belief before and
after, the expected gain of the question and of the runners-up.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence

import numpy as np

from procompnav.core.belief import (
    expected_information_gain,
    has_probability,
    marginal,
    neutral_from_omission,
    nli_probabilities,
    prior,
    update,
    yes_likelihood,
)
from procompnav.core.config import BeliefPolicy, RCJConfig
from procompnav.core.entailment import ENTAILMENT, logit_matrix
from procompnav.core.protocols import AttributeProposer, EntailmentModel, User
from procompnav.core.questions import make_question
from procompnav.core.rcj_driver import RCJResult, RCJStatus, RunState, ids_of, replace, with_answer
from procompnav.core.rcj_paper import core_group, excluded_attributes, propose_attributes
from procompnav.core.types import BeliefTrace, Fact, Round

__all__ = ["BeliefStrategy"]

logger = logging.getLogger(__name__)

_RUNNERS_UP = 3  # runners-up recorded per round (record size only; no effect on decisions)
# words that carry no content when attributes are compared for overlap (skip_overlapping)
_FILLER = frozenset({"a", "an", "the", "it", "its", "of", "is", "has", "have", "with", "and"})


def _words(text: str) -> list[str]:
    """The lower-case alphanumeric words of ``text``."""
    return "".join(ch if ch.isalnum() else " " for ch in text.lower()).split()


# A spatial relation said in other words is one word ("next to" = "beside"). The generic relation
# ("nearby", "near", "close to", "around") says less than any specific one (a chair next to it is a
# chair nearby), so it adds no word: "a pink chair nearby" repeats "a pink chair next to it", the
# more general form the proposer offers once the specific one was asked (its documented fallback).
_RELATION_PHRASES: tuple[tuple[tuple[str, ...], str], ...] = (
    (("on", "top", "of"), "on-top"),
    (("on", "top"), "on-top"),
    (("atop",), "on-top"),
    (("next", "to"), "next-to"),
    (("beside",), "next-to"),
    (("underneath",), "under"),
    (("beneath",), "under"),
    (("below",), "under"),
    (("close", "to"), ""),
    (("nearby",), ""),
    (("near",), ""),
    (("around",), ""),
)


def content_words(attribute: str) -> frozenset[str]:
    """The lower-case words of ``attribute`` without filler words, each relation as one word.

    A relation's synonyms are one word (``"next-to"`` for "next to" and "beside", ``"on-top"``,
    ``"under"``), and the generic relation ("nearby", "near", "close to", "around") none, since
    any specific relation implies it.

    Example:
        >>> sorted(content_words("A pink chair next to it"))
        ['chair', 'next-to', 'pink']
        >>> content_words("a pink chair nearby") <= content_words("a pink chair beside it")
        True
    """
    words = _words(attribute)
    out: list[str] = []
    i = 0
    while i < len(words):
        for phrase, word in _RELATION_PHRASES:
            if tuple(words[i : i + len(phrase)]) == phrase:
                i += len(phrase)
                if word:
                    out.append(word)
                break
        else:
            if words[i] not in _FILLER:
                out.append(words[i])
            i += 1
    return frozenset(out)


def overlaps(attribute: str, asked: Sequence[str]) -> bool:
    """Whether ``attribute``'s content words (:func:`content_words`) contain or are contained in an asked attribute's.

    Example:
        >>> overlaps("a pink tall chair nearby", ["a pink tall chair next to it"])
        True
        >>> overlaps("a pink tall chair on top of it", ["a pink tall chair next to it"])
        False
    """
    mine = content_words(attribute)
    return any(mine <= other or other <= mine for other in map(content_words, asked) if other and mine)


class BeliefStrategy:
    """RCJ with a Bayesian belief over the pool and questions by expected information gain.

    Args:
        config: the ``rcj`` section; ``rcj.policy`` is the belief policy's settings.
        proposer: proposes attributes for a group's descriptions (paper App. J).
        entailment: the NLI model (its full E/N/C distribution is used).
        user: answers the yes/no questions.
        prior_out: P(target not in the pool) before any evidence; ``None``: ``rcj.policy.prior_out``.
    """

    def __init__(
        self,
        config: RCJConfig,
        proposer: AttributeProposer,
        entailment: EntailmentModel,
        user: User,
        prior_out: float | None = None,
    ) -> None:
        if prior_out is not None and not 0.0 <= prior_out < 1.0:
            raise ValueError(f"prior_out must lie in [0, 1), got {prior_out}")
        if not isinstance(config.policy, BeliefPolicy):
            raise ValueError(f"BeliefStrategy needs rcj.policy=belief, got rcj.policy={config.policy.name}")
        policy = config.policy
        self.config = config
        self.policy = policy
        self.prior_out = policy.prior_out if prior_out is None else float(prior_out)
        self.proposer = proposer
        self.entailment = entailment
        self.user = user
        grid = policy.epsilon_grid if policy.estimate_epsilon else (policy.epsilon,)
        self.epsilons = np.asarray(grid, dtype=np.float64)
        self.logits: dict[str, np.ndarray] = {}  # attribute -> (n, 3) NLI logits on the run's candidates
        self.belief = prior(0, policy.prior_out, len(self.epsilons))
        self.confirm: str | None = None  # attribute to ask again in the next round
        self.confirmed: set[str] = set()
        self.groups = np.zeros(1, dtype=np.int64)  # decision class of each hypothesis (see begin)

    # -- the driver's steps -------------------------------------------------------------------

    def prepare(self, run: RunState) -> None:
        """Nothing to set up: the facts are the caller's."""

    def begin(self, run: RunState) -> RCJResult | None:
        """The prior over the pool, updated with the facts of earlier runs."""
        self.belief = prior(len(run.cands), self.prior_out, len(self.epsilons))
        self.groups = self._decision_classes(run)
        self._score(run, [f.attribute for f in run.facts])
        for fact in run.facts:
            self.belief = update(self.belief, self._p_yes(fact.attribute), fact.answer)
        return None

    def round(self, run: RunState) -> RCJResult | None:
        """Decide, or ask the most informative question and update the belief."""
        cfg = self.config
        # a pending confirmation comes first: the answer it checks may be what moved the belief
        if self.confirm is None or run.asked >= cfg.question_budget:
            self.confirm = None
            decided = self._decide(run)
            if decided is not None:
                return decided
        active = self._active(run)
        before = self.belief
        if self.confirm is not None and self.policy.confirm_if_best:
            # the confirmation competes with the new questions on expected gain
            attrs, sources = self._proposals(run, active)
            best_new = max((self._gain(a) for a in attrs), default=0.0)
            if self._gain(self.confirm) < best_new:
                self.confirm = None
                decided = self._decide(run)
                if decided is not None:
                    return decided
        if self.confirm is not None:
            attribute, kind, source = self.confirm, "confirmation", "confirmation"
            gain = self._gain(attribute)
            self.confirmed.add(attribute.strip().lower())
            self.confirm = None
            attrs, ranked = [attribute], [(attribute, gain)]
        else:
            attrs, sources = self._proposals(run, active)
            ranked = [(a, self._gain(a)) for a in attrs]
            ranked.sort(key=lambda ag: -ag[1])  # stable: proposal order breaks ties
            if not ranked or ranked[0][1] <= self.policy.min_gain:
                best = ranked[0][1] if ranked else 0.0
                run.rounds.append(self._stop_round(run, active, attrs, best, ranked))
                return self._top(
                    run, "forced_choice", f"no question gains more than {self.policy.min_gain} bits"
                )
            attribute, kind = ranked[0][0], "info_gain"
            gain = dict(ranked)[attribute]
            source = sources[attribute]
        p_yes = self._p_yes(attribute)
        has = self._has(attribute)
        question = make_question(run.category, attribute, cfg.question_style)
        answer = self.user.answer(question)
        rnd = Round(
            pool=ids_of(run.ids, range(len(run.cands))),
            core=ids_of(run.ids, [i for i in active if has[i] >= 0.5]),
            remainder=ids_of(run.ids, [i for i in active if has[i] < 0.5]),
            attributes=tuple(attrs),
            chosen_attribute=attribute,
            scores={run.ids[i]: float(has[i]) for i in range(len(run.cands))},
            question=question.text,
            attribute_source=source,
            note="confirmation: the answer contradicted strong evidence" if kind == "confirmation" else "",
        )
        rnd = with_answer(rnd, answer)
        runners = tuple((a, float(g)) for a, g in ranked if a != attribute)[:_RUNNERS_UP]
        trace = BeliefTrace(
            before=self._readable(run, before),
            after=self._readable(run, before),
            gain=float(gain),
            runners_up=runners,
            epsilon=self._epsilon(),
            kind=kind,
        )
        if answer.error is not None and answer.unanswerable:
            run.rounds.append(replace(rnd, note=f"unanswerable, set aside: {answer.error}", belief=trace))
            run.unanswerable.append(attribute.strip().lower())
            return None
        if rnd.answer_error is not None:  # with_answer applied core.types.answer_problem
            run.rounds.append(replace(rnd, belief=trace))
            top = self._top_position(run)
            self._report(run)
            return run.result("user_error", None, [top], f"user gave no yes/no answer: {rnd.answer_error}")
        assert answer.value is not None  # a valid yes/no answer (answer_problem) has a value
        run.asked += 1
        run.tokens += answer.tokens
        run.facts.append(Fact(attribute, answer.value))
        p_answer = float((before * (p_yes if answer.value else 1.0 - p_yes)).sum())
        top_before = self._top_position(run)
        m_before = marginal(before)
        self.belief = update(before, p_yes, answer.value)
        trace = dataclasses.replace(
            trace, after=self._readable(run, self.belief), answer_probability=p_answer
        )
        run.rounds.append(replace(rnd, pruned_pool=ids_of(run.ids, self._active(run)), belief=trace))
        logger.debug("belief round: asked %r -> %s (gain %.3f bits)", attribute, answer.value, gain)
        if self.policy.confirm and kind != "confirmation":
            contradicted = self._p_answer_given(top_before, p_yes, answer.value) < 0.5
            strong = m_before[top_before] >= self.policy.confirm_evidence
            if contradicted and strong and attribute.strip().lower() not in self.confirmed:
                self.confirm = attribute
        return None

    def finish(self, run: RunState) -> RCJResult:
        """``max_rounds`` reached: decide on the belief."""
        decided = self._decide(run, budget=False)
        return decided or self._top(run, "forced_choice", "max_rounds reached")

    # -- decisions -----------------------------------------------------------------------------

    def _decide(self, run: RunState, budget: bool = True) -> RCJResult | None:
        cfg = self.config
        m = marginal(self.belief)
        n = len(run.cands)
        if m[n] >= self.policy.resume_probability:
            self._report(run)
            reason = f"P(target not in the pool) = {m[n]:.2f} >= {self.policy.resume_probability}"
            return run.result("need_more_candidates", None, self._active(run), reason)
        top = self._top_position(run)
        p_top = float(m[: n + 1][self.groups == self.groups[top]].sum())
        if p_top >= self.policy.stop_probability:
            same = int((self.groups[:n] == self.groups[top]).sum())
            what = (
                f"candidate {run.ids[top]}"
                if same == 1
                else f"candidate {run.ids[top]} and its {same - 1} twin(s)"
            )
            return self._top(run, "target_found", f"P({what}) = {p_top:.2f}")
        if budget and run.asked >= cfg.question_budget:
            return self._top(run, "forced_choice", "question budget exhausted")
        return None

    def _top(self, run: RunState, status: RCJStatus, reason: str) -> RCJResult:
        top = self._top_position(run)
        self._report(run)
        return run.result(status, run.ids[top], self._active(run), reason, forced=status == "forced_choice")

    def _top_position(self, run: RunState) -> int:
        """The most probable candidate (first = smallest id among ties), of the most probable group."""
        n = len(run.cands)
        m = marginal(self.belief)[:n]
        if not self.policy.group_identical:
            return int(np.argmax(m))
        mass = np.bincount(self.groups[:n], weights=m)[self.groups[:n]]
        return int(min(range(n), key=lambda i: (-round(float(mass[i]), 12), -float(m[i]), i)))

    def _decision_classes(self, run: RunState) -> np.ndarray:
        """Decision class of each hypothesis: twins (same description) share one when grouped."""
        n = len(run.cands)
        if not self.policy.group_identical:
            return np.arange(n + 1)
        first: dict[str, int] = {}
        classes = [
            first.setdefault(" ".join((c.description or "").lower().split()), i)
            for i, c in enumerate(run.cands)
        ]
        return np.asarray([*classes, n], dtype=np.int64)

    def _active(self, run: RunState) -> list[int]:
        """Candidates with at least ``active_min`` probability (all of them if none has)."""
        m = marginal(self.belief)[: len(run.cands)]
        active = [i for i in range(len(run.cands)) if m[i] >= self.policy.active_min]
        return active or list(range(len(run.cands)))

    # -- questions -----------------------------------------------------------------------------

    def _proposals(self, run: RunState, active: list[int]) -> tuple[list[str], dict[str, str]]:
        """Attributes for the core set, the whole likely set and the likeliest single candidates."""
        cfg = self.config
        exclude = excluded_attributes(cfg, run)
        asked = [f.attribute for f in run.facts]
        m = marginal(self.belief)
        groups: list[tuple[list[int], str]] = []
        if len(active) >= 2:
            core = core_group(cfg, run.cands, active)
            groups.append((core, "core"))
            if len(core) < len(active):
                groups.append((active, "pool"))
        by_belief = sorted(active, key=lambda i: (-m[i], run.ids[i]))
        groups += [([i], "distinctive") for i in by_belief[: self.policy.single_proposals]]
        attrs: list[str] = []
        sources: dict[str, str] = {}
        seen: set[str] = set()
        done: list[list[int]] = []
        for group, source in groups:
            if group in done:
                continue
            done.append(group)
            for a in propose_attributes(cfg, self.proposer, run.cands, group, run.category, exclude):
                if self.policy.skip_overlapping and overlaps(a, asked):
                    continue
                if a.strip().lower() not in seen:
                    seen.add(a.strip().lower())
                    attrs.append(a)
                    sources[a] = source
        self._score(run, attrs)
        return attrs, sources

    # -- likelihoods ---------------------------------------------------------------------------

    def _score(self, run: RunState, attrs: Sequence[str]) -> None:
        """NLI logits of the attributes not scored yet, on every candidate: one batched call."""
        new = list(dict.fromkeys(a for a in attrs if a not in self.logits))
        if not new or not run.cands:
            return
        descs = [c.description for c in run.cands]
        tensor = logit_matrix(self.entailment, descs, new, run.category, self.config.hypothesis_template)
        for a, row in zip(new, tensor, strict=True):
            self.logits[a] = row

    def _has(self, attribute: str) -> np.ndarray:
        """P(target has ``attribute`` | candidate i), shape (n,)."""
        logits = self.logits[attribute]
        neutral = self.policy.neutral_yes
        if self.policy.neutral_mode == "omission":
            neutral = neutral_from_omission(
                nli_probabilities(logits)[:, ENTAILMENT], self.policy.caption_omit_rate
            )
        return has_probability(logits, self.policy.likelihood, neutral)

    def _p_yes(self, attribute: str) -> np.ndarray:
        """P(yes | hypothesis, ε), shape (n + 1, K); the last row is "not in the pool"."""
        has = np.append(self._has(attribute), self.policy.out_yes)
        return yes_likelihood(has, self.epsilons)

    def _gain(self, attribute: str) -> float:
        """Expected information gain of asking ``attribute`` now, in bits."""
        return expected_information_gain(self.belief, self._p_yes(attribute))

    def _p_answer_given(self, position: int, p_yes: np.ndarray, answer: bool) -> float:
        """P(answer | candidate ``position``), ε marginalised under the current belief of that row."""
        row = self.belief[position]
        weights = row / row.sum() if row.sum() > 0 else np.full(len(row), 1.0 / len(row))
        p = float((weights * p_yes[position]).sum())
        return p if answer else 1.0 - p

    def _epsilon(self) -> float:
        """The error rate in use: posterior mean over the grid (the fixed ε when not estimated)."""
        per_eps = self.belief.sum(axis=0)
        total = float(per_eps.sum())
        return float((per_eps * self.epsilons).sum() / total) if total > 0 else float(self.epsilons.mean())

    # -- the record ----------------------------------------------------------------------------

    def _readable(self, run: RunState, belief: np.ndarray) -> dict[str, float]:
        m = marginal(belief)
        out = {str(run.ids[i]): float(m[i]) for i in range(len(run.cands))}
        out["out"] = float(m[len(run.cands)])
        return out

    def _report(self, run: RunState) -> None:
        run.belief = self._readable(run, self.belief)

    def _stop_round(
        self,
        run: RunState,
        active: list[int],
        attrs: list[str],
        best: float,
        ranked: list[tuple[str, float]],
        note: str = "",
    ) -> Round:
        now = self._readable(run, self.belief)
        return Round(
            pool=ids_of(run.ids, range(len(run.cands))),
            core=(),
            remainder=(),
            attributes=tuple(attrs),
            pruned_pool=ids_of(run.ids, active),
            note=note or ("no question worth asking" if attrs else "no attribute proposed"),
            belief=BeliefTrace(
                before=now,
                after=now,
                gain=float(best),
                runners_up=tuple((a, float(g)) for a, g in ranked[:_RUNNERS_UP]),
                epsilon=self._epsilon(),
                kind="stop",
            ),
        )
