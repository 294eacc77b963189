import math

import numpy as np
import pytest

from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.value import (
    BLACKLIST_SCORE,
    FrontierSelector,
    ValueMap,
    cone_confidence,
    information_gain,
)


def test_cone_confidence_matches_vlfm():
    half = math.radians(39.5)
    c = cone_confidence(np.array([0.0, half / 2, half, -half, 2 * half]), half, 0.25)
    assert c[0] == pytest.approx(1.0)
    assert c[1] == pytest.approx(0.25 + 0.75 * math.cos(math.pi / 4) ** 2)
    assert c[2] == pytest.approx(0.25) and c[3] == pytest.approx(0.25) and c[4] == pytest.approx(0.25)


def test_weighted_average_fusion_and_decision_threshold():
    cfg = ExplorationConfig()
    vm = ValueMap(10, cfg)
    half = 1.0
    rows, cols = np.array([2, 3]), np.array([2, 3])
    vm.update(rows, cols, np.array([0.0, 0.0]), half, score=0.8)  # confidence 1 at both
    assert vm.value[2, 2] == pytest.approx(0.8) and vm.confidence[2, 2] == pytest.approx(1.0)
    # Second frame: cell (2,2) at the axis (conf 1), cell (3,3) at the edge (conf 0.25 < 0.35 and < 1).
    vm.update(rows, cols, np.array([0.0, half]), half, score=0.2)
    assert vm.value[2, 2] == pytest.approx(0.5)  # (1*0.8 + 1*0.2) / 2
    assert vm.confidence[2, 2] == pytest.approx(1.0)  # (1² + 1²) / 2
    assert vm.value[3, 3] == pytest.approx(0.8)  # silenced low-confidence update
    # A cell never seen takes a low-confidence value (nothing better exists).
    vm.update(np.array([5]), np.array([5]), np.array([half]), half, score=0.6)
    assert vm.value[5, 5] == pytest.approx(0.6) and vm.confidence[5, 5] == pytest.approx(0.25)
    # Confidence-weighted: conf 0.25 (old, value 0.6) + conf 1 (new, value 0.1).
    vm.update(np.array([5]), np.array([5]), np.array([0.0]), half, score=0.1)
    assert vm.value[5, 5] == pytest.approx((0.25 * 0.6 + 1.0 * 0.1) / 1.25)
    assert vm.confidence[5, 5] == pytest.approx((0.25**2 + 1.0) / 1.25)


def test_max_confidence_fusion():
    vm = ValueMap(4, ExplorationConfig(value_use_max_confidence=True))
    vm.update(np.array([1]), np.array([1]), np.array([0.5]), 1.0, score=0.3)
    vm.update(np.array([1]), np.array([1]), np.array([0.0]), 1.0, score=0.9)
    assert vm.value[1, 1] == pytest.approx(0.9)
    vm.update(np.array([1]), np.array([1]), np.array([0.5]), 1.0, score=0.1)
    assert vm.value[1, 1] == pytest.approx(0.9)


def test_frontier_value_is_the_max_within_the_radius():
    vm = ValueMap(40, ExplorationConfig())
    vm.value[20, 29] = 0.7  # 9 cells = 0.45 m away at 0.05 m
    vm.value[20, 31] = 0.9  # 11 cells away
    out = vm.frontier_values(np.array([[20, 20], [0, 0]]), radius_cells=10)
    assert out[0] == pytest.approx(0.7) and out[1] == 0.0


def test_information_gain_matches_brute_force():
    rng = np.random.default_rng(0)
    unexplored = rng.random((30, 40)) < 0.4
    cells = np.array([[0, 0], [15, 20], [29, 39], [5, 33]])
    got = information_gain(unexplored, cells, 4)
    for (r, c), g in zip(cells, got):
        assert g == unexplored[max(r - 4, 0) : r + 5, max(c - 4, 0) : c + 5].sum()


def test_selector_prefers_value_then_distance_and_sticks():
    sel = FrontierSelector(ExplorationConfig())
    xy = np.array([[0.0, 0.0], [5.0, 0.0], [9.0, 0.0]])
    assert sel.choose(xy, np.array([0.5, 0.5, 0.2]), np.array([4.0, 2.0, 1.0])) == 1  # tie -> nearer
    # Frontier 1 drifted by 0.3 m and lost 0.005: kept (value + 0.01 > previous).
    xy2 = np.array([[0.0, 0.0], [5.3, 0.0], [9.0, 0.0]])
    assert sel.choose(xy2, np.array([0.6, 0.495, 0.2]), np.array([4.0, 2.0, 1.0])) == 1
    # It lost 0.05: switch to the best.
    assert sel.choose(xy2, np.array([0.6, 0.445, 0.2]), np.array([4.0, 2.0, 1.0])) == 0


def test_selector_skips_unreachable_and_blacklisted():
    sel = FrontierSelector(ExplorationConfig())
    xy = np.array([[0.0, 0.0], [5.0, 0.0]])
    assert sel.choose(xy, np.array([0.9, 0.1]), np.array([np.inf, 3.0])) == 1
    sel.reset()
    assert sel.choose(xy, np.array([BLACKLIST_SCORE, 0.1]), np.array([1.0, 3.0])) == 1
    sel.reset()
    # Only blacklisted ones left: still chosen (a large negative score, not a removal).
    assert sel.choose(xy[:1], np.array([BLACKLIST_SCORE]), np.array([1.0])) == 0
    assert sel.choose(xy, np.array([0.0, 0.0]), np.array([np.inf, np.inf])) is None
