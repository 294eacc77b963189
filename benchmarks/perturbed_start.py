"""A control for simulator parity: the ProcHouse simulator against itself with each start turned by EPS.

habitat-sim keeps poses in float32, the ProcHouse simulator in float64: the same episode starts
a few 1e-8 rad apart. This run turns every start heading by ``--eps`` radians (default 1e-6) and
nothing else, so comparing it with the unperturbed run (``benchmarks/habitat_parity_diff.py``,
``procompnav report``) shows how far the agents' trajectories part from a difference that small.

Usage: python benchmarks/perturbed_start.py --agent first-detection --episodes 50 --out runs/perturbed \
    [--dataset prochouse:val_seen] [--scenes-dir DIR] [--eps 1e-6] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import dataclasses


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--agent", required=True)
    ap.add_argument("--dataset", default="prochouse:val_seen")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--scenes-dir", default=None)
    ap.add_argument("--eps", type=float, default=1e-6)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args()

    from procompnav.config import load_config
    from procompnav.eval.runner import evaluate
    from procompnav.sim.datasets import load_dataset

    cfg = load_config(None, args.overrides)
    ds = load_dataset(args.dataset, cache_dir=args.scenes_dir, config=cfg.sim)
    for k, episode in enumerate(ds.episodes):
        info = {key: value for key, value in episode.info.items() if key != "habitat"}  # rebuilt from the yaw
        ds.episodes[k] = dataclasses.replace(episode, start_yaw=episode.start_yaw + args.eps, info=info)
    summary = evaluate(
        cfg, ds, args.agent, args.out, episodes=args.episodes, workers=1, seed=args.seed, progress=False
    )
    print(
        f"{args.agent}: {summary.episodes} episodes, start headings turned by {args.eps:g} rad -> {args.out}"
    )


if __name__ == "__main__":
    main()
