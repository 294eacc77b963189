import math

import pytest

from procompnav.core.metrics import (
    EpisodeResult,
    Outcome,
    distractor_success,
    distractor_success_rate,
    mean_nq,
    mean_rl,
    mean_spl,
    outcome,
    scored,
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


def test_distractor_success_takes_the_embodiment_margin():
    assert distractor_success(1.25, True, 1.0, margin=0.3)
    assert not distractor_success(1.25, True, 1.0)  # CoIN's 0.1 m by default
    assert not distractor_success(1.0, True, 1.0, margin=0.0)


def test_outcome_judges_success_spl_and_distractor_success_together():
    # stopped 0.5 m from a view point after 8 m for a 4 m shortest path
    assert outcome(0.5, 3.0, True, 4.0, 8.0, 1.0) == Outcome(True, 0.5, False)
    # a path shorter than the geodesic (sliding along the view-point disc) still scores at most 1
    assert outcome(0.5, 3.0, True, 4.0, 3.0, 1.0).spl == 1.0
    # stopped next to a distractor instead: no success, no SPL, distractor success
    assert outcome(2.0, 1.05, True, 4.0, 8.0, 1.0) == Outcome(False, 0.0, True)
    # both within reach: both count, as in CoIN's definition
    assert outcome(0.9, 1.0, True, 4.0, 4.0, 1.0) == Outcome(True, 1.0, True)
    # no STOP: nothing counts, however close
    assert outcome(0.0, 0.0, False, 4.0, 4.0, 1.0) == Outcome(False, 0.0, False)
    # no distractor in the scene
    assert not outcome(0.5, math.inf, True, 4.0, 4.0, 1.0).distractor_success
    # CoIN's released radius 0.25 m and a wider margin
    assert outcome(0.3, 0.5, True, 4.0, 4.0, 0.25, distractor_margin=0.3) == Outcome(False, 0.0, True)
    # started at the goal and stayed: SPL 1
    assert outcome(0.0, math.inf, True, 0.0, 0.0, 1.0) == Outcome(True, 1.0, False)


def test_scored_zeroes_an_episode_that_failed_with_an_error():
    assert scored(True, 0.7, True, failed=False) == Outcome(True, 0.7, True)
    assert scored(True, 0.7, True, failed=True) == Outcome(False, 0.0, False)
    # SPL is only kept with success
    assert scored(False, 0.7, False, failed=False) == Outcome(False, 0.0, False)
