"""Episode generation for ProcHouse: CoIN-style splits (seen, synonyms, unseen) and TextNav."""

from __future__ import annotations

import logging
import math
from collections import Counter

import numpy as np

from procompnav.errors import ConfigError
from procompnav.sim.prochouse.catalog import SYNONYMS
from procompnav.sim.prochouse.config import ProcHouseConfig
from procompnav.sim.prochouse.describe import describe, full_description
from procompnav.sim.prochouse.generator import generate_house
from procompnav.sim.prochouse.house import House
from procompnav.sim.prochouse.navgrid import NavGrid
from procompnav.sim.types import CameraSpec, Episode, Goal, TextGoal

__all__ = [
    "SEEN_CATEGORIES",
    "SPLITS",
    "SYNONYMS",
    "UNSEEN_CATEGORIES",
    "generate_episodes",
    "house_episodes",
    "split_categories",
]

logger = logging.getLogger(__name__)

#: Target categories of the "seen" splits (the CoIN-Bench split idea: objects also in training).
SEEN_CATEGORIES: tuple[str, ...] = (
    "bed",
    "book",
    "box",
    "cabinet",
    "chair",
    "counter",
    "desk",
    "lamp",
    "nightstand",
    "picture",
    "pillow",
    "plant",
    "shelf",
    "sink",
    "sofa",
    "table",
    "toilet",
    "towel",
    "tv",
    "vase",
    "bag",
)
#: Target categories of ``val_unseen``: disjoint from the seen set.
UNSEEN_CATEGORIES: tuple[str, ...] = (
    "armchair",
    "basket",
    "bathtub",
    "bench",
    "bottle",
    "bowl",
    "candle",
    "clock",
    "coffee table",
    "cup",
    "dresser",
    "jar",
    "laptop",
    "mirror",
    "ottoman",
    "plate",
    "refrigerator",
    "shoe",
    "speaker",
    "stool",
    "stove",
    "toy",
    "tv stand",
    "wardrobe",
    "washing machine",
)
#: The query word on ``val_seen_synonyms`` (canonical category -> synonym).
#: Splits per benchmark.
SPLITS: dict[str, tuple[str, ...]] = {
    "coin": ("val_seen", "val_seen_synonyms", "val_unseen"),
    "textnav": ("val",),
}
_SPLIT_CODE = {"val_seen": 1, "val_seen_synonyms": 2, "val_unseen": 3, "val": 4}


def split_categories(benchmark: str, split: str) -> tuple[str, ...]:
    """Target categories of a split (TextNav: all of them).

    Raises:
        ConfigError: unknown benchmark or split.
    """
    if benchmark not in SPLITS or split not in SPLITS[benchmark]:
        raise ConfigError(f"unknown split {benchmark}:{split}; known: {SPLITS}")
    if benchmark == "textnav":
        return SEEN_CATEGORIES + UNSEEN_CATEGORIES
    return UNSEEN_CATEGORIES if split == "val_unseen" else SEEN_CATEGORIES


def _camera_spec(
    house: House, instance_id: int, vps: np.ndarray, vis: np.ndarray, cfg: ProcHouseConfig
) -> CameraSpec:
    """A camera at the best view point (most of the object seen, then farthest) aimed at its centre."""
    obj = house.scene_graph.object(instance_id)
    c = np.array(obj.center)
    dist = np.hypot(vps[:, 0] - c[0], vps[:, 1] - c[1])
    best = int(np.lexsort((dist, vis))[-1])
    x, y = vps[best]
    yaw = math.atan2(c[1] - y, c[0] - x) % (2 * math.pi)
    pitch = math.atan2(c[2] - cfg.camera_height, max(dist[best], 1e-6))
    return CameraSpec(
        (round(float(x), 4), round(float(y), 4), cfg.camera_height),
        round(yaw, 6),
        round(pitch, 6),
        cfg.target_image_hfov_deg,
        False,
    )


def house_episodes(
    house: House,
    grid: NavGrid,
    cfg: ProcHouseConfig,
    benchmark: str,
    split: str,
    n: int,
    rng: np.random.Generator,
) -> list[Episode]:
    """Up to ``n`` episodes in one house; every target category has >= 2 instances (CoIN condition).

    Start positions are main-component cells at least ``cfg.min_start_distance`` (geodesic) from
    the goal's view points.
    """
    sg = house.scene_graph
    allowed = set(split_categories(benchmark, split))
    counts = Counter(o.category for o in sg.objects)
    targets = [o for o in sg.objects if o.category in allowed and counts[o.category] >= 2]
    episodes: list[Episode] = []
    rows, cols = np.nonzero(grid.main)
    cells = grid.cell_center(rows, cols)
    used_categories: Counter[str] = Counter()
    for k in rng.permutation(len(targets)):
        if len(episodes) >= n:
            break
        obj = targets[int(k)]
        if used_categories[obj.category] >= max(1, n // 3):  # spread episodes over categories
            continue
        vps, vis = grid.view_points(obj.id, cfg.view_point_radius, cfg.camera_height)
        if len(vps) == 0:
            continue
        field = grid.distance_field(vps)
        d = field[rows, cols]
        ok = np.isfinite(d) & (d >= cfg.min_start_distance)
        if not ok.any():
            continue
        pick = int(rng.choice(np.nonzero(ok)[0]))
        start = cells[pick]
        others = [o for o in sg.of_category(obj.category) if o.id != obj.id]
        name = SYNONYMS[obj.category] if split == "val_seen_synonyms" else obj.category
        room = sg.room(obj.room)
        goal = Goal(
            object_id=obj.id,
            position=tuple(round(v, 4) for v in obj.center),  # type: ignore[arg-type]
            view_points=tuple((round(float(p[0]), 4), round(float(p[1]), 4)) for p in vps),
            distractors=tuple(tuple(round(v, 4) for v in o.center) for o in others),  # type: ignore[misc]
            distractor_ids=tuple(o.id for o in others),
            room=room.type if room else "",
        )
        intrinsic, extrinsic = describe(sg, obj.id, name)
        textnav = benchmark == "textnav"
        episodes.append(
            Episode(
                episode_id=f"{split}-{house.scene_id}-{len(episodes)}",
                scene_id=house.scene_id,
                object_category=name,
                goal=goal,
                start_position=(round(float(start[0]), 4), round(float(start[1]), 4)),
                start_yaw=round(float(rng.uniform(0, 2 * math.pi)), 6),
                instruction=full_description(sg, obj.id, name),
                instruction_input=f"Find the {name}",
                camera_spec=_camera_spec(house, obj.id, vps, vis, cfg),
                text_goal=TextGoal(intrinsic, extrinsic) if textnav else None,
                benchmark=benchmark,
                split=split,
                canonical_category=obj.category,
                geodesic_distance=round(float(d[pick]), 4),
                max_steps=cfg.textnav_max_steps if textnav else cfg.max_steps,
                info={"room_id": obj.room, "view_point_iou": [round(float(v), 4) for v in vis]},
            )
        )
        used_categories[obj.category] += 1
    return episodes


def house_seeds(seed: int):
    """The house seeds a split of ``seed`` draws from: ``seed * 1000 + k``, k = 0, 1, ..."""
    k = 0
    while True:
        yield seed * 1000 + k
        k += 1


def generate_episodes(
    benchmark: str, split: str, n_episodes: int, seed: int, cfg: ProcHouseConfig | None = None
) -> tuple[list[Episode], dict[str, House]]:
    """Generate ``n_episodes`` episodes over as many houses as needed (deterministic in ``seed``).

    Returns:
        The episodes and the houses they play in, by scene id.

    Raises:
        ConfigError: unknown split, or 50 houses in a row gave no episode.
    """
    cfg = cfg or ProcHouseConfig()
    split_categories(benchmark, split)
    episodes: list[Episode] = []
    houses: dict[str, House] = {}
    barren = 0
    for hseed in house_seeds(seed):
        if len(episodes) >= n_episodes:
            break
        house = generate_house(hseed, cfg.house)
        grid = NavGrid(house, cfg.agent_radius, cfg.agent_height, cfg.nav_grid_resolution)
        rng = np.random.default_rng([hseed, _SPLIT_CODE[split], 7])
        new = house_episodes(
            house, grid, cfg, benchmark, split, min(cfg.episodes_per_house, n_episodes - len(episodes)), rng
        )
        barren = 0 if new else barren + 1
        if barren >= 50:
            raise ConfigError(
                f"{benchmark}:{split}: 50 houses in a row gave no episode; check the HouseConfig"
            )
        if new:
            houses[house.scene_id] = house
            episodes.extend(new)
    logger.info("%s:%s: %d episodes in %d houses", benchmark, split, len(episodes), len(houses))
    return episodes, houses
