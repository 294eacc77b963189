import pytest

from procompnav.cfg import from_dict, override
from procompnav.core.config import RCJConfig
from procompnav.errors import ConfigError


def test_defaults_are_the_papers():
    c = RCJConfig()
    assert c.tau == 0.9 and c.question_budget == 4 and c.refinement and c.refinement_mode == "paper"
    assert c.grouping == "core_set" and c.da_mode == "nli" and c.similarity == "text+image"
    assert c.kmeans_modality == "text" and c.max_attributes == 10 and c.pre_prune


@pytest.mark.parametrize(
    "field,value",
    [
        ("tau", 1.5),
        ("tau", -0.1),
        ("refinement", "yes"),
        ("refinement_mode", "both"),
        ("question_budget", -1),
        ("question_budget", 2.5),
        ("grouping", "dbscan"),
        ("kmeans_modality", "audio"),
        ("kmeans_n_init", 0),
        ("da_mode", "vlm"),
        ("max_attributes", 0),
        ("max_rounds", 0),
        ("max_same_attribute", 0),
        ("pre_prune", 1),
        ("pre_prune_empty_policy", "drop"),
        ("textnav_two_way_refinement", None),
        ("similarity", "image+text"),
        ("question_style", "long"),
        ("hypothesis_style", "object"),
    ],
)
def test_invalid_values_name_the_field(field, value):
    with pytest.raises(ConfigError, match=f"rcj.{field}"):
        RCJConfig(**{field: value})


def test_override_and_from_dict():
    c = override(RCJConfig(), ["refinement_mode=reference", "tau=0.7", "refinement=false"])
    assert (c.refinement_mode, c.tau, c.refinement) == ("reference", 0.7, False)
    assert from_dict(RCJConfig, {"grouping": "kmeans", "kmeans_modality": "image"}).grouping == "kmeans"
    with pytest.raises(ConfigError):
        from_dict(RCJConfig, {"nope": 1})


def test_hypothesis_style_selects_template():
    assert RCJConfig().hypothesis_template == "the {category} has the attribute {attribute}"
    assert (
        RCJConfig(hypothesis_style="instance").hypothesis_template == "the instance has attribute {attribute}"
    )
