"""Per-frame cost of our map update + frontiers against VLFM's ObstacleMap on the same recorded depth frames.

Usage:
    python benchmarks/bench_vlfm_map.py --frames /tmp/nav_frames.npz [--vlfm-maps 1500x30,1000x20]

The frames come from ``bench_navigation.py --save-frames`` (recorded here with that command when
``--frames`` does not exist). VLFM (github.com/bdaiinstitute/vlfm) and frontier_exploration
(github.com/naokiyokoyama/frontier_exploration) are imported, never vendored; install them in a
separate venv (see INSTALL below). Everything runs on one core; times are process CPU time.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import importlib  # noqa: E402
import io  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from procompnav.core.embodiment import Embodiment  # noqa: E402

BODY = Embodiment()  # the default (ProcHouse) embodiment the explorer drives

INSTALL = r"""
VLFM's ObstacleMap is not importable. Install it in a separate venv (not the project's), e.g.:
    python3 -m venv /tmp/vlfm_venv && . /tmp/vlfm_venv/bin/activate
    pip install numpy scipy scikit-learn pillow pyyaml tqdm matplotlib moderngl numba opencv-python-headless
    git clone https://github.com/bdaiinstitute/vlfm /tmp/vlfm_src
    git clone https://github.com/naokiyokoyama/frontier_exploration /tmp/frontier_src
    printf '%s\n' {src} /tmp/vlfm_src /tmp/frontier_src \
        > "$(python -c 'import site; print(site.getsitepackages()[0])')/bench_vlfm_src.pth"
(only vlfm.mapping.obstacle_map is imported: cv2, numba and numpy suffice; no torch, no habitat)"""

# FLU camera axes (x forward, y left, z up: the frame of vlfm.utils.geometry_utils.get_point_cloud)
# expressed in OpenCV camera axes (x right, y down, z forward): a FLU point p is OpenCV FLU_TO_CV @ p.
FLU_TO_CV = np.array([[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]], dtype=np.float64)


def load_obstacle_map() -> Any:
    """VLFM's ObstacleMap class, or exit 2 with install instructions."""
    try:
        # frontier_exploration's __init__ prints a warning when habitat is missing: keep it quiet.
        with contextlib.redirect_stdout(io.StringIO()):
            module = importlib.import_module("vlfm.mapping.obstacle_map")
    except ImportError as e:
        print(
            INSTALL.format(src=Path(__file__).resolve().parents[1] / "src") + f"\n(import error: {e})",
            file=sys.stderr,
        )
        sys.exit(2)
    return module.ObstacleMap


def record_frames(path: Path) -> None:
    """Record the default timing run's frames (3 largest houses) with bench_navigation.py."""
    script = Path(__file__).with_name("bench_navigation.py")
    cmd = [sys.executable, str(script), "--save-frames", str(path), "--skip-coverage", "--pairs", "0"]
    print("recording frames:", " ".join(cmd))
    subprocess.run(cmd, check=True)


def episodes(c2w: np.ndarray, jump: float = 1.0) -> list[tuple[int, int]]:
    """Split the frame sequence into episodes (houses) where the camera jumps more than ``jump`` m.

    The npz has no episode index; one step moves the agent at most 0.25 m, a new house's start
    is anywhere.
    """
    step = np.linalg.norm(np.diff(c2w[:, :2, 3], axis=0), axis=1)
    cuts = [0, *(np.nonzero(step > jump)[0] + 1).tolist(), len(c2w)]
    return list(zip(cuts[:-1], cuts[1:], strict=True))


def run_ours(
    depth: np.ndarray, c2w: np.ndarray, intr: Any, eps: list[tuple[int, int]], warmup: int
) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float]]]:
    """Our GridMap + extract_frontiers, as Explorer.observe calls them.

    Returns per-frame map and frontier seconds and, per episode, (obstacle m², explored free m²).
    """
    from procompnav.navigation.config import ExplorationConfig
    from procompnav.navigation.frontiers import extract_frontiers
    from procompnav.navigation.maps import GridMap

    cfg = ExplorationConfig()
    res = cfg.map_resolution
    t_map, t_front, areas = [], [], []
    for k, (a, b) in enumerate([(eps[0][0], eps[0][0] + warmup), *eps]):
        m = GridMap(cfg, (float(c2w[a, 0, 3]), float(c2w[a, 1, 3])), BODY.agent_radius)
        for i in range(a, b):
            t0 = time.process_time()
            m.update(depth[i], intr, c2w[i])
            m.mark_explored_disk((float(c2w[i, 0, 3]), float(c2w[i, 1, 3])), BODY.agent_radius)
            t1 = time.process_time()
            r0, r1, c0, c1 = m.crop(2)
            fr = extract_frontiers(
                m.explored[r0:r1, c0:c1],
                ~m.inflated[r0:r1, c0:c1],
                cfg.frontier_min_area / res**2,
                cfg.frontier_min_length / res,
            )
            m.cell_to_world(fr.waypoints + np.array([r0, c0]))
            t2 = time.process_time()
            if k:  # episode 0 of the list is the warm-up
                t_map.append(t1 - t0)
                t_front.append(t2 - t1)
        if k:
            areas.append((float(m.obstacle.sum() * res**2), float((m.explored & ~m.inflated).sum() * res**2)))
    return np.array(t_map), np.array(t_front), areas


def run_vlfm(
    obstacle_map_cls: Any,
    depth: np.ndarray,
    c2w: np.ndarray,
    intr: Any,
    eps: list[tuple[int, int]],
    warmup: int,
    size: int,
    ppm: int,
    heights: tuple[float, float],
    agent_radius: float,
    area_thresh: float,
    max_depth: float,
) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float]]]:
    """VLFM's ObstacleMap.update_map (explore=True, frontiers included); (map s, frontier s, areas).

    Frontier detection runs inside update_map (ObstacleMap._get_frontiers); it is timed by wrapping
    that method on the instance, and the map time is the rest of update_map.

    Conversion from our frames (world z-up, floor at z = 0, OpenCV camera axes, metric z-depth with
    0 = no return, max 5 m) to VLFM's conventions:
    * depth: VLFM wants depth normalised by its sensor range, d_n = (d - min_depth) / (max_depth -
      min_depth). Our simulator's range is [0, max_depth], so min_depth = 0 and d_n = d / max_depth;
      no-return pixels stay 0, which VLFM's hole filling (hole_area_thresh 100000 px, its default)
      sets to 1.0 = max_depth, i.e. free space but no obstacle, as in habitat.
    * pose: VLFM back-projects into a FLU camera frame (x forward, y left, z up; principal point at
      (W//2, H//2), ours at (cx, cy) = (W/2, H/2) with +0.5 pixel centres: half a pixel apart) and
      maps it with tf_camera_to_episodic into its episodic frame (z up, floor at 0: VLFM puts the
      camera at z = camera height). We use tf = T(-start_xy) @ camera_to_world @ FLU_TO_CV: world axes
      kept (so both grids are aligned with the same walls), origin moved to the episode's first
      camera position, since VLFM's map is centred on the episodic origin.
    * topdown_fov: the horizontal FOV in radians, as VLFM's habitat policy passes it; fx, fy as is.
    """
    from procompnav.sim.types import CameraIntrinsics

    assert isinstance(intr, CameraIntrinsics)
    hfov = 2.0 * math.atan(intr.width / (2.0 * intr.fx))
    norm = (np.clip(depth, 0.0, max_depth) / max_depth).astype(np.float32)
    t_map, t_front, areas = [], [], []
    for k, (a, b) in enumerate([(eps[0][0], eps[0][0] + warmup), *eps]):
        om = obstacle_map_cls(
            min_height=heights[0],
            max_height=heights[1],
            agent_radius=agent_radius,
            area_thresh=area_thresh,
            size=size,
            pixels_per_meter=ppm,
        )
        front: list[float] = []
        om._get_frontiers = timed(om._get_frontiers, front)
        shift = np.eye(4)
        shift[:2, 3] = -c2w[a, :2, 3]
        for i in range(a, b):
            tf = shift @ c2w[i] @ FLU_TO_CV
            t0 = time.process_time()
            om.update_map(norm[i], tf, 0.0, max_depth, intr.fx, intr.fy, hfov, explore=True)
            t1 = time.process_time()
            if k:
                t_map.append(t1 - t0 - front[-1])
        if k:
            t_front += front
            # VLFM's explored_area is already restricted to navigable cells.
            areas.append((float(om._map.sum()) / ppm**2, float(om.explored_area.sum()) / ppm**2))
    return np.array(t_map), np.array(t_front), areas


def timed(fn: Callable[[], Any], out: list[float]) -> Callable[[], Any]:
    """``fn`` with its CPU time appended to ``out`` at each call."""

    def wrapper() -> Any:
        t = time.process_time()
        result = fn()
        out.append(time.process_time() - t)
        return result

    return wrapper


def stats(x: np.ndarray) -> str:
    ms = x * 1e3
    return f"median {np.median(ms):7.2f}  p90 {np.percentile(ms, 90):7.2f}  max {ms.max():7.1f} ms"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", default="/tmp/nav_frames.npz", help="npz of bench_navigation --save-frames")
    p.add_argument(
        "--vlfm-maps",
        default="1500x30,1000x20",
        help="VLFM map size(px)xpixels_per_meter list ('': time ours only, without VLFM installed)",
    )
    p.add_argument("--vlfm-heights", type=float, nargs=2, default=(0.15, 0.88), help="VLFM obstacle heights")
    p.add_argument("--vlfm-area-thresh", type=float, default=1.5, help="VLFM frontier area threshold (m²)")
    p.add_argument("--warmup", type=int, default=20, help="untimed frames first (numba JIT)")
    args = p.parse_args()
    vlfm_maps = [spec for spec in args.vlfm_maps.split(",") if spec.strip()]
    obstacle_map_cls = None
    if vlfm_maps:
        obstacle_map_cls = load_obstacle_map()
        import cv2

        cv2.setNumThreads(1)
    if hasattr(os, "sched_setaffinity"):
        with contextlib.suppress(OSError):
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    from procompnav.navigation.config import ExplorationConfig
    from procompnav.sim.types import CameraIntrinsics

    path = Path(args.frames)
    if not path.exists():
        record_frames(path)
    data = np.load(path)
    depth, c2w = data["depth"], data["c2w"]
    w, h, fx, fy, cx, cy = data["intr"].tolist()
    intr = CameraIntrinsics(int(w), int(h), fx, fy, cx, cy)
    eps = episodes(c2w)
    cfg = ExplorationConfig()
    print(
        f"{len(depth)} frames {int(w)}x{int(h)}, hfov {intr.hfov_deg:.0f}°, {len(eps)} episodes "
        f"{[b - a for a, b in eps]}; one core, process CPU time per frame"
    )
    runs: dict[str, tuple[np.ndarray, np.ndarray, list[tuple[float, float]]]] = {}
    runs["ours"] = run_ours(depth, c2w, intr, eps, args.warmup)
    for spec in vlfm_maps:
        size, ppm = (int(v) for v in spec.split("x"))
        runs[f"vlfm {size}px@{ppm}"] = run_vlfm(
            obstacle_map_cls,
            depth,
            c2w,
            intr,
            eps,
            args.warmup,
            size,
            ppm,
            tuple(args.vlfm_heights),
            BODY.agent_radius,
            args.vlfm_area_thresh,
            cfg.max_depth,
        )
    ours_map, ours_front, _ = runs["ours"]
    ref = {
        "map": np.median(ours_map),
        "frontiers": np.median(ours_front),
        "total": np.median(ours_map + ours_front),
    }
    for name, (t_map, t_front, _) in runs.items():
        print(
            f"{name} ({cfg.map_resolution * 100:.0f} cm cells, {cfg.map_extent:.0f} m)"
            if name == "ours"
            else name
        )
        for part, t in (("map", t_map), ("frontiers", t_front), ("total", t_map + t_front)):
            ratio = "" if name == "ours" else f"   VLFM/ours {np.median(t) / ref[part]:6.1f}x"
            print(f"  {part:<10} {stats(t)}{ratio}")
    print("areas after each episode (m²): obstacle cells / explored navigable (free) cells")
    for e in range(len(eps)):
        row = "  ".join(f"{n}: {r[2][e][0]:6.1f} / {r[2][e][1]:6.1f}" for n, r in runs.items())
        print(f"  episode {e}: {row}")


if __name__ == "__main__":
    main()
