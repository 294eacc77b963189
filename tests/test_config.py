import pytest

from procompnav.config import Config, available_presets, load_config
from procompnav.errors import ConfigError

TABLE3_AND_APPENDIX = [
    "paper",
    "tau_none",
    "tau_0.5",
    "tau_0.7",
    "tau_0.9",
    "nmin_4",
    "nmin_5",
    "nmin_6",
    "single_view",
    "llm_only_da",
    "kmeans",
    "no_refinement",
]


def test_every_paper_preset_is_shipped():
    assert set(TABLE3_AND_APPENDIX) <= set(available_presets())


@pytest.mark.parametrize("name", sorted(available_presets()))
def test_every_preset_loads(name):
    cfg = load_config(name)
    assert isinstance(cfg, Config)


def test_presets_change_what_they_say():
    assert load_config("tau_0.7").rcj.tau == 0.7
    assert load_config("nmin_6").agent.n_min == 6
    assert load_config("tau_none").rcj.refinement is False
    assert load_config("single_view").pool.multi_view is False
    assert load_config("kmeans").rcj.grouping == "kmeans"
    assert load_config("llm_only_da").rcj.da_mode == "llm"


def test_paper_defaults_match_the_paper():
    cfg = load_config()
    assert cfg.rcj.tau == 0.9 and cfg.rcj.question_budget == 4
    assert cfg.agent.n_min == 5 and cfg.agent.trigger_step == 400
    assert load_config("paper") == cfg


def test_unknown_preset_lists_available():
    with pytest.raises(ConfigError, match="unknown preset 'nope'; available"):
        load_config("nope")


def test_override_by_dotted_path():
    cfg = load_config("paper", ["rcj.tau=0.5", "seed=3"])
    assert cfg.rcj.tau == 0.5 and cfg.seed == 3
    with pytest.raises(ConfigError, match="rcj.tau"):
        load_config(overrides=["rcj.tau=-1"])
