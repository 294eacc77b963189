"""The factory hands each built-in model its own settings block (proposer options, CLIP model id)."""

from __future__ import annotations

import pytest

from procompnav.backends import ModelsConfig, RemoteSettings, factory, make_proposer, make_value_scorer
from procompnav.backends.remote.llm import LLMAttributeProposer, ProposerOptions
from procompnav.cfg import from_dict, override, to_dict
from procompnav.errors import ConfigError


class RecordingScorer:
    """Stands in for ``ITMValueScorer``: keeps the config it was built with (no weights)."""

    def __init__(self, cfg):
        self.cfg = cfg


@pytest.fixture
def recording_scorer(monkeypatch):
    real = factory.load_class

    def load(path, *seam):
        return RecordingScorer if path.endswith("hf.value:ITMValueScorer") else real(path, *seam)

    monkeypatch.setattr(factory, "load_class", load)


def test_proposer_options_reach_the_llm_proposer():
    pytest.importorskip("httpx")
    opts = ProposerOptions(do_not_use_line=True, at_most_line=True, max_attributes=7)
    p = make_proposer(ModelsConfig(proposer="llm", remote=RemoteSettings(proposer=opts)))
    assert isinstance(p, LLMAttributeProposer)
    assert p.options == opts
    assert make_proposer(ModelsConfig(proposer="llm")).options == ProposerOptions()  # paper wording


def test_proposer_options_are_settable_as_dotted_overrides():
    cfg = override(
        ModelsConfig(), ["remote.proposer.do_not_use_line=true", "remote.proposer.max_attributes=5"]
    )
    assert cfg.remote.proposer == ProposerOptions(do_not_use_line=True, max_attributes=5)
    assert from_dict(ModelsConfig, to_dict(cfg)) == cfg
    with pytest.raises(ConfigError):
        override(ModelsConfig(), ["remote.proposer.max_attributes=0"])


def test_clip_scorer_loads_its_own_model_id(recording_scorer):
    clip = make_value_scorer(ModelsConfig(value_scorer="clip"))
    assert clip.cfg.model == "openai/clip-vit-base-patch32" and clip.cfg.kind == "clip"
    itm = make_value_scorer(ModelsConfig(value_scorer="itm"))
    assert itm.cfg.model == "Salesforce/blip2-itm-vit-g" and itm.cfg.kind == "auto"
    # the shared settings (prompt, device) still come from remote.value_scorer
    cfg = override(
        ModelsConfig(value_scorer="clip"),
        ["remote.clip_model=/models/clip-large", "remote.value_scorer.device=cpu"],
    )
    clip = make_value_scorer(cfg)
    assert clip.cfg.model == "/models/clip-large" and clip.cfg.device == "cpu"
    with pytest.raises(ConfigError, match="clip_model"):
        RemoteSettings(clip_model="")


def test_value_scorer_clip_from_the_top_level_config(recording_scorer):
    from procompnav.config import load_config

    cfg = load_config("paper", ["models.value_scorer=clip"])
    assert make_value_scorer(cfg.models).cfg.model == "openai/clip-vit-base-patch32"
