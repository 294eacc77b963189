"""The offline models on real ProcHouse frames: detector → views → captioner → proposer/entailment."""

import math

import numpy as np
import pytest

from procompnav.backends.offline.captioner import SceneGraphCaptioner, object_facts
from procompnav.backends.offline.detector import GroundTruthDetector
from procompnav.backends.offline.entailment import FactEntailmentModel
from procompnav.backends.offline.language import parse_description
from procompnav.backends.offline.proposer import OfflineAttributeProposer
from procompnav.backends.protocols import View
from procompnav.core.entailment import score_matrix
from procompnav.users.knowledge import OracleKnowledge

prochouse = pytest.importorskip("procompnav.sim.prochouse.simulator")


def _renderer():
    from procompnav.errors import SimulatorError

    try:
        from procompnav.sim.prochouse.render import _context

        _context()
        return "moderngl"
    except (SimulatorError, ImportError):
        return "raycast"


@pytest.fixture(scope="module")
def world():
    from procompnav.sim.prochouse.config import HouseConfig, ProcHouseConfig
    from procompnav.sim.prochouse.generator import generate_house
    from procompnav.sim.prochouse.navgrid import NavGrid

    small = HouseConfig(min_rooms=4, max_rooms=5, min_area_m2=60.0, max_area_m2=80.0)
    cfg = ProcHouseConfig(house=small, width=96, height=96, renderer=_renderer())
    house = generate_house(3, small)
    sim = prochouse.ProcHouseSimulator(cfg)
    sim.add_house(house)
    grid = NavGrid(house, cfg.agent_radius, cfg.agent_height, cfg.nav_grid_resolution)
    return house, sim, grid, cfg


def _frames(world, target, n=6):
    from procompnav.sim.types import Episode, Goal

    house, sim, grid, cfg = world
    vps, _ = grid.view_points(target.id, cfg.view_point_radius, cfg.camera_height)
    out = []
    for k in np.linspace(0, len(vps) - 1, min(n, len(vps))).astype(int) if len(vps) else []:
        x, y = (float(v) for v in vps[k])
        cx, cy, _ = target.center
        goal = Goal(target.id, target.center, ((x, y),))
        ep = Episode("e", house.scene_id, target.category, goal, (x, y), math.atan2(cy - y, cx - x))
        out.append(sim.reset(ep))
    return out


def test_detector_on_real_frames(world):
    house = world[0]
    sg = house.scene_graph
    det = GroundTruthDetector(min_area_frac=0.002)
    det.set_scene(sg)
    checked = 0
    for target in [o for o in sg.objects if not o.small][:12]:
        for o in _frames(world, target, n=2):
            assert o.instance_ids is not None and o.instance_ids.shape == (96, 96)
            found = det.detect(o, target.category)
            for d in found:
                assert sg.object(d.instance_id).category == target.category
                assert not (d.mask & (o.instance_ids != d.instance_id)).any()
            on = o.instance_ids == target.id
            if on.sum() >= 0.01 * on.size and np.median(o.depth[on]) < 4.5:
                assert target.id in [d.instance_id for d in found]
                checked += 1
    assert checked > 0


def test_pipeline_on_real_frames(world):
    house = world[0]
    sg = house.scene_graph
    det, cap = GroundTruthDetector(), SceneGraphCaptioner()
    det.set_scene(sg)
    cap.set_scene(sg)
    descriptions = {}
    for target in [o for o in sg.objects if not o.small]:
        views = []
        for o in _frames(world, target):
            for d in det.detect(o, target.category):
                if d.instance_id == target.id:
                    views.append(View(o.rgb, d.mask, d.box, o.pose, o.step, o.instance_ids))
        if not views:
            continue
        text = cap.describe(np.zeros((4, 4, 3), np.uint8), views, target.category)
        facts = parse_description(text, target.category)
        visible = cap.visible_ids(views)
        truth = object_facts(sg, target.id)
        assert set(facts.nearby) <= set(truth.nearby), text  # nothing made up
        shown = {sg.object(i).category for i in visible}
        assert all(n.category in shown for n in facts.nearby), text  # nothing unseen
        assert facts.get("color") == truth.get("color")
        oracle = OracleKnowledge(sg, target.id)
        proposals = OfflineAttributeProposer().propose([text], target.category, [])
        assert proposals and all(oracle.holds(a) for a in proposals), (text, proposals)
        descriptions[target.id] = (target.category, text)
    assert len(descriptions) >= 5
    # every proposed attribute of a single candidate is entailed by its own description
    nli = FactEntailmentModel()
    for category, text in list(descriptions.values())[:5]:
        props = OfflineAttributeProposer().propose([text], category, [])
        assert (score_matrix(nli, [text], props, category) > 0.9).all()
