"""Frames/s of ProcHouse's renderer and habitat-sim on the same ProcHouse house, poses and machine.

Two numbers per simulator, single process:

* ``render``: RGB + depth + instance ids from the same camera poses (random navigable points and
  headings), the renderer alone (ProcHouse: ``renderer.render``; habitat-sim: ``set_state`` and
  ``get_sensor_observations`` with its colour, depth and semantic sensors).
* ``step``: ``simulator.step`` of one fixed random action script through the ``Simulator``
  protocol (movement, collision/navmesh, observation, frame conversion), from the same start.

Needs habitat_sim (docs/habitat.md: the conda package with a GPU, or the CPU rig).

Usage: python benchmarks/bench_habitat.py [--frames 300] [--size 256] [--seed 3] [--steps 300]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time

import numpy as np


def _rate(times: list[float]) -> str:
    med = statistics.median(times)
    return f"{1.0 / med:7.1f} frames/s (median {1000 * med:.2f} ms, p90 {1000 * float(np.percentile(times, 90)):.2f} ms, n={len(times)})"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--hfov", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args()

    from procompnav.sim.habitat.frames import habitat_quat_from_yaw_pitch, world_to_habitat
    from procompnav.sim.habitat.prochouse import ProcHouseHabitatSimulator
    from procompnav.sim.prochouse.config import ProcHouseConfig
    from procompnav.sim.prochouse.generator import generate_house
    from procompnav.sim.prochouse.navgrid import NavGrid
    from procompnav.sim.prochouse.render import _context, camera_to_world, make_renderer
    from procompnav.sim.prochouse.scene_io import save_scene
    from procompnav.sim.prochouse.simulator import ProcHouseSimulator
    from procompnav.sim.types import Action, CameraIntrinsics, Episode, Goal

    cfg = ProcHouseConfig(width=args.size, height=args.size, hfov_deg=args.hfov)
    house = generate_house(args.seed, cfg.house)
    grid = NavGrid(house, cfg.agent_radius, cfg.agent_height, cfg.nav_grid_resolution)
    rows, cols = np.nonzero(grid.main)
    rng = np.random.default_rng(0)
    pick = rng.choice(len(rows), args.frames, replace=True)
    xy = grid.cell_center(rows[pick], cols[pick])
    yaws = rng.uniform(0, 2 * math.pi, args.frames)
    K = CameraIntrinsics.from_hfov(args.size, args.size, args.hfov)
    print(
        f"house {house.scene_id}: {len(house.rooms)} rooms, {len(house.scene_graph.objects)} objects, "
        f"{12 * len(house.boxes)} triangles; {args.size}x{args.size}, hfov {args.hfov:g}, "
        f"os.cpu_count()={os.cpu_count()}"
    )
    print(f"ProcHouse GL_RENDERER: {_context().info['GL_RENDERER']}")

    # ProcHouse first, then habitat-sim: two GL contexts cannot share one process (the one made
    # current last receives every draw), so habitat-sim's context is created after ProcHouse's work
    script = rng.choice([Action.MOVE_FORWARD] * 3 + [Action.TURN_LEFT, Action.TURN_RIGHT], args.steps)
    renderer = make_renderer(house, "moderngl", cfg.depth_max)
    poses = [
        camera_to_world((x, y, cfg.camera_height), yaw, 0.0) for (x, y), yaw in zip(xy, yaws, strict=True)
    ]
    for c2w in poses[:5]:
        renderer.render(c2w, K)
    times = []
    for c2w in poses:
        t = time.perf_counter()
        renderer.render(c2w, K)
        times.append(time.perf_counter() - t)
    print(f"render  ProcHouse moderngl (rgb+depth+ids): {_rate(times)}")
    renderer.release()

    with tempfile.TemporaryDirectory() as tmp:
        save_scene(house, tmp)
        start, goal_xy = xy[0], xy[1]
        episode = Episode(
            episode_id="bench",
            scene_id=house.scene_id,
            object_category="x",
            goal=Goal(
                object_id=0,
                position=(float(goal_xy[0]), float(goal_xy[1]), 0.0),
                view_points=((float(goal_xy[0]), float(goal_xy[1])),),
            ),
            start_position=(float(start[0]), float(start[1])),
            start_yaw=float(yaws[0]),
            max_steps=10_000,
            info={
                "habitat": {
                    "start_position": world_to_habitat((*start, 0.0)).tolist(),
                    "start_rotation": habitat_quat_from_yaw_pitch(float(yaws[0])).tolist(),
                    "view_points": [world_to_habitat((*goal_xy, 0.0)).tolist()],
                    "distractors": [],
                }
            },
        )

        def steps(name: str, sim) -> None:
            sim.reset(episode)
            times = []
            for action in script:
                t = time.perf_counter()
                obs = sim.step(action)
                _ = obs.rgb  # the ProcHouse frame is rendered on first read
                times.append(time.perf_counter() - t)
            print(f"step    {name:<12} (Simulator.step, rgb read): {_rate(times)}")

        native = ProcHouseSimulator(cfg, scenes_dir=tmp)
        steps("ProcHouse", native)
        native.close()

        hab = ProcHouseHabitatSimulator(cfg, tmp)
        hab.reset(episode)
        hs, agent = hab.hs, hab._sim.get_agent(0)
        print(f"habitat-sim {hs.__version__}: {hab.cuda.message}")
        states = []
        for (x, y), yaw in zip(xy, yaws, strict=True):
            state = hs.AgentState()
            state.position = world_to_habitat((x, y, 0.0)).astype(np.float32)
            state.rotation = hs.utils.common.quat_from_coeffs(habitat_quat_from_yaw_pitch(float(yaw)))
            states.append(state)
        for state in states[:5]:
            agent.set_state(state)
            hab._sim.get_sensor_observations()
        times = []
        for state in states:
            t = time.perf_counter()
            agent.set_state(state)
            hab._sim.get_sensor_observations()
            times.append(time.perf_counter() - t)
        print(f"render  habitat-sim (rgb+depth+semantic):   {_rate(times)}")
        steps("habitat-sim", hab)
        hab.close()


if __name__ == "__main__":
    main()
