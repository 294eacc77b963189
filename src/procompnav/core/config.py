"""Configuration of Recursive Comparative Judgment (paper Sec. 4.3, App. D, F-H, Table 3)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from procompnav.cfg import check_range, one_of, ranged, validate, variant
from procompnav.core.entailment import HYPOTHESIS_TEMPLATE, PAPER_HYPOTHESIS_TEMPLATE
from procompnav.errors import ConfigError

__all__ = [
    "DA_MODES",
    "GROUPINGS",
    "HYPOTHESIS_STYLES",
    "KMEANS_MODALITIES",
    "BELIEF_LIKELIHOODS",
    "BeliefPolicy",
    "POLICIES",
    "PaperPolicy",
    "PRE_PRUNE_EMPTY_POLICIES",
    "QUESTION_STYLES",
    "REFINEMENT_MODES",
    "SIMILARITIES",
    "RCJConfig",
]

REFINEMENT_MODES = ("paper", "reference")
GROUPINGS = ("core_set", "kmeans")
KMEANS_MODALITIES = ("text", "image")
DA_MODES = ("nli", "llm")
PRE_PRUNE_EMPTY_POLICIES = ("need_more_candidates", "unpruned")
SIMILARITIES = ("text+image", "text", "image")
QUESTION_STYLES = ("template", "human")
HYPOTHESIS_STYLES = ("category", "instance")
POLICIES = ("paper", "belief")
BELIEF_LIKELIHOODS = ("nli3", "score")
BELIEF_NEUTRAL_MODES = ("fixed", "omission")


@dataclass(frozen=True)
class PaperPolicy:
    """``rcj.policy = "paper"``: the paper's RCJ (Sec. 4.3); its settings are the ``rcj`` fields."""

    name: ClassVar[str] = "paper"


@dataclass(frozen=True)
class BeliefPolicy:
    """``rcj.policy = "belief"``: RCJ with a belief over the pool (core/rcj_belief.py; not in the paper).

    None of these is from the paper; preset ``robust`` names each of them.
    """

    name: ClassVar[str] = "belief"

    # prior P(target not in the pool yet); the rest is spread uniformly over the candidates
    prior_out: float = ranged(0.1, 0.0, 0.99)
    # P(yes | target not in the pool): an unseen instance's attribute is a coin flip
    out_yes: float = ranged(0.5, 0.0, 1.0)
    # how P(target has a | candidate) comes from NLI: "nli3" = p(E) + neutral_yes * p(N) from
    # the softmax of the three logits (neutral = the description is silent = unknown, not "no");
    # "score" = the paper's s(d, a) = sigma(lE - max(lN, lC)) taken as that probability (ablation)
    likelihood: str = one_of("nli3", BELIEF_LIKELIHOODS)
    # P(target has a) when the description says nothing about a (NLI neutral). Bayes with a caption
    # recall of about 0.8 and an even prior P(has a) = 0.5 gives 0.2 * 0.5 / (0.2 * 0.5 + 0.5) ~ 0.17,
    # rounded to 0.2; 0.5 would read "silent" as no information at all, 0 as "no" (the paper's score)
    neutral_yes: float = ranged(0.2, 0.0, 1.0)
    # "fixed" = neutral_yes for every attribute; "omission" = Bayes per attribute a: a
    # description is silent on a fact the instance has with the captioner's omission rate w
    # (caption_omit_rate), so P(has a | silent) = w p / (w p + 1 - p), with p the share of
    # the category's instances that have a, estimated from the pool: the stated share corrected for
    # omissions, (sum_i P_i(E) + 0.5) / ((n + 1)(1 - w)), clipped to [0.01, 0.99]
    neutral_mode: str = one_of("fixed", BELIEF_NEUTRAL_MODES)
    # the captioner's omission rate w for neutral_mode = "omission": AMBER (Wang et al. 2023,
    # arXiv 2311.07397) generative task, GPT-4V's descriptions name 67.1 % of the annotated
    # objects (the same measurement as models.noise.caption_omit_rate of the realistic profile)
    caption_omit_rate: float = ranged(0.33, 0.0, 0.99)
    # user reliability: probability that an answer is wrong (0 = a perfect user)
    epsilon: float = ranged(0.05, 0.0, 0.49)
    # estimate the error rate from the answers: the belief is joint over (candidate, epsilon) with a
    # uniform prior over epsilon_grid; epsilon is then unused
    estimate_epsilon: bool = False
    # error rates the joint belief weighs when estimate_epsilon is on
    epsilon_grid: tuple[float, ...] = (0.01, 0.05, 0.1, 0.2)
    # answers to the same attribute in other words are not independent evidence (the candidate's
    # description is silent on all of them alike): skip attributes whose content words contain, or
    # are contained in, those of an attribute asked before ("a chair next to it" after "a pink chair
    # next to it")
    skip_overlapping: bool = True
    # stop and pick the top candidate once its probability reaches this
    stop_probability: float = ranged(0.8, 0.0, 1.0)
    # stop (and pick the top candidate) when no question's expected gain exceeds this, in bits
    min_gain: float = ranged(0.02, 0.0, 10.0)
    # candidates with the same description (after case and spacing) are one hypothesis for the
    # decision: no question can tell them apart (their NLI scores are equal), so the stop rule
    # compares their summed probability with stop_probability, and the choice is the most
    # probable of the group; false: each candidate on its own (asks on for a split nothing can make)
    group_identical: bool = False
    # resume pool construction (keeping the facts) once P(target not in the pool) reaches this
    resume_probability: float = ranged(0.5, 0.0, 1.0)
    # candidates below this probability take no part in grouping and proposals (they keep their
    # probability and can come back; nothing is pruned for good)
    active_min: float = ranged(0.02, 0.0, 1.0)
    # distinctive-attribute proposals for this many of the most probable candidates, per round
    single_proposals: int = ranged(3, 0, 100)
    # ask a confirmation when an answer contradicts strong evidence (within the question budget)
    confirm: bool = True
    # "strong evidence": the top candidate had at least this probability before the answer, and the
    # answer was less likely than not under it; the confirmation asks the same attribute again
    confirm_evidence: float = ranged(0.6, 0.0, 1.0)
    # a pending confirmation is asked only when it pays: when its expected gain is at least the best
    # new question's (the joint belief over epsilon prices a repeated question; false: always ask it)
    confirm_if_best: bool = False

    def __post_init__(self) -> None:
        validate(self, "rcj.policy")
        _check_bool("rcj.policy.estimate_epsilon", self.estimate_epsilon)
        if not self.epsilon_grid:
            raise ConfigError("rcj.policy.epsilon_grid must name at least one error rate, e.g. [0.05]")
        for eps in self.epsilon_grid:
            check_range("rcj.policy.epsilon_grid[]", eps, 0.0, 0.49)
        _check_bool("rcj.policy.skip_overlapping", self.skip_overlapping)
        _check_bool("rcj.policy.confirm", self.confirm)
        _check_bool("rcj.policy.group_identical", self.group_identical)
        _check_bool("rcj.policy.confirm_if_best", self.confirm_if_best)


@dataclass(frozen=True)
class RCJConfig:
    """Recursive Comparative Judgment settings (owner: ``procompnav.core``).

    Every default is the paper's setting; where the authors' code does something else, the
    code's behaviour is an option and the authors' code section (docs/authors-code.md) is cited.
    """

    # paper Sec. 4.3.3, App. G (0.9 best of 0.5, 0.7, 0.9); also the pre-pruning threshold (authors' code §1.26)
    tau: float = ranged(0.9, 0.0, 1.0)
    # paper Table 3 "w/o refinement", App. G "No refinement": False disables Sec. 4.3.3
    refinement: bool = True
    # refinement absorbs the whole G_r: "paper" keeps the degenerate split (Sec. 4.3.3-4.3.4);
    # "reference" tries the next attribute by contrast (authors' code §1.13-1.14)
    refinement_mode: str = one_of("paper", REFINEMENT_MODES)
    # yes/no questions per episode (paper Sec. 5.1: "question budget to 4 for CoIN following CoIN-Bench")
    question_budget: int = ranged(4, 0, 100)
    # paper Sec. 4.3.1 greedy-peeling core set; "kmeans" is the Table 3 "w/o similarity-based core set"
    grouping: str = one_of("core_set", GROUPINGS)
    # KMeans ablation embeddings: paper Table 3 says description text; the authors' launcher uses image
    # embeddings (authors' code §1.5)
    kmeans_modality: str = one_of("text", KMEANS_MODALITIES)
    kmeans_seed: int = ranged(42, 0)  # authors' code §1.5: random_state 42
    kmeans_n_init: int = ranged(10, 1, 1000)  # authors' code §1.5: n_init 10
    # paper Sec. 4.3.2 NLI-scored DA; "llm" is Table 3 "LLM-only DA (w/o NLI)" (see rcj.py for the rule)
    da_mode: str = one_of("nli", DA_MODES)
    # attributes kept per proposal: the authors' prompt asks for "at most 10" (authors' code §1.6), as
    # the AttributeProposer protocol does
    max_attributes: int = ranged(10, 1, 100)
    # bound on RCJ rounds per call, asked or not (authors' code §1.24: max depth 10); never loops endlessly
    max_rounds: int = ranged(10, 1, 1000)
    # how often one attribute may be asked per episode; the paper never repeats a question (asked
    # attributes are excluded from proposals); the authors' code allows 5 (authors' code §1.24)
    max_same_attribute: int = ranged(1, 1, 100)
    # a* whose contrast is <= this splits nothing: ask single candidates' distinctive attributes
    # (authors' code §1.6), else force a choice; -1 = always ask the argmax (Sec. 4.3.2 alone)
    min_contrast: float = ranged(1e-6, -1.0, 1.0)
    # paper Sec. 4.3.4: pre-prune an enlarged pool with the facts collected so far
    pre_prune: bool = True
    # pre-pruning removes every candidate (the paper is silent): "need_more_candidates" explores on;
    # "unpruned" compares the unpruned pool (authors' code §1.27)
    pre_prune_empty_policy: str = one_of("need_more_candidates", PRE_PRUNE_EMPTY_POLICIES)
    # TextNav (paper App. D) refines one way (G_r -> G_c); the authors' code also moves G_c members
    # with s < tau to G_r (authors' code §1.13)
    textnav_two_way_refinement: bool = False
    # TextNav: paper App. D verifies a sole remaining candidate; the authors' code selects it
    # without verification (authors' code §1.32) when this is False
    textnav_verify_single: bool = True
    # paper Sec. 4.3.1: S = 1/2 (text cosine + image cosine); "text"/"image" use one modality only
    similarity: str = one_of("text+image", SIMILARITIES)
    # Question.text sent to the user: the authors' yes/no template (authors' code §1.18) that the MLLM
    # user simulator reads, or a short sentence for a human (paper Fig. 5 style)
    question_style: str = one_of("template", QUESTION_STYLES)
    # NLI hypothesis: "category" = "the {c} has the attribute {a}" (authors' code, authors' code §1.10);
    # "instance" = the paper's "the instance has attribute {a}" (App. C)
    hypothesis_style: str = one_of("category", HYPOTHESIS_STYLES)

    # Which RCJ strategy runs CoIN episodes, and its own settings: "paper" (Sec. 4.3: split, ask,
    # prune for good) or "belief" (beyond the paper: a Bayesian belief over the pool, questions by
    # expected information gain, nothing pruned for good; core/rcj_belief.py; preset "robust").
    # TextNav (App. D) episodes always run their own strategy (rcj.textnav_* above).
    policy: PaperPolicy | BeliefPolicy = variant("paper", {"paper": PaperPolicy, "belief": BeliefPolicy})

    @property
    def hypothesis_template(self) -> str:
        """The hypothesis template that ``hypothesis_style`` selects."""
        return HYPOTHESIS_TEMPLATE if self.hypothesis_style == "category" else PAPER_HYPOTHESIS_TEMPLATE

    def __post_init__(self) -> None:
        validate(self, "rcj")
        _check_bool("rcj.refinement", self.refinement)
        _check_bool("rcj.pre_prune", self.pre_prune)
        _check_bool("rcj.textnav_two_way_refinement", self.textnav_two_way_refinement)
        _check_bool("rcj.textnav_verify_single", self.textnav_verify_single)


def _check_bool(name: str, value: object) -> None:
    if not isinstance(value, bool):
        raise ConfigError(f"{name} must be true or false, got {value!r}")
