"""Navigable grid and geodesics against known cases; view points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from procompnav.sim.prochouse.navgrid import NavGrid, point_rect_distance


def test_straight_line_geodesic_in_an_empty_room(make_box_house):
    grid = NavGrid(make_box_house(6.0, 4.0), 0.18, 1.41, 0.05)
    field = grid.distance_field(np.array([[1.0, 1.0]]))
    assert grid.lookup(field, np.array([[5.0, 1.0]]))[0] == pytest.approx(4.0, abs=0.06)
    diag = grid.lookup(field, np.array([[3.0, 3.0]]))[0]
    assert math.hypot(2, 2) - 0.06 <= diag <= math.hypot(2, 2) * 1.09


def test_geodesic_goes_around_a_wall(make_box_house):
    # a wall at x = 3 from the south wall up to y = 3 leaves a 1 m gap at the north
    house = make_box_house(6.0, 4.0, walls=[(2.95, 0.0, 0.0, 3.05, 3.0, 2.5)])
    grid = NavGrid(house, 0.18, 1.41, 0.05)
    d = grid.lookup(grid.distance_field(np.array([[1.0, 1.0]])), np.array([[5.0, 1.0]]))[0]
    around = 2 * math.hypot(2.0 - 0.05, 2.0 + 0.18) + 0.1  # over the wall end, inflated by the radius
    assert around * 0.99 <= d <= around * 1.08
    assert d > 4.0 + 1.0


def test_closed_wall_is_unreachable(make_box_house):
    house = make_box_house(6.0, 4.0, walls=[(2.95, 0.0, 0.0, 3.05, 4.0, 2.5)])
    grid = NavGrid(house, 0.18, 1.41, 0.05)
    left, right = grid.in_main(np.array([[1.0, 1.0], [5.0, 1.0]]))
    assert grid.navigable[grid.cell_of(np.array([[1.0, 1.0]]))][0] and left != right  # two components


def test_cells_near_obstacles_are_not_navigable(make_box_house):
    house = make_box_house(6.0, 4.0, [(1, "table", (2.0, 1.0, 0.0, 3.0, 2.0, 0.75))])
    grid = NavGrid(house, 0.18, 1.41, 0.05)
    rows, cols = np.nonzero(grid.navigable)
    pts = grid.cell_center(rows, cols)
    assert point_rect_distance(pts, np.array([[2.0, 1.0, 3.0, 2.0]])).min() >= 0.18
    assert not grid.in_main(np.array([[2.5, 1.5]]))[0]


def test_view_points_are_near_navigable_and_see_the_object(make_box_house):
    house = make_box_house(
        6.0,
        4.0,
        [(1, "table", (2.0, 1.0, 0.0, 3.0, 2.0, 0.75)), (2, "cabinet", (3.2, 1.0, 0.0, 3.4, 2.0, 1.9))],
    )
    grid = NavGrid(house, 0.18, 1.41, 0.05)
    pts, vis = grid.view_points(1, 1.0, 1.31)
    assert len(pts) > 20 and np.all((vis > 0) & (vis <= 1))
    assert point_rect_distance(pts, np.array([[2.0, 1.0, 3.0, 2.0]])).max() <= 1.0
    assert grid.in_main(pts).all()
    # the tall cabinet hides the table from right behind it
    assert not np.any((pts[:, 0] > 3.6) & (np.abs(pts[:, 1] - 1.5) < 0.3))
