"""Where the neural planner's extra path length over A* comes from, pair by pair.

    python benchmarks/neural_length_excess.py [--maps MAP ...] [--pairs 10] [--seed 0] [--model FILE]

The pairs of `navlearn evaluate global --maps ... --pairs N --seed S` (the same draw), planned by
the neural planner with its defaults: the mean and median length ratio to A*, the largest
ratios, the share of the mean's excess that pairs above `--outlier` carry, and the mean ratio per
map. A small median with a large mean says route errors on a few pairs, not smoothing, make the
excess.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from navlearn.evaluation.global_planners import run_pairs
from navlearn.maps import Costmap, load_map
from navlearn.planning.neural.planner import NeuralPlanner

ROS_MAPS = sorted(Path("tests/data/external/ros_maps").glob("*/*.yaml"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=Path, nargs="+", default=ROS_MAPS)
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--model", type=Path, help="neural planner model (default: the shipped)")
    parser.add_argument("--outlier", type=float, default=1.05, help="length ratio above which a pair is an outlier")
    args = parser.parse_args()
    costmaps = [Costmap.from_grid(load_map(m), robot_radius=0.105) for m in args.maps]
    planner = NeuralPlanner.from_checkpoint(str(args.model) if args.model else None)
    records = run_pairs(costmaps, {"neural": planner}, args.pairs, args.seed)
    solved = [r for r in records if r.results["neural"].ok and not r.results["neural"].fallback and r.expert.ok]
    ratio = np.array([r.results["neural"].length_m / r.expert.length_m for r in solved])
    where = np.array([r.map_index for r in solved])
    excess = ratio - 1.0
    outliers = ratio > args.outlier
    print(f"{len(solved)} of {len(records)} pairs solved; length / A*: mean {ratio.mean():.4f}, ", end="")
    print(f"median {np.median(ratio):.4f}")
    print(f"largest ratios: {', '.join(f'{x:.3f}' for x in np.sort(ratio)[-10:])}")
    share = excess[outliers].sum() / excess.sum() if excess.sum() > 0 else 0.0
    print(f"{outliers.sum()} pairs above {args.outlier}: {100 * share:.1f} % of the mean's excess")
    print("| map | pairs | mean length / A* | pairs above the outlier ratio |\n|---|---|---|---|")
    for i, path in enumerate(args.maps):
        mine = where == i
        print(f"| {path} | {mine.sum()} | {ratio[mine].mean():.4f} | {int(outliers[mine].sum())} |")


if __name__ == "__main__":
    main()
