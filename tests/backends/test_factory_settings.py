"""The factory hands each built-in model its own settings block (proposer options, CLIP model id)."""

from __future__ import annotations

import pytest

from procompnav.backends import ModelsConfig, factory, make_proposer, make_value_scorer
from procompnav.backends.hf.config import ClipScorerConfig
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
    p = make_proposer(ModelsConfig(proposer=opts))
    assert isinstance(p, LLMAttributeProposer)
    assert p.options == opts
    assert make_proposer(ModelsConfig(proposer="llm")).options == ProposerOptions()  # paper wording


def test_proposer_options_are_settable_as_dotted_overrides():
    cfg = override(
        ModelsConfig(), ["proposer=llm", "proposer.do_not_use_line=true", "proposer.max_attributes=5"]
    )
    assert cfg.proposer == ProposerOptions(do_not_use_line=True, max_attributes=5)
    assert from_dict(ModelsConfig, to_dict(cfg)) == cfg
    with pytest.raises(ConfigError):
        override(ModelsConfig(), ["proposer=llm", "proposer.max_attributes=0"])
    # the options of the llm proposer exist only when it is chosen
    with pytest.raises(ConfigError, match=r"fields of proposer=llm: set it first"):
        override(ModelsConfig(), ["proposer.max_attributes=5"])


def test_clip_scorer_loads_its_own_model_id(recording_scorer):
    clip = make_value_scorer(ModelsConfig(value_scorer="clip"))
    assert clip.cfg.model == "openai/clip-vit-base-patch32" and clip.cfg.kind == "clip"
    itm = make_value_scorer(ModelsConfig(value_scorer="itm"))
    assert itm.cfg.model == "Salesforce/blip2-itm-vit-g" and itm.cfg.kind == "auto"
    # its own model id, prompt and device come with value_scorer=clip
    cfg = override(
        ModelsConfig(value_scorer="clip"),
        ["value_scorer.model=/models/clip-large", "value_scorer.device=cpu"],
    )
    clip = make_value_scorer(cfg)
    assert clip.cfg.model == "/models/clip-large" and clip.cfg.device == "cpu" and clip.cfg.kind == "clip"
    with pytest.raises(ConfigError, match="model"):
        ClipScorerConfig(model="")


def test_value_scorer_clip_from_the_top_level_config(recording_scorer):
    from procompnav.config import load_config

    cfg = load_config("paper", ["models.value_scorer=clip"])
    assert make_value_scorer(cfg.models).cfg.model == "openai/clip-vit-base-patch32"
