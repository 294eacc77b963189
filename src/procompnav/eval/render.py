"""``procompnav dataset render``: a rendered frame and a top-down map of a ProcHouse scene or episode."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from procompnav.errors import DatasetError

__all__ = ["render_target"]


def _split_target(target: str) -> tuple[str, str | None]:
    """``"prochouse:val_seen/3"`` -> (dataset spec, episode); ``"prochouse-s3"`` -> (scene, None)."""
    if ":" in target or Path(target.rsplit("/", 1)[0]).is_dir():
        spec, _, ep = target.rpartition("/")
        if not spec:
            return target, "0"
        return spec, ep or "0"
    return target, None


def _scene_episode(scene_id: str, cfg: Any) -> Any:
    """A stand-in episode that places the agent at the house centre (snapped to free floor)."""
    from procompnav.sim.prochouse.generator import generate_house, seed_of_scene
    from procompnav.sim.prochouse.navgrid import NavGrid
    from procompnav.sim.types import Episode, Goal

    seed = seed_of_scene(scene_id)
    if seed is None:
        raise DatasetError(
            f"{scene_id!r} is neither a ProcHouse scene id ('prochouse-s<seed>') nor DATASET/EPISODE "
            "(e.g. prochouse:val_seen/0)"
        )
    house = generate_house(seed, cfg.house)
    grid = NavGrid(house, cfg.agent_radius, cfg.agent_height, cfg.nav_grid_resolution)
    start = grid.cell_center(*grid.snap(np.array([[house.width / 2, house.depth / 2]])))[0]
    xy = (float(start[0]), float(start[1]))
    goal = Goal(object_id=0, position=(*xy, 0.0), view_points=(xy,))
    return Episode(
        episode_id=f"{scene_id}-view",
        scene_id=scene_id,
        object_category="",
        goal=goal,
        start_position=xy,
        start_yaw=0.0,
    )


def _most_open_heading(sim: Any, episode: Any) -> Any:
    """``episode`` turned to the start heading (in the embodiment's turn-angle steps) that sees farthest.

    A scene's stand-in start faces +x, often a wall a few centimetres away; the heading with the
    largest mean depth (no return counts as the sensor range) shows the room instead.
    """
    import dataclasses
    import math

    from procompnav.sim.types import Action

    body = sim.embodiment  # ProcHouse or habitat: the same spec either way
    depth_max = float(body.depth_max)

    def openness(obs: Any) -> float:
        depth = np.asarray(obs.depth, dtype=np.float64)
        return float(np.where(depth > 0, depth, depth_max).mean())

    scores = [openness(sim.reset(episode))]
    turns = max(1, round(360.0 / float(body.turn_angle)))
    for _ in range(turns - 1):
        scores.append(openness(sim.step(Action.TURN_LEFT)))
    best = int(np.argmax(scores))
    yaw = float(episode.start_yaw) + best * math.radians(float(body.turn_angle))
    return dataclasses.replace(episode, start_yaw=math.atan2(math.sin(yaw), math.cos(yaw)))


def render_target(target: str, out_dir: str | Path, cfg: Any = None) -> list[Path]:
    """Render ``target`` (a scene id, or ``DATASET/EPISODE_ID_OR_INDEX``) into ``out_dir``.

    Writes ``<name>_frame.png`` (RGB | depth | instance ids at the start pose; for a scene id,
    at the house centre facing the most open of the turn headings),
    ``<name>_topdown.png`` (labelled map; the episode's target, distractors and start drawn) and,
    for episodes with a camera spec, ``<name>_target.png`` (the user's target image).

    Raises:
        DatasetError: unknown scene, dataset or episode.
    """
    from procompnav.config import load_config
    from procompnav.eval.worker import dataset_episodes, load_dataset_from_spec
    from procompnav.sim.prochouse.simulator import ProcHouseSimulator
    from procompnav.sim.prochouse.viz import render_frame_png, render_topdown_png

    cfg = cfg or load_config()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    spec, ep_key = _split_target(target)
    if ep_key is None:
        episode, draw_episode = _scene_episode(spec, cfg.sim), False
        sim = ProcHouseSimulator(cfg.sim)
        episode = _most_open_heading(sim, episode)
    else:
        ds = load_dataset_from_spec(spec, None, None, cfg)
        eps = dataset_episodes(ds)
        chosen = [e for e in eps if str(e.episode_id) == ep_key]
        if not chosen and ep_key.isdigit() and int(ep_key) < len(eps):
            chosen = [eps[int(ep_key)]]
        if not chosen:
            raise DatasetError(
                f"no episode {ep_key!r} in {spec!r} ({len(eps)} episodes; give an id or an index)"
            )
        episode, draw_episode = chosen[0], True
        sim = ds.make_simulator(cfg.sim)
    name = "".join(c if c.isalnum() or c in "._-" else "_" for c in str(episode.episode_id))
    try:
        obs = sim.reset(episode)
        files = [render_frame_png(obs, out / f"{name}_frame.png")]
        files.append(
            render_topdown_png(sim.house, out / f"{name}_topdown.png", episode if draw_episode else None)
        )
        if draw_episode and episode.camera_spec is not None:
            from PIL import Image

            target_path = out / f"{name}_target.png"
            Image.fromarray(sim.render_target_image(episode, 256, 256)).save(target_path)
            files.append(target_path)
    finally:
        sim.close()
    return files
