"""ProcHouse rendering speed: median/p90 ms per frame (moderngl EGL and the numpy ray caster).

Usage: python benchmarks/bench_render.py [--frames 200] [--seed 0] [--threads 0]
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--raycast-frames", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0, help="LP_NUM_THREADS for llvmpipe (0 = Mesa default)")
    args = ap.parse_args()
    if args.threads:
        os.environ["LP_NUM_THREADS"] = str(args.threads)

    from procompnav.sim.prochouse.generator import generate_house
    from procompnav.sim.prochouse.navgrid import NavGrid
    from procompnav.sim.prochouse.render import _context, camera_to_world, make_renderer
    from procompnav.sim.types import CameraIntrinsics

    house = generate_house(args.seed)
    grid = NavGrid(house, 0.18, 1.41, 0.05)
    rows, cols = np.nonzero(grid.main)
    rng = np.random.default_rng(0)
    pick = rng.choice(len(rows), args.frames, replace=True)
    xy = grid.cell_center(rows[pick], cols[pick])
    poses = [camera_to_world((x, y, 1.31), rng.uniform(0, 2 * math.pi), 0.0) for x, y in xy]
    print(
        f"house {house.scene_id}: {len(house.rooms)} rooms, {len(house.scene_graph.objects)} objects, "
        f"{len(house.boxes)} boxes, {12 * len(house.boxes)} triangles"
    )
    try:
        ctx = _context()
        print(
            f"GL_RENDERER: {ctx.info['GL_RENDERER']}  LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'default')}"
        )
        kinds = ["moderngl", "raycast"]
    except Exception as exc:  # noqa: BLE001 - report and go on with the fallback
        print(f"moderngl unavailable: {exc}")
        kinds = ["raycast"]
    for kind in kinds:
        r = make_renderer(house, kind)
        for w, h in ((256, 256), (640, 480)):
            K = CameraIntrinsics.from_hfov(w, h, 30.0)
            n = args.frames if kind == "moderngl" else args.raycast_frames
            for c2w in poses[:3]:
                r.render(c2w, K)  # warm-up (shader JIT, framebuffer)
            times = []
            for c2w in poses[:n]:
                t = time.perf_counter()
                r.render(c2w, K)
                times.append((time.perf_counter() - t) * 1000)
            print(
                f"{kind:9s} {w}x{h}: median {np.median(times):6.2f} ms  p90 {np.percentile(times, 90):6.2f} ms  ({n} frames)"
            )
        r.release()


if __name__ == "__main__":
    main()
