"""The early comparison trigger (agent.trigger = "early") on the agent's own map."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "navigation"))
from nav_synth import BoxSim, room_boxes  # noqa: E402

from procompnav.agents.config import AgentConfig, EarlyTriggerConfig, PaperTriggerConfig  # noqa: E402
from procompnav.agents.trigger import EarlyTrigger, in_pool_features, p_in_pool  # noqa: E402
from procompnav.config import load_config  # noqa: E402
from procompnav.core.embodiment import Embodiment
from procompnav.errors import ConfigError  # noqa: E402
from procompnav.navigation.config import ExplorationConfig  # noqa: E402
from procompnav.navigation.explorer import Explorer  # noqa: E402
from procompnav.sim.types import Action  # noqa: E402

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives

MAX_STEPS = 500
PAPER_TRIGGER_STEP = 400


def _explore(boxes, start, steps, candidate_from=10):
    """Explore a box world; feed the trigger two candidates from ``candidate_from`` on."""
    sim = BoxSim(boxes, width=48, height=48)  # small frames keep the test fast
    explorer = Explorer(ExplorationConfig(depth_stride=2), BODY)
    explorer.reset("chair")
    obs = sim.reset(*start)
    trigger = EarlyTrigger(EarlyTriggerConfig(), BODY.forward_step, in_pool_rule=False)
    for step in range(steps):
        explorer.observe(obs)
        cover = explorer.coverage()
        counted = 2 if step >= candidate_from else 0
        xy = [(start[0] + 0.5, start[1] + 0.5), (start[0] + 1.0, start[1])] if counted else []
        reason = trigger.reason(
            step, MAX_STEPS, counted, cover.explored_m2, cover.frontier_m, (obs.pose.x, obs.pose.y), xy
        )
        if reason is not None:
            return step, reason, cover
        obs = sim.step(explorer.explore() or Action.TURN_LEFT)
    return None, None, explorer.coverage()


def test_fires_on_a_fully_explored_small_house_before_the_paper_trigger_step():
    # two rooms (4 x 4 and 3 x 4 m) joined by a 1 m door
    boxes = room_boxes(7.1, 4.0, extra=[(4.0, 0.0, 0, 4.1, 1.5, 2.5), (4.0, 2.5, 0, 4.1, 4.0, 2.5)])
    step, reason, cover = _explore(boxes, (1.0, 1.0, 0.3), PAPER_TRIGGER_STEP)
    assert reason == "saturated"
    assert step is not None and step < PAPER_TRIGGER_STEP
    assert cover.explored_m2 > 0.8 * 7.0 * 4.0
    assert cover.frontier_m <= EarlyTriggerConfig().large_frontier_m


def test_never_fires_while_a_large_frontier_is_left():
    # a 20 x 20 m hall seen from its centre: the agent only turns, so the explored area stalls
    # while long frontiers remain
    boxes = room_boxes(20.0, 20.0)
    sim = BoxSim(boxes, width=48, height=48)  # small frames keep the test fast
    explorer = Explorer(ExplorationConfig(depth_stride=2), BODY)
    explorer.reset("chair")
    obs = sim.reset(10.0, 10.0, 0.0)
    trigger = EarlyTrigger(EarlyTriggerConfig(), BODY.forward_step, in_pool_rule=False)
    # past stale_steps + gain_window, when a stalled map alone would fire
    for step in range(160):
        explorer.observe(obs)
        cover = explorer.coverage()
        assert (
            trigger.reason(
                step,
                MAX_STEPS,
                2,
                cover.explored_m2,
                cover.frontier_m,
                (10.0, 10.0),
                [(10.5, 10.0), (9.5, 10.0)],
            )
            is None
        )
        obs = sim.step(Action.TURN_LEFT)
    assert cover.frontier_m > EarlyTriggerConfig().large_frontier_m


def test_saturation_needs_a_stale_pool_and_short_frontiers_or_a_stalled_map():
    cfg = EarlyTriggerConfig(stale_steps=100, max_frontier_m=4.0, min_area_gain_m2=2.0, gain_window=50)
    t = EarlyTrigger(cfg, BODY.forward_step, in_pool_rule=False)
    far = [(0.0, 0.0), (1.0, 0.0)]
    # the pool grows to 2 at step 50; short frontiers from the start: fires only 100 steps later
    fired = [s for s in range(0, 300) if t.reason(s, 10_000, 2 if s >= 50 else 1, 10.0, 1.0, (0, 0), far)]
    assert fired[0] == 150
    # long frontiers and a growing map: never
    t = EarlyTrigger(cfg, BODY.forward_step, in_pool_rule=False)
    assert not any(t.reason(s, 10_000, 2, 10.0 + s, 30.0, (0, 0), far) for s in range(400))
    # a stalled map with medium frontiers: fires once stale and the window is full
    t = EarlyTrigger(cfg, BODY.forward_step, in_pool_rule=False)
    fired = [s for s in range(400) if t.reason(s, 10_000, 2, 50.0, 10.0, (0, 0), far)]
    assert fired[0] == 100
    # a lone candidate never saturates (RCJ would pick it unquestioned), unless asked for
    t = EarlyTrigger(cfg, BODY.forward_step, in_pool_rule=False)
    assert not any(t.reason(s, 10_000, 1, 50.0, 0.0, (0, 0), far[:1]) for s in range(400))
    t = EarlyTrigger(
        dataclasses.replace(cfg, saturated_min_candidates=1), BODY.forward_step, in_pool_rule=False
    )
    assert [s for s in range(400) if t.reason(s, 10_000, 1, 50.0, 0.0, (0, 0), far[:1])][0] == 100
    # no candidate at all: nothing to compare
    t = EarlyTrigger(cfg, BODY.forward_step, in_pool_rule=False)
    assert not any(t.reason(s, 10_000, 0, 50.0, 0.0, (0, 0), []) for s in range(400))


def test_budget_rule_leaves_steps_to_reach_the_farthest_candidate():
    cfg = EarlyTriggerConfig(budget_margin_steps=30, detour_factor=1.5)
    t = EarlyTrigger(cfg, BODY.forward_step, in_pool_rule=False)
    # candidate 5 m away: 30 + 1.5 * 5 / 0.25 = 60 steps needed
    reasons = {s: t.reason(s, 500, 0, 10.0 + s, 30.0, (0.0, 0.0), [(3.0, 4.0)]) for s in range(500)}
    assert reasons[439] is None and reasons[440] == "budget"
    assert t.budget_low(440, 500, (0.0, 0.0), [(3.0, 4.0)])
    assert not t.budget_low(440, 500, (0.0, 0.0), [])


def test_paper_trigger_is_the_default_and_options_are_validated():
    assert AgentConfig().trigger.name == "paper"
    with pytest.raises(ConfigError, match="agent.trigger"):
        AgentConfig(trigger="sometimes")
    with pytest.raises(ConfigError, match="stale_steps"):
        EarlyTriggerConfig(stale_steps=-1)
    with pytest.raises(ConfigError, match="detour_factor"):
        EarlyTriggerConfig(detour_factor=0.5)


def test_the_trigger_notes_what_its_rules_read():
    t = EarlyTrigger(EarlyTriggerConfig(stale_steps=10), BODY.forward_step, in_pool_rule=False)
    for s in range(5):
        t.reason(s, 500, 1, 10.0 + s, 6.0, (0.0, 0.0), [(1.0, 0.0)])
    assert t.last == {
        "explored_m2": 14.0,
        "frontier_m": 6.0,
        "stale_steps": 4,
        "area_gain_m2": 4.0,
        "candidates": 1,
    }


# --- agent.trigger = "early": compare once the target is probably in the pool ------------------
def test_the_in_pool_estimate_grows_with_candidates_and_steps():
    early = EarlyTriggerConfig()
    w = early.in_pool_weights
    assert in_pool_features(3, 200, 50) == [1.0, math.log(3), 2.0, 0.5]
    assert p_in_pool(w, in_pool_features(1, 100, 0)) < p_in_pool(w, in_pool_features(3, 100, 0))
    assert p_in_pool(w, in_pool_features(1, 100, 0)) < p_in_pool(w, in_pool_features(1, 300, 0))
    assert (
        0.0 < p_in_pool(w, in_pool_features(1, 0, 0)) < 0.5 < p_in_pool(w, in_pool_features(5, 300, 0)) < 1.0
    )


def test_the_early_rule_fires_once_the_estimate_reaches_its_threshold():
    early = EarlyTriggerConfig(min_in_pool=0.6, min_candidates=2)
    t = EarlyTrigger(early, BODY.forward_step)
    fired = None
    for s in range(400):
        counted = 1 if s < 50 else 2
        why = t.reason(s, 10_000, counted, 30.0, 30.0, (0, 0), [(1.0, 0.0)] * counted)
        if why is not None:
            fired = (s, why)
            break
    assert fired is not None and fired[1] == "in_pool"
    assert not t.saturated  # 30 m of frontier left: the map does not say the pool is complete
    step = fired[0]
    assert step >= 50  # never on one candidate with min_candidates = 2
    assert t.last["p_in_pool"] >= 0.6
    assert p_in_pool(early.in_pool_weights, in_pool_features(2, step - 1, step - 1 - 50)) < 0.6
    # without the in_pool rule (TextNav episodes) there is no such rule and no estimate
    plain = EarlyTrigger(EarlyTriggerConfig(), BODY.forward_step, in_pool_rule=False)
    assert plain.reason(300, 10_000, 2, 30.0, 30.0, (0, 0), [(1.0, 0.0)] * 2) is None
    assert "p_in_pool" not in plain.last and plain.p_in_pool(300, 2) == 0.0


def test_early_trigger_options_are_validated():
    with pytest.raises(ConfigError, match="in_pool_weights needs 4"):
        EarlyTriggerConfig(in_pool_weights=(1.0, 2.0))
    with pytest.raises(ConfigError, match="min_in_pool"):
        EarlyTriggerConfig(min_in_pool=1.5)
    assert load_config("early_compare").agent.trigger.name == "early"


def test_the_trigger_is_a_section_chosen_by_name():
    # the paper's trigger has no fields of the early one: they exist only once it is chosen
    paper = load_config("paper")
    assert paper.agent.trigger == PaperTriggerConfig() and "min_in_pool" not in str(paper.to_dict())
    with pytest.raises(ConfigError, match="set it first"):
        load_config("paper", ["agent.trigger.min_in_pool=0.6"])
    chosen = load_config("paper", ["agent.trigger=early", "agent.trigger.min_in_pool=0.6"])
    assert chosen.agent.trigger == EarlyTriggerConfig(min_in_pool=0.6)
    assert chosen.to_dict()["agent"]["trigger"]["name"] == "early"
    # named again, it keeps its fields; another one drops them
    assert load_config("robust", ["agent.trigger=early"]).agent.trigger == load_config("robust").agent.trigger
    assert load_config("robust", ["agent.trigger=paper"]).agent.trigger == PaperTriggerConfig()
    with pytest.raises(ConfigError, match="agent.trigger='sometimes' is not allowed"):
        load_config("paper", ["agent.trigger=sometimes"])


def test_the_saturation_flag_holds_whichever_rule_fires():
    # the early trigger fires first, but the flag still says what the map shows (the agent then
    # keeps rcj.policy.prior_out instead of the estimate's prior)
    t = EarlyTrigger(EarlyTriggerConfig(min_in_pool=0.0, stale_steps=10), BODY.forward_step)
    reasons = [t.reason(s, 10_000, 2, 50.0, 1.0, (0, 0), [(1.0, 0.0)] * 2) for s in range(20)]
    assert set(reasons) == {"in_pool"}
    assert t.saturated  # stale for 19 steps, 1 m of frontier
    t.reason(20, 10_000, 3, 50.0, 1.0, (0, 0), [(1.0, 0.0)] * 3)  # the pool grew: not stale
    assert not t.saturated


def test_robust_carries_the_early_trigger_and_the_paper_trigger_is_one_line_away():
    robust = load_config("robust")
    assert robust.agent.trigger.name == "early" and robust.pool.verification.name == "verified"
    # early_compare is robust without the check, with the clean weights
    early = load_config("early_compare")
    assert early.pool.verification.name == "paper"
    assert early.agent.trigger.in_pool_weights == EarlyTriggerConfig().in_pool_weights
    assert robust.agent.trigger.in_pool_weights != early.agent.trigger.in_pool_weights
    # the early rules time the comparison for any pool agent and policy; only the belief policy
    # takes the estimate as its prior
    assert load_config("robust", ["agent.name=pooled"]).agent.trigger.name == "early"
    assert load_config("robust", ["rcj.policy=paper"]).rcj.policy.name == "paper"
    old = load_config("robust", ["agent.trigger=paper", "agent.name=pooled"])
    assert old.agent.trigger.name == "paper"
