"""habitat-sim is told to skip CUDA where no CUDA device is usable, before it is imported (no habitat-sim needed).

Without it habitat-sim prints ``unable to find EGL device for CUDA device 0`` and exits the
process with status 1 when it starts its GL context: no exception, no record.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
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


_BARE = """
import habitat_sim as hs
c = hs.SimulatorConfiguration()
c.scene_id = "NONE"
s = hs.CameraSensorSpec()
s.uuid, s.resolution = "rgb", [8, 8]
a = hs.agent.AgentConfiguration()
a.sensor_specifications = [s]
hs.Simulator(hs.Configuration(c, [a])).get_sensor_observations()
print("rendered")
"""

_ADAPTED = """
import sys
from procompnav.sim.habitat import HabitatConfig, HabitatSimulator
from procompnav.sim.prochouse.generator import generate_house
from procompnav.sim.prochouse.scene_io import save_scene

paths = save_scene(generate_house(3), sys.argv[1])
sim = HabitatSimulator(HabitatConfig(width=16, height=16, recompute_navmesh=True), scenes_dir=sys.argv[1])
sim._ensure_scene(paths["glb"].name)
print("rendered", sim._sim.get_sensor_observations()["rgb"].shape, sim.cuda.message)
"""


@pytest.mark.habitat
@pytest.mark.skipif(
    importlib.util.find_spec("habitat_sim") is None,
    reason="habitat_sim is not importable here (conda with an NVIDIA GPU, or the CPU rig of docs/habitat.md)",
)
def test_where_bare_habitat_sim_exits_the_adapter_renders(tmp_path):
    if cuda_device_usable()[0]:
        pytest.skip("a CUDA device is usable here: habitat-sim does not exit")
    env = {k: v for k, v in os.environ.items() if k != DISABLE_CUDA_ENV}
    env["HABITAT_SIM_LOG"] = env["MAGNUM_LOG"] = "quiet"
    bare = subprocess.run([sys.executable, "-c", _BARE], env=env, capture_output=True, text=True, timeout=600)
    # the defect: a C++ exit with status 1, no Python exception a worker could record
    assert bare.returncode == 1 and "unable to find EGL device for CUDA device" in bare.stderr
    adapted = subprocess.run(
        [sys.executable, "-c", _ADAPTED, str(tmp_path)], env=env, capture_output=True, text=True, timeout=600
    )
    assert adapted.returncode == 0, adapted.stderr[-2000:]
    assert "rendered (16, 16, 4) HSIM_DISABLE_CUDA_DEVICE=1 set: no NVIDIA driver"  # RGBA in adapted.stdout


@pytest.mark.habitat
@pytest.mark.skipif(
    importlib.util.find_spec("habitat_sim") is None, reason="habitat_sim is not importable here"
)
def test_doctor_reports_the_cuda_decision_and_a_working_context():
    from procompnav.doctor import _habitat_rows

    env_before = dict(os.environ)
    row, context = _habitat_rows(600.0)
    assert dict(os.environ) == env_before  # decided on a copy of the environment
    assert row["available"] and context["available"], context["hint"]
    usable, _ = cuda_device_usable()
    assert row["device"] == ("CUDA" if usable else "EGL without CUDA")
    assert ("CUDA device usable" if usable else "HSIM_DISABLE_CUDA_DEVICE") in row["hint"]
