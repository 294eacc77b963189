"""Navigation benchmark: per-step cost of mapping + frontiers + planning, and exploration coverage on ProcHouse.

Usage:
    python benchmarks/bench_navigation.py                     # timing on 3 large houses + coverage on 20
    python benchmarks/bench_navigation.py --houses 5 --steps 300 --hfov 79
    python benchmarks/bench_navigation.py --set rotation_turns=0   # any ExplorationConfig override
    python benchmarks/bench_navigation.py --pairs 50              # point-goal planner pairs
    python benchmarks/bench_navigation.py --save-frames /tmp/nav_frames.npz   # frames for other mappers

Timing runs on one core (thread pools pinned to 1, CPU affinity to one core where supported);
only the Explorer's own calls are timed, never the renderer. Ground truth (navgrid, instance ids)
is used for scoring only.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402

import numpy as np  # noqa: E402

import procompnav.navigation.explorer as explorer_mod  # noqa: E402
from procompnav.cfg import override  # noqa: E402
from procompnav.core.embodiment import Embodiment  # noqa: E402
from procompnav.navigation.config import ExplorationConfig  # noqa: E402
from procompnav.navigation.explorer import Explorer  # noqa: E402
from procompnav.navigation.maps import GridMap  # noqa: E402
from procompnav.sim.prochouse.config import ProcHouseConfig  # noqa: E402
from procompnav.sim.prochouse.generator import generate_house  # noqa: E402
from procompnav.sim.prochouse.simulator import ProcHouseSimulator  # noqa: E402
from procompnav.sim.types import Action, Episode, Goal  # noqa: E402

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives

TIMERS: dict[str, list[float]] = defaultdict(list)


def timed(name, fn):
    def wrapper(*args, **kwargs):
        t = time.thread_time()  # CPU time of this thread: robust to other processes on the machine
        out = fn(*args, **kwargs)
        TIMERS[name].append(time.thread_time() - t)
        return out

    return wrapper


# Component timers (the benchmark wraps the functions; the library is unchanged).
GridMap.update = timed("map_update", GridMap.update)  # type: ignore[method-assign]
explorer_mod.FrontierCache.__call__ = timed("frontiers", explorer_mod.FrontierCache.__call__)  # type: ignore[method-assign]
explorer_mod.plan_from = timed("plan", explorer_mod.plan_from)


def episode(scene, start, yaw=0.0, goal=(1.0, 1.0), steps=500):
    g = Goal(0, (goal[0], goal[1], 0.0), ((float(goal[0]), float(goal[1])),))
    return Episode("bench", scene, "x", g, (float(start[0]), float(start[1])), yaw, max_steps=steps + 1)


def load(sim, seed):
    scene = f"prochouse-s{seed}"
    try:
        sim.reset(episode(scene, (1.0, 1.0)))
    except Exception:
        pass  # the probe start may be blocked; the house and its grid are loaded anyway
    return scene, sim.navgrid


def random_start(grid, rng):
    rr, cc = np.nonzero(grid.main)
    i = rng.integers(len(rr))
    return grid.cell_center(rr[i : i + 1], cc[i : i + 1])[0]


def explore_house(sim, cfg, seed, steps, rng, frames=None):
    """Run one exploration episode; return (stats dict, per-step explorer seconds)."""
    scene, grid = load(sim, seed)
    start = random_start(grid, rng)
    obs = sim.reset(episode(scene, start, float(rng.uniform(-math.pi, math.pi)), steps=steps))
    sg = sim.scene_graph
    cats = defaultdict(list)
    for o in sg.objects:
        if not o.small:
            cats[o.category].append(o.id)
    multi = {c: ids for c, ids in cats.items() if len(ids) >= 2}
    target = max(multi, key=lambda c: len(multi[c])) if multi else None
    ex = Explorer(cfg, BODY, rng=np.random.default_rng(seed))
    ex.reset(target or "x")
    seen_px: dict[int, int] = defaultdict(int)
    per_step, wall, collisions, done = [], [], 0, steps
    for k in range(steps):
        if obs.instance_ids is not None:
            ids, counts = np.unique(obs.instance_ids, return_counts=True)
            for i, c in zip(ids.tolist(), counts.tolist(), strict=True):
                seen_px[i] = max(seen_px[i], c)
        if frames is not None:
            frames.append((obs.depth.copy(), obs.camera_to_world.copy(), obs.pose))
        t, w = time.thread_time(), time.perf_counter()
        ex.observe(obs)
        a = ex.explore()
        per_step.append(time.thread_time() - t)
        wall.append(time.perf_counter() - w)
        if a is None:
            done = k
            break
        obs = sim.step(a)
        collisions += obs.collided
    rr, cc = np.nonzero(grid.main)
    xy = grid.cell_center(rr, cc)
    cells = ex.map.world_to_cell(xy)
    ok = ex.map.in_bounds(cells)
    cov = np.zeros(len(xy), bool)
    cov[ok] = ex.map.explored[cells[ok, 0], cells[ok, 1]]
    min_px = max(20, int(0.0005 * obs.depth.size))  # "seen" = at least this many pixels in one frame
    seen = {i for i, c in seen_px.items() if c >= min_px}
    furniture = [o.id for o in sg.objects if not o.small]
    stats = {
        "seed": seed,
        "area_m2": float(grid.main.sum() * grid.resolution**2),
        "coverage": float(cov.mean()),
        "target": target,
        "target_seen": (sum(i in seen for i in multi[target]) / len(multi[target]))
        if target
        else float("nan"),
        "furniture_seen": sum(i in seen for i in furniture) / max(len(furniture), 1),
        "collisions": collisions,
        "steps": done,
        "rotate_steps": ex.trace.modes.count("rotate"),
        "blacklists": len(ex.trace.blacklisted),
        "wall": wall,
    }
    return stats, per_step


def bench_timing(args, cfg):
    sim = ProcHouseSimulator(
        ProcHouseConfig(
            width=256, height=256, hfov_deg=args.hfov, camera_pitch_deg=args.pitch, lp_num_threads=1
        )
    )
    sizes = []
    for seed in range(1, args.scan + 1):
        h = generate_house(seed, sim.config.house)
        sizes.append((h.width * h.depth, seed))
    sizes.sort(reverse=True)
    seeds = [s for a, s in sizes if a <= 250.0][: args.timing_houses]
    TIMERS.clear()
    rng = np.random.default_rng(0)
    frames = [] if args.save_frames else None
    all_steps, all_wall = [], []
    for seed in seeds:
        stats, per_step = explore_house(sim, cfg, seed, args.steps, rng, frames)
        all_steps += per_step
        all_wall += stats["wall"]
        area = {s: a for a, s in sizes}[seed]
        print(
            f"  timing house s{seed}: footprint {area:.0f} m², "
            f"navigable {stats['area_m2']:.0f} m², coverage {stats['coverage']:.2f}"
        )
    ms = np.array(all_steps) * 1e3
    wall = np.array(all_wall) * 1e3
    print(f"per-step Explorer.observe+explore at 256x256 depth, one core, {len(ms)} steps (CPU time):")
    print(
        f"  median {np.median(ms):.2f} ms   mean {ms.mean():.2f} ms   p90 {np.percentile(ms, 90):.2f} ms   max {ms.max():.1f} ms"
        f"   (wall-clock median {np.median(wall):.2f} ms, load average {os.getloadavg()[0]:.1f})"
    )
    for name in ("map_update", "frontiers", "plan"):
        v = np.array(TIMERS[name]) * 1e3
        if not len(v):  # e.g. no plan in a few steps
            print(f"  {name:<11} calls    0")
            continue
        print(
            f"  {name:<11} calls {len(v):4d}  median {np.median(v):.2f} ms  mean {v.mean():.2f} ms  p90 {np.percentile(v, 90):.2f} ms"
        )
    if frames is not None:
        intr = sim.intrinsics
        np.savez_compressed(
            args.save_frames,
            depth=np.stack([f[0] for f in frames]),
            c2w=np.stack([f[1] for f in frames]),
            intr=np.array([intr.width, intr.height, intr.fx, intr.fy, intr.cx, intr.cy]),
        )
        print(f"  saved {len(frames)} frames to {args.save_frames}")
    sim.close()


def make_sim(args):
    """The simulator of the coverage and point-goal runs (image size, FOV and pitch from the flags)."""
    return ProcHouseSimulator(
        ProcHouseConfig(
            width=args.size,
            height=args.size,
            hfov_deg=args.hfov,
            camera_pitch_deg=args.pitch,
            lp_num_threads=1,
        )
    )


def bench_coverage(args, cfg):
    sim = make_sim(args)
    rng = np.random.default_rng(1)
    rows = []
    for seed in range(1, args.houses + 1):
        stats, _ = explore_house(sim, cfg, seed, args.steps, rng)
        rows.append(stats)
        print(
            f"  s{seed:<3} area {stats['area_m2']:6.1f} m²  coverage {stats['coverage']:.2f}  "
            f"{stats['target']}: {stats['target_seen']:.2f}  furniture {stats['furniture_seen']:.2f}  "
            f"collisions {stats['collisions']}  rotate steps {stats['rotate_steps']}  blacklists {stats['blacklists']}"
        )
    cov = np.array([r["coverage"] for r in rows])
    tgt = np.array([r["target_seen"] for r in rows])
    fur = np.array([r["furniture_seen"] for r in rows])
    print(
        f"coverage over {len(rows)} houses, {args.steps} steps, hfov {args.hfov}°: free area seen "
        f"mean {cov.mean():.3f} (median {np.median(cov):.3f}, min {cov.min():.3f}); target-category instances "
        f"seen {np.nanmean(tgt):.3f}; furniture instances seen {fur.mean():.3f}; collisions/episode "
        f"{np.mean([r['collisions'] for r in rows]):.1f}"
    )
    sim.close()


def first_collision_kind(sim, ex, pose, seen_px):
    """Why a forward move from ``pose`` was blocked (ground truth, for the report only).

    "never in view": the furniture hit was in no frame before; "seen, part hit unmapped": it was
    (>= 20 pixels) but the agent's map has no obstacle cell of it within 0.45 m of the agent;
    "mapped": it has; "wall or door frame": no furniture within 0.2 m of the step.
    """
    ahead = np.array([pose.x + 0.25 * math.cos(pose.yaw), pose.y + 0.25 * math.sin(pose.yaw)])
    best = (math.inf, None)
    for o in sim.scene_graph.objects:
        if not o.small:
            dx = max(o.bbox_min[0] - ahead[0], 0.0, ahead[0] - o.bbox_max[0])
            dy = max(o.bbox_min[1] - ahead[1], 0.0, ahead[1] - o.bbox_max[1])
            best = min(best, (math.hypot(dx, dy), o), key=lambda t: t[0])
    d, obj = best
    if obj is None or d > 0.2:
        return "wall or door frame"
    if seen_px.get(obj.id, 0) < 20:
        return "never in view"
    corners = np.array([obj.bbox_min[:2], obj.bbox_max[:2]])
    (r0, c0), (r1, c1) = np.clip(ex.map.world_to_cell(corners), 0, ex.map.size - 1)
    rr, cc = np.nonzero(ex.map.obstacle[r0 : r1 + 1, c0 : c1 + 1])
    if rr.size:
        xy = ex.map.cell_to_world(np.stack([rr + r0, cc + c0], axis=1))
        if np.hypot(xy[:, 0] - pose.x, xy[:, 1] - pose.y).min() < 0.45:
            return "mapped"
    return "seen, part hit unmapped"


def bench_pairs(args, cfg):
    sim = make_sim(args)
    rng = np.random.default_rng(0)
    succ = clean = 0
    steps = []
    kinds: dict[str, int] = defaultdict(int)
    for k in range(args.pairs):
        scene, grid = load(sim, 1 + k // 2)
        while True:
            a, b = random_start(grid, rng), random_start(grid, rng)
            d0 = grid.lookup(grid.distance_field(b[None]), a[None])[0]
            if 3.0 < d0 < 15.0:
                break
        obs = sim.reset(episode(scene, a, float(rng.uniform(-math.pi, math.pi)), goal=b))
        ex = Explorer(override(cfg, {"approach.stop_radius": 0.5}), BODY)
        ex.reset("x")
        coll = 0
        seen_px: dict[int, int] = defaultdict(int)
        for s in range(500):
            n_steps = s + 1
            ids, counts = np.unique(obs.instance_ids, return_counts=True)
            for i, c in zip(ids.tolist(), counts.tolist(), strict=True):
                seen_px[i] = max(seen_px[i], c)
            ex.observe(obs)
            act = ex.approach(np.array([b]))
            pose = sim.pose
            obs = sim.step(act)
            if obs.collided and coll == 0:
                kinds[first_collision_kind(sim, ex, pose, seen_px)] += 1
            coll += obs.collided
            if act == Action.STOP or sim.episode_over:
                break
        m = sim.measure()
        succ += m.success
        clean += m.success and coll == 0
        steps.append(n_steps)
    print(
        f"point-goal pairs ({args.pairs}, hfov {args.hfov}°, pitch {args.pitch}°, 3-15 m geodesic): "
        f"success {succ / args.pairs:.3f}, success without any collision {clean / args.pairs:.3f}, "
        f"median steps {np.median(steps):.0f}"
    )
    print(
        "  first collision of a pair, by what was hit: "
        + (", ".join(f"{k} {v}" for k, v in sorted(kinds.items())) or "none")
    )
    sim.close()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--houses", type=int, default=20, help="houses for the coverage run (seeds 1..N)")
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--hfov", type=float, default=30.0, help="paper §3: 30° FOV")
    p.add_argument("--size", type=int, default=256, help="image size of the coverage run")
    p.add_argument("--pitch", type=float, default=0.0, help="camera pitch in degrees (negative: down)")
    p.add_argument("--timing-houses", type=int, default=3)
    p.add_argument("--scan", type=int, default=30, help="seeds scanned to find the largest houses")
    p.add_argument("--pairs", type=int, default=0, help="point-goal planner pairs (0 = skip)")
    p.add_argument("--skip-timing", action="store_true")
    p.add_argument("--skip-coverage", action="store_true")
    p.add_argument("--save-frames", default="")
    p.add_argument("--set", action="append", default=[], help="ExplorationConfig override key=value")
    args = p.parse_args()
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        except OSError:
            pass
    cfg = override(ExplorationConfig(), args.set)
    if not args.skip_timing:
        bench_timing(args, cfg)
    if not args.skip_coverage:
        bench_coverage(args, cfg)
    if args.pairs:
        bench_pairs(args, cfg)


if __name__ == "__main__":
    main()
