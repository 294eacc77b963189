import sys

import numpy as np
import pytest

from procompnav.backends import (
    IMPLEMENTATIONS,
    ModelsConfig,
    make_captioner,
    make_category_verifier,
    make_detector,
    make_entailment,
    make_image_embedder,
    make_models,
    make_proposer,
    make_reasoner,
    make_text_embedder,
    make_value_scorer,
    make_verifier,
    resolve,
    set_scene_all,
)
from procompnav.backends.factory import load_class
from procompnav.backends.protocols import (
    AttributeProposer,
    Captioner,
    CategoryVerifier,
    Detector,
    EntailmentModel,
    ImageEmbedder,
    MatchingReasoner,
    TextEmbedder,
    TextGoalVerifier,
)
from procompnav.cfg import from_dict, override, to_dict
from procompnav.errors import ConfigError, DependencyNotInstalled, UnknownPlugin
from procompnav.sim.scenegraph import SceneGraph


class EchoProposer:
    """A user's own proposer, built with no arguments."""

    def propose(self, descriptions, category, exclude):
        return [f"{category} thing"]


class SeededProposer(EchoProposer):
    def __init__(self, seed):
        self.seed = seed

    @classmethod
    def from_models_config(cls, cfg, seed):
        return cls(seed)


OWN = f"{__name__}:EchoProposer"


def test_every_offline_name_resolves_and_builds():
    cfg = ModelsConfig()
    built = {
        make_detector(cfg): Detector,
        make_captioner(cfg): Captioner,
        make_proposer(cfg): AttributeProposer,
        make_entailment(cfg): EntailmentModel,
        make_text_embedder(cfg): TextEmbedder,
        make_image_embedder(cfg): ImageEmbedder,
        make_reasoner(cfg): MatchingReasoner,
        make_verifier(cfg): TextGoalVerifier,
        make_category_verifier(cfg): CategoryVerifier,
    }
    for model, proto in built.items():
        assert isinstance(model, proto), (model, proto)
    assert make_value_scorer(cfg) is None
    t = (
        make_text_embedder(ModelsConfig(text_embedder="wordllama"))
        if "wordllama" in sys.modules or _has("wordllama")
        else None
    )
    assert t is None or t.embed(["a red box"]).shape == (1, 256)


def _has(mod):
    import importlib.util

    return importlib.util.find_spec(mod) is not None


def test_every_listed_path_names_a_module_and_class():
    for seam, names in IMPLEMENTATIONS.items():
        for name, path in names.items():
            assert resolve(seam, name) == path
            if path:
                module, _, cls = path.partition(":")
                assert module.startswith("procompnav.backends.") and cls[:1].isupper()


def test_every_listed_class_imports_without_building_it():
    # importing the real back-ends' modules must not need their extras (they import them when built)
    for seam, names in IMPLEMENTATIONS.items():
        for name, path in names.items():
            if path:
                assert isinstance(load_class(path), type), (seam, name, path)


def test_offline_settings_and_noise_reach_the_models():
    cfg = override(
        ModelsConfig(),
        [
            "seed=7",
            "noise.caption_omit_rate=0.25",
            "noise.entailment_flip_rate=0.1",
            "offline.detector_max_range_m=3.0",
            "offline.caption_attributes=[color]",
        ],
    )
    cap = make_captioner(cfg)
    assert cap.seed == 7 and cap.omit_rate == 0.25 and cap.attributes == ("color",)
    assert make_entailment(cfg).flip_rate == 0.1
    assert make_detector(cfg).max_range_m == 3.0
    assert make_captioner(cfg, seed=3).seed == 3
    assert (
        make_captioner(cfg, seed=np.random.default_rng(0)).seed
        == make_captioner(cfg, np.random.default_rng(0)).seed
    )


def test_unknown_names_are_rejected_with_the_allowed_list():
    with pytest.raises(ConfigError, match="ground_truth.*zero_shot"):
        ModelsConfig(detector="yolo")
    with pytest.raises(ConfigError, match="hashing"):
        ModelsConfig(text_embedder="bert")
    with pytest.raises(ConfigError, match="class path"):
        ModelsConfig(proposer="my module:Thing")
    with pytest.raises(UnknownPlugin, match="unknown model seam 'tokenizer'; choose one of .'detector'"):
        resolve("tokenizer", "offline")
    with pytest.raises(ConfigError):
        ModelsConfig(noise=from_dict(type(ModelsConfig().noise), {"caption_omit_rate": 1.5}))


def test_an_arbitrary_module_class_string_plugs_in():
    assert resolve("proposer", OWN) == OWN
    p = make_proposer(ModelsConfig(proposer=OWN))
    assert isinstance(p, EchoProposer) and p.propose([], "cabinet", []) == ["cabinet thing"]
    s = make_proposer(ModelsConfig(proposer=f"{__name__}:SeededProposer", seed=5))
    assert s.seed == 5
    with pytest.raises(ConfigError, match="no attribute"):
        make_proposer(ModelsConfig(proposer=f"{__name__}:Missing"))
    with pytest.raises(ConfigError, match="cannot import"):
        load_class("surely_not_a_module_xyz:Thing")


def test_a_module_in_the_working_directory_is_found_as_by_python_scripts(tmp_path, monkeypatch):
    # the procompnav console script does not put the working directory on sys.path
    (tmp_path / "my_models_for_test.py").write_text("class MyNLI:\n    pass\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    assert load_class("my_models_for_test:MyNLI").__name__ == "MyNLI"
    assert sys.path[-1] == str(tmp_path)  # appended: it never shadows an installed package
    with pytest.raises(ConfigError, match="cannot import"):
        load_class("not_here_either_xyz:Thing")


def test_a_missing_extra_fails_with_the_pip_hint(monkeypatch):
    # None in sys.modules makes "import torch" fail as if it were not installed (restored afterwards)
    for mod in ("torch", "transformers", "sentence_transformers", "httpx"):
        monkeypatch.setitem(sys.modules, mod, None)
    with pytest.raises(DependencyNotInstalled, match=r'pip install "procompnav\[models\]"'):
        make_entailment(ModelsConfig(entailment="nli"))
    with pytest.raises(DependencyNotInstalled, match=r"pip install"):
        make_proposer(ModelsConfig(proposer="llm"))
    with pytest.raises(DependencyNotInstalled, match=r"pip install"):
        make_text_embedder(ModelsConfig(text_embedder="minilm"))


def test_config_round_trips_through_dicts_and_paper_preset():
    cfg = ModelsConfig.paper()
    assert cfg.implementation("entailment") == "nli" and cfg.implementation("captioner") == "vlm"
    again = from_dict(ModelsConfig, to_dict(cfg))
    assert again == cfg
    assert cfg.detector.box_threshold == 0.35 and cfg.entailment.batch_size == 16


def test_make_models_and_set_scene_all():
    models = make_models(ModelsConfig())
    scene = SceneGraph("s", ())
    # detector, captioner and category check read ground truth; the text models never see the scene graph
    assert models.set_scene(scene) == 3
    assert set_scene_all([models.detector, models.detector, None, object()], scene) == 1
    partial = make_models(ModelsConfig(), seams=["entailment"])
    assert partial.detector is None and partial.entailment is not None
    with pytest.raises(ConfigError):
        make_models(ModelsConfig(), seams=["nope"])
