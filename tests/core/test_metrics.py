import math

import pytest

from procompnav.core.metrics import (
    EpisodeResult,
    distractor_success,
    distractor_success_rate,
    mean_nq,
    mean_rl,
    mean_spl,
    spl,
    success,
    success_rate,
)


def test_success_requires_stop_and_strictly_inside_radius():
    assert success(0.99, True, 1.0)
    assert not success(1.0, True, 1.0)
    assert not success(0.1, False, 1.0)
    assert success(0.2, True, 0.25) and not success(0.3, True, 0.25)


def test_distractor_success_margin():
    assert distractor_success(1.05, True, 1.0)
    assert not distractor_success(1.1, True, 1.0)
    assert not distractor_success(0.0, False, 1.0)


def test_spl():
    assert spl(True, 4.0, 8.0) == 0.5
    assert spl(True, 4.0, 3.0) == 1.0  # path shorter than geodesic (discretisation) is capped
    assert spl(False, 4.0, 4.0) == 0.0
    assert spl(True, 0.0, 0.0) == 1.0
    with pytest.raises(ValueError):
        spl(True, -1.0, 2.0)


def test_aggregates_and_empty_conventions():
    assert success_rate([True, False, True, True]) == 0.75
    assert mean_spl([0.5, 0.0]) == 0.25
    assert mean_nq([0, 0, 2, 3]) == 2.5  # only episodes with interaction
    assert mean_rl([0, 0, 2, 6]) == 2.0  # all episodes
    assert distractor_success_rate([False, True]) == 0.5
    for f in (success_rate, mean_spl, mean_nq, mean_rl, distractor_success_rate):
        assert math.isnan(f([]))
    assert math.isnan(mean_nq([0, 0]))


def test_episode_result_frozen():
    r = EpisodeResult(success=True, spl=0.4, nq=2, rl=4, steps=120)
    assert not r.distractor_success
    with pytest.raises(AttributeError):
        r.nq = 3  # type: ignore[misc]
