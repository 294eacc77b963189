"""The Ray back-end's fail-fast checks; plain functions, no Ray needed."""

import socket

import pytest

from procompnav.errors import EvaluationError
from procompnav.eval.ray_backend import actors_that_fit, check_reachable


def test_gpus_per_worker_on_a_cluster_without_gpus_is_an_error_not_a_hang():
    with pytest.raises(EvaluationError, match=r"--gpus-per-worker 0.25 .* \(0\); use 0"):
        actors_that_fit(2, {"CPU": 16.0}, 0.25)


def test_only_the_workers_the_cluster_can_hold_are_started(caplog):
    assert actors_that_fit(4, {"CPU": 16.0, "GPU": 1.0}, 0.25) == 4
    assert actors_that_fit(8, {"CPU": 16.0, "GPU": 1.0}, 0.25) == 4
    assert actors_that_fit(8, {"CPU": 3.0}, 0.0) == 3
    assert "holds 3 worker(s) at once" in caplog.text
    assert actors_that_fit(2, {"CPU": 3.0}, 0.0) == 2
    with pytest.raises(EvaluationError, match="no free CPU"):
        actors_that_fit(1, {"CPU": 0.0}, 0.0)


def test_an_unreachable_address_is_an_error_before_ray_starts():
    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there now
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(EvaluationError, match=f"cannot reach the Ray cluster at '127.0.0.1:{port}'"):
        check_reachable(f"127.0.0.1:{port}", timeout_s=2.0)


def test_a_listening_address_and_auto_pass():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        check_reachable(f"ray://127.0.0.1:{s.getsockname()[1]}")
    check_reachable("auto")
    check_reachable("headnode")  # no port: left to Ray
