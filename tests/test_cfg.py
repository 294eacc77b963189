import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

import pytest

from procompnav.cfg import (
    allowed_values,
    check_choice,
    check_range,
    from_dict,
    load_yaml,
    merge,
    one_of,
    override,
    positive,
    ranged,
    to_dict,
    validate,
    variant,
)
from procompnav.errors import ConfigError


@dataclass(frozen=True)
class Inner:
    tau: float = 0.9
    mode: str = "paper"
    sizes: tuple[int, ...] = (1, 2)
    radius: float | None = None

    def __post_init__(self):
        check_range("inner.tau", self.tau, 0.0, 1.0)
        check_choice("inner.mode", self.mode, ["paper", "reference"])


@dataclass(frozen=True)
class Outer:
    seed: int = 0
    inner: Inner = field(default_factory=Inner)


def test_from_dict_builds_nested_and_converts_lists():
    cfg = from_dict(Outer, {"seed": 3, "inner": {"tau": 1, "sizes": [4, 5]}})
    assert cfg.seed == 3 and cfg.inner.tau == 1.0 and isinstance(cfg.inner.tau, float)
    assert cfg.inner.sizes == (4, 5)


def test_unknown_field_names_the_path_and_known_fields():
    with pytest.raises(ConfigError, match=r"inner: unknown field\(s\) \['tauu'\].*known fields"):
        from_dict(Outer, {"inner": {"tauu": 0.5}})


def test_bad_value_names_field_and_range():
    with pytest.raises(ConfigError, match=r"inner.tau=1.5 is out of range; allowed: \[0.0, 1.0\]"):
        override(Outer(), ["inner.tau=1.5"])
    with pytest.raises(ConfigError, match="choose one of"):
        override(Outer(), ["inner.mode=other"])


def test_wrong_type_is_rejected():
    with pytest.raises(ConfigError, match="expected an integer"):
        from_dict(Outer, {"seed": "three"})
    with pytest.raises(ConfigError, match="expected a number"):
        from_dict(Outer, {"inner": {"tau": "high"}})


def test_override_parses_yaml_scalars_and_optional():
    cfg = override(Outer(), ["inner.radius=0.25", "seed=7"])
    assert cfg.inner.radius == 0.25 and cfg.seed == 7
    cfg = override(cfg, ["inner.radius=null"])
    assert cfg.inner.radius is None
    with pytest.raises(ConfigError, match="must look like"):
        override(cfg, ["inner.radius"])


def test_to_dict_round_trip():
    cfg = override(Outer(), {"inner.tau": 0.5})
    assert from_dict(Outer, to_dict(cfg)) == cfg


def test_load_yaml_extends_and_errors(tmp_path):
    (tmp_path / "base.yaml").write_text("inner:\n  tau: 0.5\n  mode: reference\n")
    (tmp_path / "child.yaml").write_text("extends: base.yaml\ninner:\n  tau: 0.7\n")
    data = load_yaml(tmp_path / "child.yaml")
    assert data == {"inner": {"tau": 0.7, "mode": "reference"}}
    (tmp_path / "bad.yaml").write_text("inner: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_yaml(tmp_path / "bad.yaml")
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_yaml(tmp_path / "missing.yaml")


def test_load_yaml_extends_a_list_in_order(tmp_path):
    (tmp_path / "a.yaml").write_text("inner:\n  tau: 0.5\n  mode: reference\n")
    (tmp_path / "b.yaml").write_text("inner:\n  tau: 0.6\n")
    (tmp_path / "c.yaml").write_text("extends: [a.yaml, b.yaml]\nseed: 2\n")
    assert load_yaml(tmp_path / "c.yaml") == {"inner": {"tau": 0.6, "mode": "reference"}, "seed": 2}


def test_a_user_yaml_extends_a_shipped_preset_by_name(tmp_path):
    from procompnav.config import load_config

    (tmp_path / "mine.yaml").write_text("extends: tau_0.7\nagent:\n  n_min: 6\n")
    cfg = load_config(str(tmp_path / "mine.yaml"))
    assert cfg.rcj.tau == load_config("tau_0.7").rcj.tau != load_config().rcj.tau
    assert cfg.agent.n_min == 6
    # a file next to the YAML wins over a preset of the same name
    (tmp_path / "tau_0.7").write_text("rcj:\n  tau: 0.55\n")
    assert load_yaml(tmp_path / "mine.yaml")["rcj"]["tau"] == 0.55
    (tmp_path / "other.yaml").write_text("extends: no_such_preset\n")
    with pytest.raises(ConfigError, match="neither a file next to it"):
        load_yaml(tmp_path / "other.yaml")


@dataclass(frozen=True)
class Declared:
    """A section whose allowed values are declared as field metadata."""

    rate: float = ranged(0.5, 0.0, 1.0)
    count: int = ranged(3, 1)
    step: float = positive(0.25)
    mode: str = one_of("paper", ("paper", "reference"))
    margin: float | None = ranged(None, 0.0, 0.5)
    label: str = "free"  # no metadata: not checked

    def __post_init__(self):
        validate(self, "sec")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rate": 1.5}, r"sec\.rate=1\.5 is out of range; allowed: \[0\.0, 1\.0\]"),
        ({"count": 0}, r"sec\.count=0 is out of range; allowed: \[1, inf\]"),
        ({"count": 2.0}, r"sec\.count=2\.0 must be an integer"),
        ({"count": True}, r"sec\.count=True must be an integer"),
        ({"step": 0.0}, r"sec\.step=0\.0 must be a positive number"),
        ({"step": float("nan")}, r"sec\.step=nan must be a positive number"),
        ({"rate": float("inf")}, r"sec\.rate=inf must be a finite number"),
        ({"mode": "other"}, r"sec\.mode='other' is not allowed; choose one of \['paper', 'reference'\]"),
        ({"margin": 0.6}, r"sec\.margin=0\.6 is out of range; allowed: \[0\.0, 0\.5\]"),
    ],
)
def test_declared_field_out_of_range_names_path_value_and_allowed(kwargs, message):
    with pytest.raises(ConfigError, match=f"^{message}"):
        Declared(**kwargs)


def test_declared_fields_accept_their_range_and_none_for_optional():
    cfg = Declared(rate=1.0, count=1, step=1e-3, mode="reference", margin=None)
    assert (cfg.rate, cfg.count, cfg.mode, cfg.margin) == (1.0, 1, "reference", None)
    assert Declared(margin=0.5).margin == 0.5


def test_allowed_values_describe_the_metadata():
    described = {f.name: allowed_values(f) for f in dataclasses.fields(Declared)}
    assert described == {
        "rate": "[0.0, 1.0]",
        "count": "[1, inf]",
        "step": "> 0",
        "mode": "one of ['paper', 'reference']",
        "margin": "[0.0, 0.5]",
        "label": "",
    }


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        (
            "exploration.loop_threshold=1.5",
            r"exploration\.loop_threshold=1\.5 is out of range; allowed: \[0\.0, 1\.0\]",
        ),
        ("sim.house.min_rooms=1", r"sim\.house\.min_rooms=1 is out of range; allowed: \[2, 20\]"),
        ("sim.habitat.hfov_deg=0", r"sim\.habitat\.hfov_deg=0\.0 is out of range"),
        (
            "rcj.grouping=nearest",
            r"rcj\.grouping='nearest' is not allowed; choose one of \['core_set', 'kmeans'\]",
        ),
        ("models.offline.image_grid=0", r"models\.offline\.image_grid=0 is out of range; allowed: \[1, 32\]"),
        ("sim.forward_step=0", r"sim\.forward_step=0\.0 must be a positive number"),
    ],
)
def test_run_config_fields_fail_with_their_dotted_path(assignment, message):
    from procompnav.config import load_config

    with pytest.raises(ConfigError, match=f"^{message}"):
        load_config(None, [assignment])


# --- variant sections: one of several dataclasses, chosen by name -----------------------------
@dataclass(frozen=True)
class Plain:
    name: ClassVar[str] = "plain"


@dataclass(frozen=True)
class Fancy:
    name: ClassVar[str] = "fancy"
    level: int = ranged(1, 0, 9)
    tone: str = "soft"

    def __post_init__(self):
        validate(self, "host.style")


@dataclass(frozen=True)
class Host:
    name: str = "host"  # an ordinary field called name: merged as any other
    style: Plain | Fancy = variant("plain", {"plain": Plain, "fancy": Fancy})

    def __post_init__(self):
        validate(self, "host")


def test_a_variant_is_chosen_by_name_and_holds_only_its_own_fields():
    assert Host().style == Plain() and Host(style="fancy").style == Fancy()
    assert to_dict(Host(style=Fancy(level=3))) == {
        "name": "host",
        "style": {"name": "fancy", "level": 3, "tone": "soft"},
    }
    assert to_dict(Host()) == {"name": "host", "style": {"name": "plain"}}
    assert from_dict(Host, {"style": "fancy"}).style == Fancy()
    assert from_dict(Host, {"style": {"name": "fancy", "level": 2}}).style == Fancy(level=2)
    assert from_dict(Host, to_dict(Host(style=Fancy(level=4)))) == Host(style=Fancy(level=4))
    with pytest.raises(
        ConfigError, match=r"^host.style='odd' is not allowed; choose one of \['plain', 'fancy'\]"
    ):
        Host(style="odd")
    with pytest.raises(ConfigError, match="set it first"):  # a field of a variant not chosen
        override(Host(), ["style.level=2"])
    with pytest.raises(ConfigError, match="host.style.level=12 is out of range"):
        override(Host(), ["style=fancy", "style.level=12"])
    assert allowed_values(dataclasses.fields(Host)[1]) == "one of ['plain', 'fancy']"


def test_variant_fields_merge_by_name():
    fancy = override(Host(), ["style=fancy", "style.level=3"])
    assert fancy.style == Fancy(level=3)
    assert override(Host(), ["style.level=3", "style=fancy"]).style == Fancy(level=3)  # either order
    assert override(fancy, ["style=fancy"]).style == Fancy(level=3)  # named again: fields kept
    assert override(fancy, ["style.tone=loud"]).style == Fancy(level=3, tone="loud")
    assert override(fancy, ["style=plain"]).style == Plain()  # another one: its fields dropped
    # the ordinary field "name" of a section is no variant name: the rest of the section stays
    assert override(fancy, ["name=other"]) == Host(name="other", style=Fancy(level=3))
    # YAML layers (presets) merge the same way with the class given
    layered = merge({"style": {"name": "fancy", "level": 5}}, {"style": {"tone": "loud"}}, Host)
    assert from_dict(Host, layered).style == Fancy(level=5, tone="loud")
    assert merge({"style": "fancy"}, {"style": {"level": 2}}, Host) == {
        "style": {"level": 2, "name": "fancy"}
    }
    assert merge({"style": {"name": "fancy", "level": 5}}, {"style": "plain"}, Host) == {"style": "plain"}


@dataclass(frozen=True)
class Custom:
    name: str  # a variant for every name outside the table (a plug-in path)


@dataclass(frozen=True)
class Plugged:
    style: Plain | Fancy | Custom = variant("plain", {"plain": Plain, "fancy": Fancy}, other=Custom)

    def __post_init__(self):
        validate(self, "plugged")


def test_a_variant_with_other_takes_any_other_name_as_it_is():
    mine = Plugged(style="my.mod:Thing")
    assert mine.style == Custom("my.mod:Thing")
    assert to_dict(mine) == {"style": {"name": "my.mod:Thing"}}
    assert from_dict(Plugged, to_dict(mine)) == mine
    assert override(Plugged(), ["style=x:Y"]).style == Custom("x:Y")
    assert override(mine, ["style=fancy", "style.level=2"]).style == Fancy(level=2)
    with pytest.raises(ConfigError, match=r"unknown field\(s\) \['level'\]"):
        override(mine, ["style.level=2"])  # a plug-in's variant has no settings
    assert (
        allowed_values(dataclasses.fields(Plugged)[0])
        == "one of ['plain', 'fancy'] or 'package.module:Class'"
    )
    with pytest.raises(TypeError, match="must have a field 'name'"):
        variant("plain", {"plain": Plain}, other=Inner)


def test_load_yaml_with_the_class_merges_extends_by_variant_name(tmp_path):
    (tmp_path / "base.yaml").write_text("style: fancy\n")
    (tmp_path / "child.yaml").write_text("extends: base.yaml\nstyle:\n  level: 2\n")
    assert load_yaml(tmp_path / "child.yaml", Host) == {"style": {"level": 2, "name": "fancy"}}
    assert from_dict(Host, load_yaml(tmp_path / "child.yaml", Host)).style == Fancy(level=2)
    assert load_yaml(tmp_path / "child.yaml") == {"style": {"level": 2}}  # no class: plain mappings
    (tmp_path / "other.yaml").write_text("extends: child.yaml\nstyle: plain\n")
    assert load_yaml(tmp_path / "other.yaml", Host) == {"style": "plain"}
