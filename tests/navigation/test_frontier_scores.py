"""Frontier scores: offline gain per metre, the value map's values, blacklisted frontiers masked."""

import numpy as np

from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.frontier_scores import frontier_scores
from procompnav.navigation.frontiers import Frontiers
from procompnav.navigation.value import BLACKLIST_SCORE, ValueMap

CFG = ExplorationConfig()


def frontiers(unexplored, waypoints):
    wp = np.asarray(waypoints, dtype=np.int64)
    return Frontiers(wp, np.ones(len(wp), np.int64), np.zeros(unexplored.shape, np.int32), unexplored)


def test_offline_utility_is_unexplored_area_per_metre_and_blacklist_wins():
    unexplored = np.zeros((100, 100), bool)
    unexplored[:, 60:] = True  # the right part of the crop is unknown
    f = frontiers(unexplored, [[50, 58], [50, 58], [50, 10], [50, 58]])
    dist = np.array([1.0, 3.0, 1.0, np.inf])
    bad = np.array([False, False, False, True])
    v = frontier_scores(f, (0, 0), dist, None, bad, CFG)
    k = round(CFG.utility_gain_radius / CFG.map_resolution)
    area = (2 * k + 1) * (58 + k + 1 - 60) * CFG.map_resolution**2
    np.testing.assert_allclose(v[:3], [area / 2.0, area / 4.0, 0.0])
    assert v[3] == BLACKLIST_SCORE


def test_value_map_values_are_read_at_the_crop_offset():
    vm = ValueMap(200, CFG)
    vm.value[120, 130] = 0.7
    f = frontiers(np.zeros((50, 50), bool), [[20, 30], [0, 0]])
    v = frontier_scores(f, (100, 100), np.array([5.0, 1.0]), vm, np.array([False, False]), CFG)
    np.testing.assert_allclose(v, [0.7, 0.0], rtol=1e-6)
