"""Whether habitat-sim may look for a CUDA device, decided before it is imported.

habitat-sim ties its EGL context to a CUDA device unless ``HSIM_DISABLE_CUDA_DEVICE=1``. On a
machine without a usable CUDA device it then prints ``unable to find EGL device for CUDA device 0``
and the process exits with status 1: no Python exception, so no ``try``/``except`` can turn it
into an error record. :func:`prepare_habitat_env` sets the variable where no CUDA device is usable
(habitat-sim then renders on whatever EGL device there is: Mesa's llvmpipe on a CPU-only machine)
and says why; ``procompnav doctor`` and the adapter's log show that line. habitat-sim reads the
variable when it creates its GL context and tests only that it is set (any value disables CUDA),
so a value the user set is left alone. Builds that predate the variable (conda's) ignore it; they
are installed where a CUDA device exists.
"""

from __future__ import annotations

import ctypes.util
import logging
import os
from collections.abc import Callable, MutableMapping
from dataclasses import dataclass

__all__ = ["DISABLE_CUDA_ENV", "CudaDecision", "cuda_device_usable", "prepare_habitat_env"]

logger = logging.getLogger(__name__)

DISABLE_CUDA_ENV = "HSIM_DISABLE_CUDA_DEVICE"
#: what the NVIDIA kernel driver creates: without them no CUDA device can be opened
_DRIVER_FILES = ("/proc/driver/nvidia/version", "/dev/nvidiactl")
_HIDDEN = ("", "-1", "none", "nodevfiles")


def cuda_device_usable(
    env: MutableMapping[str, str] | None = None,
    exists: Callable[[str], bool] = os.path.exists,
    find_library: Callable[[str], str | None] = ctypes.util.find_library,
) -> tuple[bool, str]:
    """Whether a CUDA device can be used here, and why (without initialising CUDA).

    Looks at ``CUDA_VISIBLE_DEVICES`` (empty or ``-1`` hides every device), the NVIDIA driver's
    files (``/proc/driver/nvidia/version``, ``/dev/nvidiactl``, ``/dev/nvidia0``) and whether
    ``libcuda`` is installed. Nothing is loaded: CUDA initialised in a parent breaks forked workers.

    Args:
        env: the environment (default ``os.environ``).
        exists: path test (tests pass a fake).
        find_library: library lookup (tests pass a fake).

    Returns:
        ``(usable, reason)``.
    """
    env = os.environ if env is None else env
    visible = env.get("CUDA_VISIBLE_DEVICES")
    if visible is not None and visible.strip().lower() in _HIDDEN:
        return False, f"CUDA_VISIBLE_DEVICES={visible!r} hides every CUDA device"
    for path in _DRIVER_FILES:
        if not exists(path):
            return False, f"no NVIDIA driver ({path} is missing)"
    if not exists("/dev/nvidia0"):
        return False, "the NVIDIA driver is loaded but no GPU is present (/dev/nvidia0 is missing)"
    if find_library("cuda") is None:
        return False, "libcuda (the NVIDIA driver's CUDA library) is not installed"
    return True, "NVIDIA driver, /dev/nvidia0 and libcuda found"


@dataclass(frozen=True)
class CudaDecision:
    """What :func:`prepare_habitat_env` decided.

    Attributes:
        cuda: habitat-sim will look for a CUDA device.
        set_here: ``HSIM_DISABLE_CUDA_DEVICE=1`` was set by this call.
        message: one line for logs and ``doctor``.
    """

    cuda: bool
    set_here: bool
    message: str


def prepare_habitat_env(
    env: MutableMapping[str, str] | None = None,
    probe: Callable[[MutableMapping[str, str]], tuple[bool, str]] | None = None,
) -> CudaDecision:
    """Set ``HSIM_DISABLE_CUDA_DEVICE=1`` in ``env`` when no CUDA device is usable; call before habitat-sim starts.

    Args:
        env: the environment to read and update (default ``os.environ``, which child processes inherit).
        probe: ``probe(env) -> (usable, reason)`` (default :func:`cuda_device_usable`).

    Returns:
        The decision, with a one-line message.
    """
    env = os.environ if env is None else env
    given = env.get(DISABLE_CUDA_ENV)
    if given is not None:  # habitat-sim tests for the variable's presence: any value disables CUDA
        return CudaDecision(
            False,
            False,
            f"{DISABLE_CUDA_ENV}={given!r} set in the environment: habitat-sim renders without CUDA",
        )
    usable, reason = (probe or cuda_device_usable)(env)
    if usable:
        return CudaDecision(True, False, f"CUDA device usable ({reason}): habitat-sim renders on it")
    env[DISABLE_CUDA_ENV] = "1"
    return CudaDecision(
        False,
        True,
        f"{DISABLE_CUDA_ENV}=1 set: {reason}; habitat-sim renders on EGL without CUDA (Mesa llvmpipe on a CPU)",
    )
