"""Fixtures for the ProcHouse tests: a small generated house and hand-built box houses."""

from __future__ import annotations

import numpy as np
import pytest

from procompnav.errors import SimulatorError
from procompnav.sim.prochouse.config import HouseConfig, ProcHouseConfig
from procompnav.sim.prochouse.house import House
from procompnav.sim.scenegraph import Room, SceneGraph, SceneObject

SMALL = HouseConfig(min_rooms=4, max_rooms=5, min_area_m2=60.0, max_area_m2=80.0)


def egl_available() -> bool:
    try:
        from procompnav.sim.prochouse.render import _context

        _context()
        return True
    except (SimulatorError, ImportError):
        return False


HAS_EGL = egl_available()
RENDERER = "moderngl" if HAS_EGL else "raycast"


def box_house(
    width: float,
    depth: float,
    objects: list[tuple[int, str, tuple[float, ...]]] = (),
    walls=(),
    t: float = 0.1,
) -> House:
    """A one-room house: floor, ceiling, outer walls, extra structure ``walls`` and object boxes."""
    rows = [
        ((0.0, 0.0, -0.05, width, depth, 0.0), 0, (200, 200, 200)),
        ((-t, -t, 2.5, width + t, depth + t, 2.55), 0, (240, 240, 240)),
        ((-t, -t, 0.0, width + t, t / 2, 2.5), 0, (220, 220, 210)),
        ((-t, depth - t / 2, 0.0, width + t, depth + t, 2.5), 0, (220, 220, 210)),
        ((-t, -t, 0.0, t / 2, depth + t, 2.5), 0, (220, 220, 210)),
        ((width - t / 2, -t, 0.0, width + t, depth + t, 2.5), 0, (220, 220, 210)),
    ]
    rows += [(tuple(w), 0, (120, 120, 120)) for w in walls]
    rows += [(tuple(b), i, (200, 40, 40)) for i, _, b in objects]
    sg = SceneGraph(
        "box-house",
        tuple(
            SceneObject(
                i,
                cat,
                {"color": "red", "material": "wood", "size": "medium", "shape": "square"},
                0,
                tuple(b[:3]),
                tuple(b[3:]),
            )
            for i, cat, b in objects
        ),
        (Room(0, "living room", (0.0, 0.0, width, depth)),),
    )
    return House(
        "box-house",
        0,
        width,
        depth,
        2.5,
        np.array([r[0] for r in rows], dtype=np.float64),
        np.array([r[1] for r in rows], dtype=np.int32),
        np.array([r[2] for r in rows], dtype=np.uint8),
        sg.rooms,
        (),
        sg,
    )


@pytest.fixture(scope="session")
def small_house():
    from procompnav.sim.prochouse.generator import generate_house

    return generate_house(3, SMALL)


@pytest.fixture
def sim_config():
    return ProcHouseConfig(house=SMALL, width=64, height=64, renderer=RENDERER)


@pytest.fixture(scope="session")
def small_cfg():
    return SMALL


@pytest.fixture(scope="session")
def make_box_house():
    return box_house


@pytest.fixture(scope="session")
def has_egl():
    return HAS_EGL
