"""Pool construction: speed of association and per-step updates, and pool quality on ProcHouse episodes.

Usage:
    python benchmarks/bench_perception.py                 # everything, 50 episodes
    python benchmarks/bench_perception.py --episodes 10 --steps 300
    python benchmarks/bench_perception.py --only speed

Numbers printed:
* association of one detection against a pool of 20 candidates (median/p90 ms), the App. B rule
  with cached trees, once with candidates spread over a room and once all within eps of each
  other's boxes (no box skipping possible);
* the whole perception update per step (ground-truth detector + CandidatePool.update) at 256x256
  on ProcHouse, driven by the navigation Explorer;
* pool quality per configuration over the same observation streams: candidates per detected
  instance (over-segmentation), candidates mixing instances (under-segmentation), and the
  fraction of targets / same-category instances that end up in the pool.
"""

from __future__ import annotations

import argparse
import collections
import time

import numpy as np

from procompnav.core.embodiment import Embodiment
from procompnav.perception.association import CloudIndex, assign, merge_clouds
from procompnav.perception.backproject import voxel_downsample
from procompnav.perception.config import PoolConfig
from procompnav.perception.pool import CandidatePool

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives


def _box_surface(lo, hi, step=0.01):
    """Points on the faces of an axis-aligned box, voxelised at 5 cm (what a merged cloud looks like)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pts = []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        ua = np.arange(lo[a], hi[a], step)
        ub = np.arange(lo[b], hi[b], step)
        ga, gb = np.meshgrid(ua, ub)
        for value in (lo[axis], hi[axis]):
            p = np.empty((ga.size, 3))
            p[:, axis], p[:, a], p[:, b] = value, ga.ravel(), gb.ravel()
            pts.append(p)
    return voxel_downsample(np.concatenate(pts).astype(np.float32), 0.05)


def bench_association(n_candidates=20, repeats=300, seed=0):
    rng = np.random.default_rng(seed)
    cfg = PoolConfig()
    out = {}
    for layout in ("room", "packed"):
        spread = 6.0 if layout == "room" else 0.3
        cands = []
        for cid in range(1, n_candidates + 1):
            lo = np.array([rng.uniform(0, spread), rng.uniform(0, spread), 0.0])
            size = rng.uniform([0.4, 0.4, 0.5], [1.2, 0.8, 1.2])
            cands.append((cid, CloudIndex(_box_surface(lo, lo + size))))
        target = cands[n_candidates // 2][1].points
        # a detection: the visible half of one candidate, slightly shifted (another view)
        keep = target[:, 0] < np.median(target[:, 0])
        det = (target[keep] + rng.normal(0, 0.005, (keep.sum(), 3))).astype(np.float32)
        for _, c in cands:
            _ = c.tree  # trees are cached in the pool between detections
        times, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            q = CloudIndex(det)
            res = assign(q, cands, cfg)
            if res.candidate_id is not None:
                merge_clouds(cands[res.candidate_id - 1][1].points, det, res.matched, cfg, rng)
            times.append(1e3 * (time.perf_counter() - t0))
            cpu.append(1e3 * (time.process_time() - c0))
        pts = int(np.mean([len(c) for _, c in cands]))
        out[layout] = (
            np.median(times),
            np.percentile(times, 90),
            np.median(cpu),
            res.compared,
            pts,
            len(det),
        )
    print(
        f"\n== association: one detection vs a pool of {n_candidates} candidates (App. B rule, cached trees)"
    )
    for layout, (med, p90, cpu, compared, pts, n_det) in out.items():
        print(
            f"  {layout:7s} wall median {med:.3f} ms  p90 {p90:.3f} ms  CPU median {cpu:.3f} ms  "
            f"(detection {n_det} pts; candidates past the box test: {compared}, ~{pts} pts each)"
        )
    return out


CONFIGS = {
    "paper (default)": PoolConfig(),
    "merge_overlapping": PoolConfig(merge_overlapping=True),
    "snap_to_voxel": PoolConfig(snap_to_voxel=True),
    "truncation_gap": PoolConfig(truncation_gap_m=0.1),
    "trunc+merge": PoolConfig(truncation_gap_m=0.1, merge_overlapping=True),
    "reference code": PoolConfig(
        centroid_fallback_m=1.0,
        min_distance=0.5,
        largest_cluster=True,
        erosion_keep_pixels=0,
        maturity_steps=20,
    ),
}


def run_episodes(n_episodes, max_steps, split, seed):
    from procompnav.backends.offline.detector import GroundTruthDetector
    from procompnav.navigation.config import ExplorationConfig
    from procompnav.navigation.explorer import Explorer
    from procompnav.sim.prochouse.config import ProcHouseConfig
    from procompnav.sim.prochouse.episodes import generate_episodes
    from procompnav.sim.prochouse.simulator import ProcHouseSimulator

    sim_cfg = ProcHouseConfig()
    episodes, _ = generate_episodes("coin", split, n_episodes, seed=seed, cfg=sim_cfg)
    sim = ProcHouseSimulator(sim_cfg)
    step_ms = {name: [] for name in CONFIGS}
    step_cpu = {name: [] for name in CONFIGS}
    detect_ms = []
    n_dets = []
    build_ms = []
    rows = []
    t_start = time.perf_counter()
    for ep in episodes:
        obs = sim.reset(ep)
        explorer = Explorer(ExplorationConfig(), BODY, rng=np.random.default_rng(seed))
        explorer.reset(ep.object_category)
        detector = GroundTruthDetector(seed=seed)
        detector.set_scene(sim.scene_graph)
        pools = {name: CandidatePool(cfg, ep.object_category) for name, cfg in CONFIGS.items()}
        seen = collections.Counter()
        for _ in range(max_steps):
            explorer.observe(obs)
            action = explorer.explore()
            t0, c0 = time.perf_counter(), time.process_time()
            dets = detector.detect(obs, ep.object_category)
            t1, c1 = time.perf_counter(), time.process_time()
            detect_ms.append(1e3 * (t1 - t0))
            n_dets.append(len(dets))
            for d in dets:
                seen[d.instance_id] += 1
            for name, pool in pools.items():
                t2, c2 = time.perf_counter(), time.process_time()
                pool.update(obs, dets)
                step_ms[name].append(1e3 * (t1 - t0 + time.perf_counter() - t2))
                step_cpu[name].append(1e3 * (c1 - c0 + time.process_time() - c2))
            if action is None or sim.episode_over:
                break
            obs = sim.step(action)
        instances = [ep.goal.object_id, *ep.goal.distractor_ids]
        build_ms.append(_build_twice(pools["paper (default)"], sim.scene_graph, seed))
        for name, pool in pools.items():
            owner = collections.Counter(pool.get(c).instance_id for c in pool.ids)
            rows.append(
                {
                    "config": name,
                    "episode": ep.episode_id,
                    "instances": len(instances),
                    "detected": [i for i in instances if seen[i]],
                    "per_detected": [owner[i] for i in instances if seen[i]],
                    "candidates": len(pool),
                    "mixed": sum(1 for c in pool.ids if len(pool.get(c).instance_counts) > 1),
                    "in_pool": sum(1 for i in instances if owner[i]),
                    "target_in_pool": owner[ep.goal.object_id] > 0,
                    "target_detected": seen[ep.goal.object_id] > 0,
                    "other_ids": sum(1 for c in pool.ids if pool.get(c).instance_id not in instances),
                }
            )
    sim.close()
    wall = time.perf_counter() - t_start
    return episodes, rows, step_ms, step_cpu, detect_ms, n_dets, build_ms, wall


def _build_twice(pool, scene, seed):
    """build_candidates with the embedded world's offline back-ends: first call, then cached call (ms)."""
    from procompnav.backends.offline.captioner import SceneGraphCaptioner
    from procompnav.backends.offline.embedders import ColorLayoutImageEmbedder, HashingTextEmbedder

    captioner = SceneGraphCaptioner(seed=seed)
    captioner.set_scene(scene)
    text, image = HashingTextEmbedder(), ColorLayoutImageEmbedder()
    t0 = time.perf_counter()
    pool.build_candidates(captioner, text, image)
    t1 = time.perf_counter()
    pool.build_candidates(captioner, text, image)
    t2 = time.perf_counter()
    # the offline captioner must describe the candidate's own instance
    agree = [captioner.candidate_id(pool.get(c).views) == pool.get(c).instance_id for c in pool.ids]
    return len(pool), 1e3 * (t1 - t0), 1e3 * (t2 - t1), sum(agree)


def report(episodes, rows, step_ms, step_cpu, detect_ms, n_dets, build_ms, wall, max_steps):
    print(
        f"\n== ProcHouse: {len(episodes)} coin episodes, Explorer-driven, <= {max_steps} steps, 256x256, 30 deg HFOV"
    )
    print(f"  wall {wall:.1f} s; ground-truth detector median {np.median(detect_ms):.3f} ms/step")
    print("  perception update per step (detector + CandidatePool.update):")
    busy = np.array(n_dets) > 0
    print(f"    steps with >= 1 detection: {busy.sum()} of {len(busy)}")
    for name, t in step_ms.items():
        t, c = np.array(t), np.array(step_cpu[name])
        with_detections = (
            f"wall median {np.median(t[busy]):.3f} ms, p90 {np.percentile(t[busy], 90):.3f}, "
            f"CPU median {np.median(c[busy]):.3f} ms"
            if busy.any()
            else "none"
        )
        print(
            f"    {name:18s} all steps: wall median {np.median(t):.3f} ms, p90 {np.percentile(t, 90):.3f}, "
            f"max {t.max():.1f} | steps with detections: {with_detections}"
        )
    print("  pool quality (GT masks, exact depth):")
    header = (
        f"    {'config':18s} {'cand/det.inst':>13s} {'inst>1 cand':>11s} {'mixed cand':>10s} "
        f"{'inst in pool':>12s} {'target in pool':>14s} {'tgt|detected':>12s}"
    )
    print(header)
    for name in CONFIGS:
        rs = [r for r in rows if r["config"] == name]
        per = [n for r in rs for n in r["per_detected"]]
        cands = sum(r["candidates"] for r in rs)
        mixed = sum(r["mixed"] for r in rs)
        inst = sum(r["instances"] for r in rs)
        in_pool = sum(r["in_pool"] for r in rs)
        tgt = np.mean([r["target_in_pool"] for r in rs])
        tgt_det = [r["target_in_pool"] for r in rs if r["target_detected"]]
        print(
            f"    {name:18s} {np.mean(per) if per else 0:13.2f} {np.mean(np.array(per) > 1) if per else 0:11.1%} "
            f"{mixed / max(cands, 1):10.1%} {in_pool / max(inst, 1):12.1%} {tgt:14.1%} "
            f"{np.mean(tgt_det) if tgt_det else 0:12.1%}"
        )
    b = np.array(build_ms, dtype=float)
    if len(b) and b[:, 0].sum():
        print(
            f"  build_candidates (SceneGraphCaptioner + offline embedders), per candidate: first "
            f"{b[:, 1].sum() / b[:, 0].sum():.2f} ms, cached {b[:, 2].sum() / b[:, 0].sum():.3f} ms; "
            f"captioner names the candidate's own instance for {int(b[:, 3].sum())}/{int(b[:, 0].sum())}"
        )
    rs = [r for r in rows if r["config"] == "paper (default)"]
    det = sum(len(r["detected"]) for r in rs)
    inst = sum(r["instances"] for r in rs)
    print(
        f"  instances detected at least once: {det}/{inst}; candidates per episode (paper rule): "
        f"{np.mean([r['candidates'] for r in rs]):.2f}"
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--steps", type=int, default=400, help="steps per episode (CoIN trigger step: 400)")
    ap.add_argument("--split", default="val_seen")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", choices=("speed", "quality"), default=None)
    ap.add_argument("--repeats", type=int, default=300, help="timed associations per pool layout")
    args = ap.parse_args(argv)
    if args.only in (None, "speed"):
        bench_association(repeats=args.repeats)
    if args.only in (None, "quality"):
        report(*run_episodes(args.episodes, args.steps, args.split, args.seed), args.steps)


if __name__ == "__main__":
    main()
