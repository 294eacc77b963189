import numpy as np
import pytest

from procompnav.backends.protocols import View
from procompnav.sim.scenegraph import Relation, Room, SceneGraph, SceneObject
from procompnav.sim.types import AgentPose


def _obj(i, cat, color, shape="rectangular", material="wood", size="medium", small=False):
    return SceneObject(
        i,
        cat,
        {"color": color, "shape": shape, "material": material, "size": size},
        1,
        (0.0, 0.0, 0.0),
        (1.0, 1.0, 1.0),
        small,
    )


@pytest.fixture
def scene():
    """Two look-alike cabinets: 1 (box on top, lamp beside, rug under) and 6 (vase on top)."""
    objects = (
        _obj(1, "cabinet", "red", material="wood", size="large"),
        _obj(2, "box", "blue", shape="square", material="plastic", small=True),
        _obj(3, "lamp", "white", shape="tall", material="metal"),
        _obj(4, "rug", "gray", shape="long", material="fabric"),
        _obj(5, "chair", "green", material="plastic"),
        _obj(6, "cabinet", "red", material="wood", size="large"),
        _obj(7, "vase", "yellow", shape="tall", material="ceramic", small=True),
    )
    relations = (
        Relation("on_top_of", 2, 1),  # box on top of cabinet 1
        Relation("next_to", 3, 1),  # lamp next to cabinet 1
        Relation("on_top_of", 1, 4),  # cabinet 1 stands on the rug -> rug under the cabinet
        Relation("on_top_of", 7, 6),  # vase on top of cabinet 6
    )
    return SceneGraph("test_scene", objects, (Room(1, "kitchen", (0.0, 0.0, 5.0, 5.0)),), relations)


def _make_view(ids, target=1, step=0):
    """A view whose instance-id image is ``ids`` and whose mask covers ``target``."""
    ids = np.asarray(ids, dtype=np.int32)
    mask = ids == target
    rgb = np.zeros((*ids.shape, 3), dtype=np.uint8)
    return View(rgb, mask, (0, 0, ids.shape[1], ids.shape[0]), AgentPose(0.0, 0.0, 0.0), step, ids)


def _id_image(*regions, shape=(40, 40)):
    """An id image with rectangular regions (id, y0, y1, x0, x1) painted in order."""
    ids = np.zeros(shape, dtype=np.int32)
    for oid, y0, y1, x0, x1 in regions:
        ids[y0:y1, x0:x1] = oid
    return ids


@pytest.fixture
def make_view():
    return _make_view


@pytest.fixture
def id_image():
    return _id_image
