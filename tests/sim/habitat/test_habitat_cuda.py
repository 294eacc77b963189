"""habitat-sim is told to skip CUDA where no CUDA device is usable, before it is imported (no habitat-sim needed).

Without it habitat-sim prints ``unable to find EGL device for CUDA device 0`` and exits the
process with status 1 when it starts its GL context: no exception, no record.
"""

from __future__ import annotations

import sys

import pytest

from procompnav.sim.habitat import cuda
from procompnav.sim.habitat.cuda import DISABLE_CUDA_ENV, cuda_device_usable, prepare_habitat_env

DRIVER = {"/proc/driver/nvidia/version", "/dev/nvidiactl", "/dev/nvidia0"}


def _probe(files=DRIVER, lib="libcuda.so.1"):
    return lambda env: cuda_device_usable(env, exists=files.__contains__, find_library=lambda name: lib)


@pytest.mark.parametrize(
    ("env", "files", "lib", "usable", "why"),
    [
        ({}, DRIVER, "libcuda.so.1", True, "libcuda found"),
        ({"CUDA_VISIBLE_DEVICES": "0"}, DRIVER, "libcuda.so.1", True, "found"),
        ({"CUDA_VISIBLE_DEVICES": ""}, DRIVER, "libcuda.so.1", False, "hides every CUDA device"),
        ({"CUDA_VISIBLE_DEVICES": "-1"}, DRIVER, "libcuda.so.1", False, "hides every CUDA device"),
        ({}, set(), "libcuda.so.1", False, "no NVIDIA driver (/proc/driver/nvidia/version is missing)"),
        ({}, DRIVER - {"/dev/nvidia0"}, "libcuda.so.1", False, "no GPU is present"),
        ({}, DRIVER, None, False, "libcuda"),
    ],
)
def test_cuda_device_usable(env, files, lib, usable, why):
    got, reason = cuda_device_usable(env, exists=files.__contains__, find_library=lambda name: lib)
    assert got is usable and why in reason


def test_no_cuda_sets_the_variable_and_says_why():
    env: dict[str, str] = {}
    decision = prepare_habitat_env(env, _probe(files=set()))
    assert env == {DISABLE_CUDA_ENV: "1"}
    assert not decision.cuda and decision.set_here
    assert "HSIM_DISABLE_CUDA_DEVICE=1 set: no NVIDIA driver" in decision.message


def test_a_usable_cuda_device_leaves_the_environment_alone():
    env: dict[str, str] = {}
    decision = prepare_habitat_env(env, _probe())
    assert env == {} and decision.cuda and not decision.set_here


@pytest.mark.parametrize("value", ["1", "0", ""])
def test_a_value_the_user_set_is_kept(value):
    # habitat-sim tests only that the variable is set: any value disables CUDA
    env = {DISABLE_CUDA_ENV: value}
    decision = prepare_habitat_env(env, _probe())
    assert env == {DISABLE_CUDA_ENV: value} and not decision.cuda and not decision.set_here
    assert "set in the environment" in decision.message


def test_the_variable_is_set_before_habitat_sim_is_imported(tmp_path, monkeypatch):
    # a stand-in habitat_sim package that records the variable while it is imported
    package = tmp_path / "habitat_sim"
    package.mkdir()
    (package / "__init__.py").write_text(
        f"import os\nSEEN = os.environ.get({DISABLE_CUDA_ENV!r})\n", encoding="utf-8"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "habitat_sim", raising=False)
    monkeypatch.setenv(DISABLE_CUDA_ENV, "x")
    monkeypatch.delenv(DISABLE_CUDA_ENV)  # unset now, and unset again after the test
    monkeypatch.setattr(cuda, "cuda_device_usable", lambda env: (False, "no NVIDIA driver (test)"))
    from procompnav.sim.habitat.adapter import import_habitat_sim

    module, decision = import_habitat_sim()
    assert module.SEEN == "1" and decision.set_here
