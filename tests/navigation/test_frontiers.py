import numpy as np

from procompnav.navigation.frontiers import FrontierCache, extract_frontiers


def grid(h=40, w=40):
    return np.zeros((h, w), bool), np.ones((h, w), bool)


def test_straight_boundary_gives_one_frontier_with_midpoint_waypoint():
    explored, nav = grid()
    explored[:, :20] = True
    f = extract_frontiers(explored, nav, min_area_cells=4, min_length_cells=3)
    assert len(f) == 1
    assert f.sizes[0] == 40  # the whole column 19
    assert tuple(f.waypoints[0]) in {(19, 19), (20, 19)}
    assert set(np.nonzero(f.labels)[1]) == {19}


def test_small_pocket_is_absorbed_and_large_hole_is_not():
    explored, nav = grid()
    explored[:] = True
    explored[0, :] = False  # unexplored strip along the border keeps the outside unknown
    explored[10:13, 10:13] = False  # 9 cells
    explored[25:35, 25:35] = False  # 100 cells
    f = extract_frontiers(explored, nav, min_area_cells=20, min_length_cells=3)
    rows, cols = np.nonzero(f.labels)
    assert not ((rows >= 9) & (rows <= 13) & (cols >= 9) & (cols <= 13)).any()
    assert ((rows >= 24) & (rows <= 35) & (cols >= 24) & (cols <= 35)).any()
    assert not f.unexplored[10:13, 10:13].any()


def test_unknown_inside_the_inflation_band_is_no_frontier():
    explored, nav = grid()
    explored[:, :20] = True
    nav[:, 20:] = False  # unexplored but within the agent radius of a wall
    f = extract_frontiers(explored, nav, min_area_cells=4, min_length_cells=1)
    assert len(f) == 0


def test_frontier_cells_must_be_navigable():
    explored, nav = grid()
    explored[:, :20] = True
    nav[:, 18:20] = False  # explored side next to the unknown is blocked
    f = extract_frontiers(explored, nav, min_area_cells=4, min_length_cells=1)
    assert len(f) == 0


def test_short_frontiers_are_dropped_and_separate_ones_are_split():
    explored, nav = grid()
    explored[:, :20] = True
    nav[:, 19] = False
    nav[2:12, 19] = True  # a 10-cell opening
    nav[30:32, 19] = True  # a 2-cell opening
    f = extract_frontiers(explored, nav, min_area_cells=4, min_length_cells=5)
    assert len(f) == 1 and f.sizes[0] == 10
    f2 = extract_frontiers(explored, nav, min_area_cells=4, min_length_cells=1)
    assert len(f2) == 2
    # Every waypoint is a frontier cell of its own frontier.
    for i, (r, c) in enumerate(f2.waypoints):
        assert f2.labels[r, c] == i + 1


def test_waypoint_is_on_the_frontier_even_for_a_curved_one():
    explored, nav = grid(60, 60)
    yy, xx = np.mgrid[0:60, 0:60]
    explored[(yy - 30) ** 2 + (xx - 30) ** 2 <= 15**2] = True
    explored[:, 30:] = False  # half disc: an arc plus a straight edge, all one frontier
    f = extract_frontiers(explored, nav, min_area_cells=4, min_length_cells=3)
    assert len(f) == 1
    r, c = f.waypoints[0]
    assert f.labels[r, c] == 1


def test_fully_explored_closed_room_has_no_frontier():
    explored, nav = grid()
    explored[:] = True
    nav[[0, -1], :] = False
    nav[:, [0, -1]] = False
    f = extract_frontiers(explored, nav, min_area_cells=4, min_length_cells=1)
    assert len(f) == 0


def _reference_frontier_cells(explored, nav, min_area_cells):
    """The frontier-cell rule spelled out with scipy's morphology (what extract_frontiers computes)."""
    from scipy import ndimage

    cross = ndimage.generate_binary_structure(2, 1)
    unexplored = ~explored
    pockets, n = ndimage.label(unexplored, structure=cross)
    sizes = np.bincount(pockets.ravel(), minlength=n + 1)
    border = np.unique(np.concatenate([pockets[0], pockets[-1], pockets[:, 0], pockets[:, -1]]))
    small = sizes < min_area_cells
    small[0] = False
    small[border] = False
    unexplored = unexplored & ~small[pockets]
    near = ndimage.binary_dilation(unexplored & nav, structure=cross)
    return near & ~unexplored & nav, unexplored


def test_frontier_cells_match_the_morphological_definition_on_random_maps():
    rng = np.random.default_rng(3)
    for _ in range(60):
        explored = rng.random((40, 55)) < rng.uniform(0.3, 0.95)
        nav = rng.random((40, 55)) < 0.9
        f = extract_frontiers(explored, nav, min_area_cells=6, min_length_cells=1)
        cells, unexplored = _reference_frontier_cells(explored, nav, 6)
        assert np.array_equal(f.labels > 0, cells)
        assert np.array_equal(f.unexplored, unexplored)


def test_frontier_cache_reuses_the_result_only_while_the_inputs_are_unchanged():
    explored = np.zeros((20, 20), dtype=bool)
    explored[5:15, 5:15] = True
    nav = np.ones((20, 20), dtype=bool)
    cache = FrontierCache()
    first = cache(explored, nav, 4, 1)
    assert cache(explored.copy(), nav.copy(), 4, 1) is first  # equal content: same object
    explored[5:15, 15] = True  # the map grew: fresh frontiers
    second = cache(explored, nav, 4, 1)
    assert second is not first
    direct = extract_frontiers(explored, nav, 4, 1)
    assert np.array_equal(second.labels, direct.labels)
    assert np.array_equal(second.waypoints, direct.waypoints)
    assert cache(explored, nav, 4, 2) is not second  # other thresholds: recomputed
