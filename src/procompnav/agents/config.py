"""Configuration of the agent: which strategy runs, and when its stages switch (paper Sec. 5.1)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from procompnav import plugins
from procompnav.cfg import one_of, ranged, validate, variant
from procompnav.core.matching import AIUTA_MAX_QUESTIONS_PER_OBJECT
from procompnav.errors import ConfigError

__all__ = [
    "AGENT_NAMES",
    "TRIGGERS",
    "EarlyTriggerConfig",
    "PaperTriggerConfig",
    "IN_POOL_FEATURES",
    "POOLED_TIE_BREAKS",
    "SINGLE_VIEW_MODES",
    "ZERO_CANDIDATE_POLICIES",
    "AgentConfig",
]

# the strategies of the paper's Table 2 / App. A, all on the same perception and navigation: the
# names of the plug-in table procompnav.plugins.AGENTS (agent.name also takes "package.module:Class")
AGENT_NAMES = tuple(plugins.AGENTS)
# what the ProCompNav agent does when the RCJ trigger fires with an empty pool: the paper is silent;
# "keep_exploring" goes on until a candidate appears or the steps run out, "stop" is the authors'
# immediate STOP (authors' code §2.17, §8.10)
ZERO_CANDIDATE_POLICIES = ("keep_exploring", "stop")
# pooled matching tie-break among candidates sharing the top score (paper App. A: "an LLM is given
# their descriptions and asked to select"): "entailment" picks the candidate whose description best
# entails the collected facts, "reasoner" asks the matching reasoner's optional ``select`` (falls back
# to "entailment" when the back-end has none), "first" takes the lowest candidate id
POOLED_TIE_BREAKS = ("entailment", "reasoner", "first")
# how the AIUTA-style agent describes a new detection: "pool" = the pool's multi-view description of
# the candidate (it has one view when new), "single_view" = a description of that detection's frame
# alone (the original AIUTA, benchmarks doc §2 Self-Questioner)
SINGLE_VIEW_MODES = ("single_view", "pool")
# when the pool agents (procompnav, pooled) start comparing: "paper" = N_min or the trigger step
# (paper Sec. 5.1; plus trigger_on_exhausted); "early" = that, or as soon as the estimated
# P(target among the counted candidates) reaches agent.trigger.min_in_pool, or once more exploring is
# unlikely to add an instance, or when the step budget left is only enough to compare and drive
# there (agents/trigger.py; not in the paper, which names the fixed N_min as a limitation, Sec. 6),
# with rcj.policy = "belief" (the procompnav agent) comparing with that estimate as the belief's
# prior and re-exploring when the answers say the target is elsewhere; another policy or the
# pooled agent only takes its timing
TRIGGERS = ("paper", "early")


# what the early trigger's estimate of P(target in the counted pool) reads, in the order of
# agent.trigger.in_pool_weights (agents/trigger.py:in_pool_features computes them)
IN_POOL_FEATURES = ("bias", "log_counted", "step_per_100", "stale_per_100")


@dataclass(frozen=True)
class PaperTriggerConfig:
    """``agent.trigger = "paper"``: N_min, the trigger step or exhausted exploration (paper Sec. 5.1).

    Its settings are the ``agent`` fields (``n_min``, ``trigger_step``, ``trigger_on_exhausted``).
    """

    name: ClassVar[str] = "paper"


@dataclass(frozen=True)
class EarlyTriggerConfig:
    """``agent.trigger = "early"``: compare as soon as the target is probably in the pool (not in the paper).

    The pool stage's target usually joins long before the paper's trigger (development traces:
    median step ~130 against a comparison at step ~340), and the path walked meanwhile bounds SPL.
    The early trigger estimates P(target among the counted candidates) from what the agent reads
    (agents/trigger.py:in_pool_features), compares once it reaches ``min_in_pool``, and hands
    1 − the estimate to the belief policy as P(target not in the pool): the user's answers then
    decide between "one of these" and "elsewhere" (``rcj.policy.resume_probability``), and the
    agent explores on with the answers as facts when they point elsewhere.
    """

    name: ClassVar[str] = "early"

    # compare once the estimate reaches this (0.5: "more likely in the pool than not")
    min_in_pool: float = ranged(0.5, 0.0, 1.0)
    # ... with at least this many counted candidates
    min_candidates: int = ranged(1, 1, 100)
    # logistic weights of the estimate, in the order of IN_POOL_FEATURES (bias, log counted
    # candidates, step/100, steps since the counted pool grew/100); fit by scripts/fit_in_pool.py
    # on clean development traces (scripts/trigger_traces.py, prochouse:val_seen?n=150&seed=7 and
    # val_unseen?n=150&seed=7), never on evaluation episodes; refit for another detector, explorer
    # or world. The map's explored area and frontier length were tried as features and left out:
    # fit on one split, neither predicted the other better (held-out log-loss 0.532 / 0.478 with the
    # frontier, 0.553 / 0.485 with the area, against 0.534 / 0.480 with these four)
    in_pool_weights: tuple[float, ...] = (-1.509, 1.871, 0.344, -0.048)
    # when the belief policy stops without certainty (budget used, no question worth asking) while
    # P(target not in the pool) is at least this, explore on with the facts instead of a forced
    # choice; the forced choice comes when the steps left only suffice to reach the candidates
    # (the budget rule below) or nothing is left to explore. 1.0 = always accept the forced choice
    resume_forced_out: float = ranged(0.3, 0.0, 1.0)

    # --- the saturation rule (set from exploration traces of six val_unseen ProcHouse episodes:
    # explored area, frontier length and pool size per step; not from evaluation episodes) ---
    # it needs at least this many candidates. 2: RCJ selects a lone candidate without a question
    # (paper Sec. 4.3, |C| = 1), so comparing early on one bets the episode on an unchecked pick,
    # while an ambiguous query means several instances of the category exist (paper Sec. 1); on
    # the development traces (scripts/trigger_traces.py, val_seen?n=60&seed=7) firing on one
    # candidate lost the target from the pool in 1 of 8 episodes
    saturated_min_candidates: int = ranged(2, 1, 100)
    # ... and the counted pool must not have grown for this many steps (25 m of forward moves at
    # 0.25 m; in the traces a new instance rarely appeared after a longer lull)
    stale_steps: int = ranged(100, 0)
    # ... and either the frontiers left on the agent's own map are at most this long in total (m;
    # a house's doorways alone are ~1 m each, so 4 m is about the last rooms' boundaries) ...
    max_frontier_m: float = ranged(4.0, 0.0)
    # ... or the explored area grew by at most this much (m²) over the last `gain_window` steps
    # (mid-episode the traces grow 5-15 m² per 50 steps; late, explored houses 1-4 m²)
    min_area_gain_m2: float = ranged(2.0, 0.0)
    gain_window: int = ranged(50, 1)
    # ... but never with more frontier than this left (m): a stalled area with long frontiers is a
    # drive through explored rooms towards unexplored ones (mid-episode traces: 13-25 m)
    large_frontier_m: float = ranged(15.0, 0.0)
    # --- the step-budget rule: compare once the steps left are no more than what comparing and
    # reaching the farthest counted candidate needs: budget_margin_steps + detour_factor *
    # straight-line distance / the embodiment's forward step (questions take no steps, paper Sec. 3)
    budget_margin_steps: int = ranged(30, 0)
    # path length over straight line in a house with walls (assumption)
    detour_factor: float = ranged(1.5, 1.0, 10.0)

    def __post_init__(self) -> None:
        validate(self, "agent.trigger")
        if len(self.in_pool_weights) != len(IN_POOL_FEATURES):
            raise ConfigError(
                f"agent.trigger.in_pool_weights needs {len(IN_POOL_FEATURES)} numbers "
                f"({', '.join(IN_POOL_FEATURES)}), got {len(self.in_pool_weights)}"
            )


@dataclass(frozen=True)
class AgentConfig:
    """Which agent runs and when its stages switch (owner: ``procompnav.agents``).

    Defaults are the paper's; the authors' code behaviour is offered as options (reference doc §).
    """

    # one of AGENT_NAMES or your own "package.module:Class" (docs/extending.md); ablation presets
    # all run "procompnav" with rcj.*/pool.* changes
    name: str = "procompnav"
    # paper Sec. 5.1: RCJ starts once |C| >= N_min = 5 (App. H ablates 4 and 6)
    n_min: int = ranged(5, 1, 100)
    # the paper gives no TextNav N_min; the authors' launcher uses 3 (authors' code §0.4)
    n_min_textnav: int = ranged(3, 1, 100)
    # paper Sec. 5.1: "if it has not started by step 400 on CoIN or step 600 on TextNav, we start it"
    trigger_step: int = ranged(400, 0)
    trigger_step_textnav: int = ranged(600, 0)
    # authors' code §2.16: RCJ also starts when no frontier is left (paper silent; waiting idle until the
    # trigger step would only burn steps, so it is on by default)
    trigger_on_exhausted: bool = True
    # (the reference's 20-step maturity delay, §2.7, is pool.maturity_steps)
    # one of TRIGGERS and its settings: "paper" is the paper's rule, "early" adds its own rules
    trigger: PaperTriggerConfig | EarlyTriggerConfig = variant(
        "paper", {"paper": PaperTriggerConfig, "early": EarlyTriggerConfig}
    )
    zero_candidate_policy: str = one_of("keep_exploring", ZERO_CANDIDATE_POLICIES)
    # exploration counts as exhausted once Explorer.explore() returned None this many steps in a row
    # (the agent turns in place meanwhile: 12 x 30 deg = one full turn, paper App. E turn angle)
    exhausted_patience: int = ranged(12, 1, 1000)
    # AIUTA-style matching (authors' code §5.2, benchmarks doc §2): the Stop/Skip thresholds (7 / 5) are
    # core.matching constants; at most 4 questions per object; the best-scored object at step 400
    aiuta_questions_per_object: int = ranged(AIUTA_MAX_QUESTIONS_PER_OBJECT, 0, 100)
    aiuta_best_step: int = ranged(400, 0)
    aiuta_description: str = one_of("pool", SINGLE_VIEW_MODES)
    # pooled independent matching (paper App. A)
    pooled_tie_break: str = one_of("entailment", POOLED_TIE_BREAKS)
    # write each candidate's multi-view collage I_i as PNG under collage_dir (the human demo shows
    # their paths); off for evaluation speed
    write_collages: bool = False
    collage_dir: str = "collages"

    def __post_init__(self) -> None:
        plugins.check("agent", self.name, "agent.name")
        validate(self, "agent")
        _bool("agent.trigger_on_exhausted", self.trigger_on_exhausted)
        _bool("agent.write_collages", self.write_collages)
        if not isinstance(self.collage_dir, str) or not self.collage_dir:
            raise ConfigError(f"agent.collage_dir must be a non-empty path, got {self.collage_dir!r}")


def _bool(name: str, value: object) -> None:
    if not isinstance(value, bool):
        raise ConfigError(f"{name} must be true or false, got {value!r}")
