"""The approach's view of a candidate and the stall rule."""

import math

import numpy as np
import pytest

from procompnav.navigation.approach import APPROACH_POINTS, ApproachTarget, StallRule, approach_target
from procompnav.navigation.config import ExplorationConfig
from procompnav.sim.types import AgentPose

POSE = AgentPose(0.0, 0.0, 0.0)


def test_paper_mode_measures_to_the_nearest_point():
    cfg = ExplorationConfig()
    pts = np.array([[3.0, 4.0, 1.0], [6.0, 8.0, 0.5]])
    t = approach_target(pts, POSE, cfg)
    assert isinstance(t, ApproachTarget)
    assert t.points.shape == (2, 2)
    assert math.isclose(t.distance, 5.0) and t.radius == cfg.approach.stop_radius
    assert t.key == (4.5, 6.0, 2.0)


def test_reference_mode_measures_to_the_centroid():
    cfg = ExplorationConfig(approach="reference")
    t = approach_target(np.array([[3.0, 4.0], [6.0, 8.0]]), POSE, cfg)
    assert math.isclose(t.distance, math.hypot(4.5, 6.0)) and t.radius == cfg.approach.stop_radius == 0.75


def test_many_points_are_subsampled_evenly_but_keyed_by_all():
    rng = np.random.default_rng(0)
    pts = rng.uniform(2.0, 3.0, (APPROACH_POINTS * 3 + 7, 2))
    t1 = approach_target(pts, POSE, ExplorationConfig())
    t2 = approach_target(pts, AgentPose(1.0, 0.0, 0.0), ExplorationConfig())
    assert t1.points.shape == (APPROACH_POINTS, 2)
    np.testing.assert_array_equal(t1.points[[0, -1]], pts[[0, -1]])
    assert t1.key == t2.key == (float(pts[:, 0].mean()), float(pts[:, 1].mean()), float(len(pts)))
    assert approach_target(pts[:-1], POSE, ExplorationConfig()).key != t1.key


@pytest.mark.parametrize("bad", [np.zeros((0, 3)), np.zeros(3), np.zeros((4, 4))])
def test_bad_points_are_rejected(bad):
    with pytest.raises(ValueError, match="target_points"):
        approach_target(bad, POSE, ExplorationConfig())


def test_stall_rule_counts_calls_without_progress():
    cfg = ExplorationConfig(stall_steps=3, stall_epsilon=0.1)
    rule = StallRule()
    assert rule.retarget((1.0, 2.0, 3.0)) and not rule.retarget((1.0, 2.0, 3.0))
    assert not rule.stalled(5.0, cfg)  # first call: progress from infinity
    assert not rule.stalled(4.95, cfg)  # less than epsilon: stall 1
    assert not rule.stalled(4.0, cfg)  # progress resets the count
    assert not rule.stalled(4.0, cfg) and not rule.stalled(3.95, cfg)
    assert rule.stalled(4.5, cfg)  # the third call without progress
    rule.restart()
    assert not rule.stalled(4.5, cfg)  # judged afresh: any finite progress counts
    assert rule.retarget((0.0, 0.0, 1.0)) and rule.best == math.inf and rule.stall == 0
