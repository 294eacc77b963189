"""One forward step against an obstacle on both simulators: how far each moves the agent.

From random free poses close to obstacles (within ``--near`` m beyond the agent radius) of a few
ProcHouse houses, each with a random heading, one ``move_forward`` on the ProcHouse simulator
(grid collision test, axis-aligned sliding) and on habitat-sim (navmesh, habitat's sliding along
its border). Prints the displacement when either simulator shortened the step, and how often each
did. Needs habitat_sim.

Usage: python benchmarks/habitat_sliding.py [--poses 400] [--near 0.15]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
from typing import Any

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--poses", type=int, default=400)
    ap.add_argument("--near", type=float, default=0.15)
    ap.add_argument("--dataset", default="prochouse:val_seen?n=20")
    ap.add_argument("--scenes-dir", default=None)
    args = ap.parse_args()

    from procompnav.sim.datasets import load_dataset
    from procompnav.sim.prochouse.config import ProcHouseConfig
    from procompnav.sim.prochouse.navgrid import point_rect_distance
    from procompnav.sim.types import Action

    cfg = ProcHouseConfig(width=16, height=16, renderer="raycast")  # one GL context per process: habitat's
    ds = load_dataset(
        args.dataset, cache_dir=args.scenes_dir, config=dataclasses.replace(cfg, renderer="moderngl")
    )
    native: Any = ds.make_simulator(cfg)  # a ProcHouseSimulator: its navgrid gives the free poses
    habitat = ds.make_simulator(dataclasses.replace(cfg, backend="habitat"))
    rng = np.random.default_rng(0)
    scenes = sorted({e.scene_id: e for e in ds.episodes}.values(), key=lambda e: e.scene_id)
    moved_n, moved_h, short_n, short_h, skipped = [], [], 0, 0, 0
    step, radius = cfg.forward_step, cfg.agent_radius
    for k in range(args.poses):
        episode = scenes[k % len(scenes)]
        native.reset(episode)
        grid = native.navgrid
        rows, cols = np.nonzero(grid.main)
        for _ in range(200):
            j = rng.integers(len(rows))
            xy = grid.cell_center(rows[j : j + 1], cols[j : j + 1])[0]
            clearance = float(point_rect_distance(xy[None], grid.obstacle_rects).min()) - radius
            if 0.0 <= clearance <= args.near:
                break
        yaw = float(rng.uniform(0, 2 * math.pi))
        probe = dataclasses.replace(
            episode, start_position=(float(xy[0]), float(xy[1])), start_yaw=yaw, info={}
        )
        try:
            a0, b0 = native.reset(probe), habitat.reset(probe)
        except Exception:  # noqa: BLE001 - a start off the navmesh: not a pose both can take
            skipped += 1
            continue
        a1, b1 = native.step(Action.MOVE_FORWARD), habitat.step(Action.MOVE_FORWARD)
        dn = math.hypot(a1.pose.x - a0.pose.x, a1.pose.y - a0.pose.y)
        dh = math.hypot(b1.pose.x - b0.pose.x, b1.pose.y - b0.pose.y)
        if dn < step - 1e-3 or dh < step - 1e-3:
            moved_n.append(dn)
            moved_h.append(dh)
            short_n += dn < step - 1e-3
            short_h += dh < step - 1e-3
    n = len(moved_n)
    print(
        f"{args.poses} poses within {args.near} m of an obstacle ({skipped} skipped: start off the navmesh)"
    )
    print(f"steps shortened: ProcHouse {short_n}, habitat-sim {short_h}, either {n}")
    if n:
        print(
            f"displacement when either shortened (m, of {step}): ProcHouse mean {statistics.fmean(moved_n):.3f} "
            f"(blocked outright {sum(d < 1e-3 for d in moved_n)}), habitat-sim mean {statistics.fmean(moved_h):.3f} "
            f"(blocked outright {sum(d < 1e-3 for d in moved_h)})"
        )


if __name__ == "__main__":
    main()
