import pytest

from procompnav import errors


def test_tree():
    for name in [
        "ConfigError",
        "DependencyNotInstalled",
        "DatasetError",
        "BackendError",
        "SimulatorError",
        "EvaluationError",
    ]:
        assert issubclass(getattr(errors, name), errors.ProCompNavError)
    assert issubclass(errors.BackendTimeout, errors.BackendError)
    assert issubclass(errors.MalformedResponse, errors.BackendError)
    assert errors.MalformedResponse("bad", raw="xyz").raw == "xyz"


def test_require_package_gives_the_pip_command():
    with pytest.raises(errors.DependencyNotInstalled, match=r'pip install "procompnav\[models\]"'):
        errors.require_package("surely_not_a_module_xyz", "models", "the NLI model")
    assert errors.require_package("json", "models") is __import__("json")
