"""ProcHouse generation speed: house + navigable grid + view points + geodesics per house; a split.

Usage: python benchmarks/bench_generate.py [--houses 10] [--episodes 100]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--houses", type=int, default=10)
    ap.add_argument("--episodes", type=int, default=100)
    args = ap.parse_args()

    from procompnav.sim.datasets import dataset_stats, generate_dataset
    from procompnav.sim.prochouse.config import ProcHouseConfig
    from procompnav.sim.prochouse.episodes import house_episodes
    from procompnav.sim.prochouse.generator import generate_house
    from procompnav.sim.prochouse.navgrid import NavGrid

    cfg = ProcHouseConfig()
    generate_house(0)  # warm imports
    gen, grid_t, eps_t, totals = [], [], [], []
    for seed in range(1, args.houses + 1):
        t0 = time.perf_counter()
        house = generate_house(seed, cfg.house)
        t1 = time.perf_counter()
        grid = NavGrid(house, cfg.agent_radius, cfg.agent_height, cfg.nav_grid_resolution)
        t2 = time.perf_counter()
        eps = house_episodes(
            house, grid, cfg, "coin", "val_seen", cfg.episodes_per_house, np.random.default_rng(seed)
        )
        t3 = time.perf_counter()
        gen.append(t1 - t0)
        grid_t.append(t2 - t1)
        eps_t.append(t3 - t2)
        totals.append(t3 - t0)
        print(
            f"house {seed}: {len(house.rooms)} rooms {house.width * house.depth:5.1f} m2 {len(house.scene_graph.objects):3d} objects "
            f"{len(eps)} episodes | generate {1000 * (t1 - t0):5.0f} ms  grid {1000 * (t2 - t1):4.0f} ms  "
            f"view points + geodesics {1000 * (t3 - t2):5.0f} ms"
        )
    print(
        f"per house (median): generate {1000 * np.median(gen):.0f} ms, grid {1000 * np.median(grid_t):.0f} ms, "
        f"view points + geodesics for {cfg.episodes_per_house} episodes {1000 * np.median(eps_t):.0f} ms, total {1000 * np.median(totals):.0f} ms"
    )
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        ds = generate_dataset("coin", "val_seen", args.episodes, 0, d, cfg)
        dt = time.perf_counter() - t
        print(
            f"{args.episodes}-episode val_seen split (generate + write scenes + write/read episodes): {dt:.1f} s"
        )
        print(json.dumps(dataset_stats(ds)))


if __name__ == "__main__":
    main()
