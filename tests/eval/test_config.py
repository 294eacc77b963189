import pytest

from procompnav.config import load_config
from procompnav.errors import ConfigError
from procompnav.eval.config import EXECUTION_FIELDS, EvalConfig


def test_defaults_are_valid():
    cfg = EvalConfig()
    assert cfg.workers == 1 and cfg.backend == "local" and cfg.fsync and cfg.step_bin == 100


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"workers": 0}, "eval.workers"),
        ({"workers": 1.5}, "eval.workers"),
        ({"backend": "slurm"}, "eval.backend"),
        ({"gpus_per_worker": -1.0}, "eval.gpus_per_worker"),
        ({"step_bin": 0}, "eval.step_bin"),
    ],
)
def test_bad_values_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        EvalConfig(**kwargs)


def test_overridable_from_the_command_line_syntax():
    cfg = load_config(None, ["eval.workers=4", "eval.backend=ray", "eval.write_maps=true"])
    assert (cfg.eval.workers, cfg.eval.backend, cfg.eval.write_maps) == (4, "ray", True)


def test_execution_fields_exist():
    assert set(EXECUTION_FIELDS) <= set(EvalConfig.__dataclass_fields__)


def test_report_only_fields_do_not_change_a_runs_identity():
    from procompnav.eval.rundir import run_identity

    def ident(*overrides):
        return run_identity(
            load_config(None, list(overrides)), "prochouse:val_seen", "procompnav", 0, None, None
        )

    assert ident("eval.step_bin=50", "eval.maps_limit=3", "eval.workers=2") == ident()
    assert ident("rcj.tau=0.5") != ident()  # what a run computes still counts
