"""Variants as types: a run's config holds the settings of the implementations it uses only.

A model seam's implementation brings its settings (``models.entailment: nli`` holds the NLI
model's), ``pool.verification: verified`` its evidence thresholds, and ``sim.habitat`` is there
exactly when habitat-sim plays; what is not chosen does not exist, and setting it is refused with
the name of the choice it belongs to.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from procompnav.backends.hf.config import NLIConfig
from procompnav.cfg import from_dict, to_dict
from procompnav.config import Config, load_config
from procompnav.errors import ConfigError
from procompnav.eval.fakes import FakeDataset
from procompnav.perception.config import VerificationConfig
from procompnav.sim.habitat.config import HabitatConfig

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

from config_fields import leaves  # noqa: E402

#: issue 29 item 4: the paper defaults' config has at most this many fields
MAX_DEFAULT_FIELDS = 250


def test_the_default_config_has_at_most_250_fields():
    fields = leaves(to_dict(Config()))
    assert len(fields) <= MAX_DEFAULT_FIELDS, f"{len(fields)} fields"
    # none of the unused implementations' settings is among them
    assert not [f for f in fields if f.startswith(("models.remote.nli", "sim.habitat."))]


def test_settings_of_an_unchosen_model_do_not_exist_and_are_refused():
    models = to_dict(Config())["models"]
    assert models["entailment"] == {"name": "offline"} and set(models["remote"]) == {"llm", "vlm"}
    with pytest.raises(ConfigError, match=r"those are fields of models\.entailment=nli: set it first"):
        load_config(None, ["models.entailment.batch_size=8"])
    with pytest.raises(ConfigError, match=r"fields of models\.detector=zero_shot: set it first"):
        load_config(None, ["models.detector.box_threshold=0.3"])
    # the old home of the settings is gone: models.remote holds the chat servers only, and a
    # config written before is told where each setting went
    with pytest.raises(ConfigError, match=r"models\.remote\.nli moved: set models\.entailment=nli"):
        load_config(None, ["models.remote.nli.batch_size=8"])
    with pytest.raises(ConfigError, match=r"models\.remote: unknown field\(s\) \['nothing'\]"):
        load_config(None, ["models.remote.nothing=1"])


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("models.remote.text_embedder.batch_size=8", "models.text_embedder=minilm"),
        ("models.remote.clip_model=ViT-B-32", "models.value_scorer=clip"),
        ("models.remote.proposer.do_not_use_line=true", "models.proposer=llm"),
        ("pool.verification.enabled=true", "pool.verification=verified"),
        ("exploration.approach_mode=reference", "exploration.approach=paper or reference"),
        ("exploration.reference_stop_radius=0.5", "exploration.approach=reference"),
        ("exploration.stop_radius=0.5", "exploration.approach.stop_radius"),
    ],
)
def test_a_path_that_moved_names_where_it_went(old, new):
    with pytest.raises(ConfigError) as err:
        load_config(None, [old])
    moved = str(err.value).split(" moved: ")[0]  # the path that moved: the key set, or a section above it
    assert old.split("=")[0].startswith(moved) and new in str(err.value)
    assert "docs/configuration.md" in str(err.value)


def test_the_chosen_implementation_round_trips_through_dicts_and_set():
    cfg = load_config(None, ["models.entailment=nli", "models.entailment.batch_size=8"])
    assert cfg.models.entailment == NLIConfig(batch_size=8)
    assert cfg.models.implementation("entailment") == "nli"
    assert to_dict(cfg)["models"]["entailment"]["name"] == "nli"
    assert from_dict(Config, to_dict(cfg)) == cfg
    # either order of naming and setting; naming another drops the settings
    assert load_config(None, ["models.entailment.batch_size=8", "models.entailment=nli"]) == cfg
    assert load_config("paper_models", ["models.entailment=offline"]).models.entailment.name == "offline"
    # a plug-in path is a variant too: its name and nothing else
    plug = load_config(None, ["models.entailment=examples.plugins.models:KeywordNLI"])
    assert plug.models.implementation("entailment") == "examples.plugins.models:KeywordNLI"
    assert to_dict(plug)["models"]["entailment"] == {"name": "examples.plugins.models:KeywordNLI"}
    assert from_dict(Config, to_dict(plug)) == plug
    with pytest.raises(ConfigError, match=r"unknown models\.entailment 'bogus'"):
        load_config(None, ["models.entailment=bogus"])


def _preset(path: Path, data: dict) -> str:
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return str(path)


def test_presets_merge_left_to_right_by_the_variant_they_name(tmp_path):
    nli = _preset(tmp_path / "nli.yaml", {"models": {"entailment": {"name": "nli", "batch_size": 8}}})
    more = _preset(tmp_path / "more.yaml", {"models": {"entailment": {"max_length": 256}}})
    off = _preset(tmp_path / "off.yaml", {"models": {"entailment": "offline"}})
    # fields without a name go to the variant named before; naming another drops its fields
    assert load_config(f"{nli}+{more}").models.entailment == NLIConfig(batch_size=8, max_length=256)
    assert load_config(f"{nli}+{off}").models.entailment.name == "offline"
    assert load_config(f"{off}+{nli}").models.entailment == NLIConfig(batch_size=8)
    # extends: merges the same way as +
    child = _preset(
        tmp_path / "child.yaml", {"extends": "nli.yaml", "models": {"entailment": {"max_length": 256}}}
    )
    assert load_config(child).models.entailment == NLIConfig(batch_size=8, max_length=256)
    # shipped presets: early_compare turns robust's verification off, verified_pool on again
    assert load_config("robust").pool.verification == VerificationConfig()
    assert load_config("robust+early_compare").pool.verification.name == "paper"
    assert load_config("early_compare+verified_pool").pool.verification == VerificationConfig()


def test_verification_settings_exist_only_when_verified():
    assert to_dict(Config())["pool"]["verification"] == {"name": "paper"}
    with pytest.raises(ConfigError, match=r"fields of pool\.verification=verified: set it first"):
        load_config(None, ["pool.verification.min_views=3"])
    cfg = load_config(None, ["pool.verification=verified", "pool.verification.min_views=3"])
    assert cfg.pool.verification == VerificationConfig(min_views=3)
    assert from_dict(Config, to_dict(cfg)) == cfg


@dataclass
class PlayedBy(FakeDataset):
    """A fake dataset that says which simulator plays it (as ``Dataset.plays`` does)."""

    simulator: str = "habitat"

    def plays(self, config: object = None) -> str:
        return self.simulator


@pytest.mark.parametrize("simulator", ["habitat", "prochouse"])
def test_a_run_holds_the_habitat_block_exactly_when_habitat_sim_plays(tmp_path, simulator):
    from procompnav.eval.fakes import fake_build_models, fake_run_episode
    from procompnav.eval.runner import evaluate

    cfg = load_config(None, ["sim.habitat.hfov_deg=79"]) if simulator == "prochouse" else Config()
    out = tmp_path / simulator
    evaluate(
        cfg,
        PlayedBy(n=1, simulator=simulator),
        "procompnav",
        out,
        episode_fn=fake_run_episode,
        models_fn=fake_build_models,
        progress=False,
    )
    written = yaml.safe_load((out / "config.yaml").read_text(encoding="utf-8"))["sim"]["habitat"]
    identity = json.loads((out / "run.json").read_text(encoding="utf-8"))["identity"]["config"]["sim"]
    if simulator == "habitat":  # the defaults, written out, where the config named none
        assert from_dict(HabitatConfig, written) == HabitatConfig() and identity["habitat"] == written
    else:  # ProcHouse reads none of it: a set block is dropped
        assert written is None and identity["habitat"] is None
