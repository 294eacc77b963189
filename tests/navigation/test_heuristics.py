import math

import numpy as np
import pytest

from procompnav.errors import ConfigError
from procompnav.navigation.config import ExplorationConfig
from procompnav.navigation.heuristics import FrontierBlacklist, LoopDetector, RotationTrigger, openness


def test_loop_detector_reproduces_the_ema_formulas():
    cfg = ExplorationConfig(loop_alpha=0.1)
    det = LoopDetector(cfg)
    rng = np.random.default_rng(3)
    p0 = np.array([1.0, 2.0])
    det.reset(p0)
    c, s = p0.copy(), 0.0
    for _ in range(50):
        p = p0 + rng.normal(size=2)
        loop = det.update(p)
        c = 0.1 * p + 0.9 * c  # paper App. E.1
        s = 0.1 * np.sum((p - c) ** 2) + 0.9 * s
        expected = math.exp(-np.sum((p - c) ** 2) / (s + cfg.loop_epsilon))
        assert np.allclose(det.center, c) and det.spread == pytest.approx(s)
        assert loop == pytest.approx(expected)


def test_loop_is_low_on_a_straight_line_and_high_when_dithering():
    det = LoopDetector(ExplorationConfig())
    det.reset(np.zeros(2))
    for k in range(1, 200):
        det.update(np.array([0.25 * k, 0.0]))
    assert det.loop < 0.5  # steady motion: |p - c|² ≈ s, loop ≈ e^-1
    for k in range(200):  # back and forth between two cells
        det.update(np.array([50.0 + 0.25 * (k % 2), 0.0]))
    assert det.loop > 0.9


def test_zero_spread_is_guarded():
    det = LoopDetector(ExplorationConfig())
    det.reset(np.zeros(2))
    assert det.update(np.zeros(2)) == pytest.approx(1.0)


def test_count_rule_paper_blacklists_after_five_consecutive_steps():
    det = LoopDetector(ExplorationConfig())
    det.loop = 0.95
    assert [det.count_step((0, 0)) for _ in range(5)] == [False] * 4 + [True]
    det.loop = 0.95
    det.count_step((0, 0))
    det.loop = 0.5  # dropping below the threshold restarts the count
    assert not det.count_step((0, 0))
    det.loop = 0.95
    assert [det.count_step((1, 1)) for _ in range(5)][-1] is True  # the target cell may change


def test_count_rule_reference_needs_same_cell_and_locks():
    det = LoopDetector(ExplorationConfig(loop_count_rule="reference"))
    det.loop = 0.95
    out = [det.count_step((0, 0)) for _ in range(3)] + [det.count_step((1, 0))]
    assert out == [False] * 4  # a cell change restarts at 1
    out = [det.count_step((1, 0)) for _ in range(4)]
    assert out[-1] is True
    assert not any(det.count_step((1, 0)) for _ in range(10))  # locked until loop drops
    det.loop = 0.5
    det.count_step((1, 0))
    det.loop = 0.95
    assert [det.count_step((1, 0)) for _ in range(5)][-1] is True


def test_blacklist_temporary_and_permanent():
    bl = FrontierBlacklist(ExplorationConfig(blacklist_steps=10))
    bl.add(np.array([1.2, 1.2]), step=5)
    pts = np.array([[1.01, 1.49], [1.6, 1.2]])
    assert bl.mask(pts, 6).tolist() == [True, False]  # same 0.5 m cell / next cell
    assert bl.mask(pts, 15).tolist() == [False, False]  # expired
    perm = FrontierBlacklist(ExplorationConfig(blacklist_permanent=True))
    perm.add(np.array([1.2, 1.2]), step=5)
    assert perm.mask(pts, 10**6).tolist() == [True, False]


def test_openness_formula_on_constructed_grids():
    occ = np.zeros((101, 101), bool)
    assert openness(occ, (50, 50), 0.05) == 1.0
    occ[50, 60] = True  # straight along +x: angle 0 -> bin 180
    assert openness(occ, (50, 50), 0.05) == pytest.approx(1 - 1 / 360)
    occ[50, 61] = True  # same direction: same bin
    assert openness(occ, (50, 50), 0.05) == pytest.approx(1 - 1 / 360)
    ring = np.zeros((201, 201), bool)
    yy, xx = np.mgrid[0:201, 0:201]
    r = np.hypot(yy - 100, xx - 100)
    ring[(r >= 60) & (r < 80)] = True  # thick closed ring: every 1° bin holds cell centres
    assert openness(ring, (100, 100), 0.05) == 0.0
    # The formula counts cell centres: a one-cell-thin ring leaves some 1° bins without one.
    thin = (r >= 40) & (r < 41.0)
    th = np.arctan2(*(np.nonzero(thin) - np.array([[100], [100]])))
    bins = np.unique(np.floor((th + np.pi) / (2 * np.pi) * 360).astype(int) % 360).size
    assert openness(thin, (100, 100), 0.05) == pytest.approx(1 - bins / 360)
    half = np.zeros((101, 101), bool)
    half[80, :] = True  # a long wall on one side (+y): about half the bins, minus the ends
    o = openness(half, (50, 50), 0.05)
    thetas = np.arctan2(30, np.arange(101) - 50)
    expected = 1 - np.unique(np.floor((thetas + np.pi) / (2 * np.pi) * 360).astype(int) % 360).size / 360
    assert o == pytest.approx(expected)


def test_openness_range_limit_and_agent_cell():
    occ = np.zeros((201, 201), bool)
    occ[100, 190] = True  # 4.5 m away at 0.05 m cells
    occ[100, 100] = True  # the agent's own cell never counts
    assert openness(occ, (100, 100), 0.05, max_range=4.0) == 1.0
    assert openness(occ, (100, 100), 0.05, max_range=5.0) == pytest.approx(1 - 1 / 360)
    assert openness(occ, (100, 100), 0.05, max_range=0.0) == pytest.approx(1 - 1 / 360)


def test_rotation_trigger_threshold_and_radius_rules():
    cfg = ExplorationConfig()
    trig = RotationTrigger(cfg)
    trig.reset((0.0, 0.0))
    assert not trig.should_rotate((0.5, 0.0), 1.0)  # within 1 m of the start
    assert not trig.should_rotate((1.5, 0.0), 0.05)  # not open enough
    assert trig.should_rotate((1.5, 0.0), 0.1)  # >= 0.1 (paper)
    strict = RotationTrigger(ExplorationConfig(rotation_strict=True))
    strict.reset((0.0, 0.0))
    assert not strict.should_rotate((1.5, 0.0), 0.1)  # > 0.1 (reference)
    # "any" vs "previous": back near the start after a rotation elsewhere.
    anyr = RotationTrigger(ExplorationConfig(rotation_radius_rule="any"))
    anyr.reset((0.0, 0.0))
    assert anyr.should_rotate((2.0, 0.0), 1.0)
    assert not anyr.should_rotate((0.2, 0.0), 1.0)
    prev = RotationTrigger(ExplorationConfig(rotation_radius_rule="previous"))
    prev.reset((0.0, 0.0))
    assert prev.should_rotate((2.0, 0.0), 1.0)
    assert prev.should_rotate((0.2, 0.0), 1.0)


def test_config_validation_names_the_field():
    with pytest.raises(ConfigError, match="loop_alpha"):
        ExplorationConfig(loop_alpha=0.0)
    with pytest.raises(ConfigError, match=r"exploration\.approach='centroid' is not allowed"):
        ExplorationConfig(approach="centroid")
    with pytest.raises(ConfigError, match="obstacle_max_height"):
        ExplorationConfig(obstacle_min_height=1.0, obstacle_max_height=0.5)
    with pytest.raises(ConfigError, match="prompt"):
        ExplorationConfig(prompt="no placeholder")
    with pytest.raises(ConfigError, match="depth_stride"):
        ExplorationConfig(depth_stride=2.5)
