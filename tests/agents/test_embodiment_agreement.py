"""The explorer and the early trigger of an episode drive the very embodiment the simulator moves."""

from __future__ import annotations

import dataclasses

import pytest

from procompnav.agents.episode import run_episode
from procompnav.agents.models import build_models
from procompnav.config import load_config
from procompnav.sim.datasets import load_dataset


def test_episode_explorer_and_trigger_take_the_simulators_embodiment(tmp_path, monkeypatch):
    from procompnav.agents import trigger as trigger_mod
    from procompnav.navigation import explorer as explorer_mod
    from procompnav.sim.prochouse.simulator import ProcHouseSimulator

    cfg = load_config(
        None,
        ["sim.width=32", "sim.height=32", "sim.renderer=raycast", "sim.turn_angle=45", "sim.forward_step=0.3"]
        + ["agent.trigger=early", "rcj.policy=belief"],
    )
    seen: dict[str, object] = {}

    class SpyExplorer(explorer_mod.Explorer):
        def __init__(self, config, body, *args, **kwargs):
            seen["explorer_body"] = body
            super().__init__(config, body, *args, **kwargs)

    class SpyTrigger(trigger_mod.EarlyTrigger):
        def __init__(self, config, forward_step, *args, **kwargs):
            seen["trigger_step"] = forward_step
            super().__init__(config, forward_step, *args, **kwargs)

    monkeypatch.setattr(explorer_mod, "Explorer", SpyExplorer)
    monkeypatch.setattr(trigger_mod, "EarlyTrigger", SpyTrigger)
    ds = load_dataset("prochouse:val_seen?n=1", cache_dir=tmp_path)
    sim = ProcHouseSimulator(cfg.sim, scenes_dir=ds.scenes_dir)
    episode = dataclasses.replace(ds.episodes[0], max_steps=3)
    record = run_episode(cfg, episode, sim, build_models(cfg), seed=0)
    assert record.error is None
    assert seen["explorer_body"] is sim.embodiment is cfg.sim.embodiment
    assert sim.embodiment.turn_angle == 45.0
    assert seen["trigger_step"] == pytest.approx(0.3)
