"""The paper_models presets: the paper's models (= ModelsConfig.paper()), user and habitat settings."""

from __future__ import annotations

from dataclasses import replace

from procompnav.backends import ModelsConfig
from procompnav.backends.remote.llm import ProposerOptions
from procompnav.config import load_config
from procompnav.sim.habitat.config import HabitatConfig


def test_paper_models_preset_is_the_paper_configuration():
    cfg = load_config("paper_models")
    assert cfg.models == ModelsConfig.paper()
    assert cfg.user.kind == "vlm"
    assert cfg.sim.habitat == HabitatConfig(hfov_deg=30.0, success_distance=1.0)
    paper = load_config("paper")
    # everything but the models, the user and the simulator is paper.yaml's
    assert replace(cfg, models=paper.models, user=paper.user, sim=paper.sim) == paper
    # the habitat block set explicitly is the one a habitat run of paper.yaml gets by default
    assert cfg.sim == paper.sim.for_simulator("habitat")


def test_reference_preset_adds_the_authors_code_behaviour():
    cfg = load_config("paper_models_reference")
    base, reference = load_config("paper_models"), load_config("reference_code")
    assert cfg.rcj == reference.rcj and cfg.agent == reference.agent and cfg.pool == reference.pool
    assert cfg.exploration == reference.exploration and cfg.exploration != base.exploration
    assert cfg.sim.hfov_deg == 79.0  # authors' code §3.11, ProcHouse too
    assert cfg.rcj != base.rcj
    assert cfg.models.image_embedder.pooling == "patch_flatten"
    assert cfg.models.proposer == ProposerOptions(do_not_use_line=True, at_most_line=True)
    assert cfg.sim.habitat.hfov_deg == 79.0 and cfg.sim.habitat.success_distance == 1.0
    expected_models = replace(
        ModelsConfig.paper(),
        image_embedder=replace(ModelsConfig.paper().image_embedder, pooling="patch_flatten"),
        proposer=ProposerOptions(do_not_use_line=True, at_most_line=True),
    )
    assert cfg.models == expected_models
    assert (
        replace(
            cfg,
            rcj=base.rcj,
            agent=base.agent,
            pool=base.pool,
            exploration=base.exploration,
            models=base.models,
            sim=base.sim,
        )
        == base
    )


def test_paper_models_preset_takes_overrides():
    cfg = load_config(
        "paper_models", ["models.remote.llm.base_url=http://gpu:8000/v1", "sim.habitat.hfov_deg=42"]
    )
    assert cfg.models.remote.llm.base_url == "http://gpu:8000/v1" and cfg.sim.habitat.hfov_deg == 42.0


def test_reference_code_preset_drives_like_the_authors_code():
    exp = load_config("reference_code").exploration
    assert exp.blacklist_permanent and exp.loop_count_rule == "reference"  # authors' code §3.7
    assert exp.rotation_strict and exp.rotation_occupancy == "non_navigable"  # authors' code §3.8
    assert exp.approach.name == "reference" and exp.approach.stop_radius == 0.75  # authors' code §3.10
    sim = load_config("reference_code").sim
    assert sim.hfov_deg == 79.0 and sim.habitat.hfov_deg == 79.0  # authors' code §3.11
    assert load_config("paper").sim.hfov_deg == 30.0  # the paper's 30° FOV stays the default
