"""Episode generation: the CoIN condition, starts, descriptions, split properties, determinism."""

from __future__ import annotations

import pytest

from procompnav.sim.prochouse.config import ProcHouseConfig
from procompnav.sim.prochouse.episodes import SEEN_CATEGORIES, SYNONYMS, UNSEEN_CATEGORIES, generate_episodes
from procompnav.sim.prochouse.navgrid import NavGrid


@pytest.fixture(scope="module")
def cfg():
    from procompnav.sim.prochouse.config import HouseConfig

    return ProcHouseConfig(
        house=HouseConfig(min_rooms=4, max_rooms=6, max_area_m2=120.0), episodes_per_house=4
    )


@pytest.fixture(scope="module")
def seen(cfg):
    return generate_episodes("coin", "val_seen", 6, 2, cfg)


def test_seen_split_properties(seen, cfg):
    episodes, houses = seen
    assert len(episodes) == 6 and len({e.episode_id for e in episodes}) == 6
    for e in episodes:
        house = houses[e.scene_id]
        sg = house.scene_graph
        assert e.canonical_category in SEEN_CATEGORIES and e.object_category == e.canonical_category
        same = sg.of_category(e.canonical_category)
        assert len(same) >= 2 and len(e.goal.distractors) == len(same) - 1  # CoIN condition
        assert set(e.goal.distractor_ids) == {o.id for o in same} - {e.goal.object_id}
        assert e.instruction_input == f"Find the {e.object_category}"
        target = sg.object(e.goal.object_id)
        assert target.attributes["color"] in e.instruction and e.canonical_category in e.instruction
        assert e.geodesic_distance >= cfg.min_start_distance and e.max_steps == 500
        grid = NavGrid(house, cfg.agent_radius, cfg.agent_height, cfg.nav_grid_resolution)
        assert grid.in_main([e.start_position])[0] and grid.in_main(list(e.goal.view_points)).all()
        assert e.camera_spec is not None and e.camera_spec.hfov_deg == cfg.target_image_hfov_deg


def test_generation_is_deterministic(seen, cfg):
    again, _ = generate_episodes("coin", "val_seen", 6, 2, cfg)
    assert again == seen[0]


def test_synonym_split_uses_synonyms(cfg):
    episodes, _ = generate_episodes("coin", "val_seen_synonyms", 4, 2, cfg)
    for e in episodes:
        assert e.canonical_category in SEEN_CATEGORIES
        assert e.object_category == SYNONYMS[e.canonical_category] != e.canonical_category
        assert e.instruction_input == f"Find the {e.object_category}"


def test_unseen_split_is_disjoint(cfg):
    assert not set(SEEN_CATEGORIES) & set(UNSEEN_CATEGORIES)
    assert set(SYNONYMS) == set(SEEN_CATEGORIES)
    episodes, _ = generate_episodes("coin", "val_unseen", 4, 2, cfg)
    assert episodes and all(e.canonical_category in UNSEEN_CATEGORIES for e in episodes)


def test_textnav_split_has_text_goals(cfg):
    episodes, _ = generate_episodes("textnav", "val", 3, 2, cfg)
    for e in episodes:
        assert e.benchmark == "textnav" and e.max_steps == 1000 and e.text_goal is not None
        assert e.text_goal.intrinsic.startswith("A ") and "It is in the" in e.text_goal.extrinsic


def test_unknown_split_raises():
    from procompnav.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown split"):
        generate_episodes("coin", "train", 1, 0)
