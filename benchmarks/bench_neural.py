"""Neural global planner speed (the paper's Table II): the fast variant, and the paper variant
when given, against navlearn's A* expert on the same queries, measured side by side.

    python benchmarks/bench_neural.py [--model PATH] [--paper-model PATH [--paper-device cuda]] [--pairs 25]
                                      [--seed 0] [--threads 1] [--tries 4] [--backtrack 32] [--json out.json]

The fast variant runs twice: in torch and in onnxruntime (exported on the fly).
Queries: `--pairs` start-goal pairs on each of 2 generated test maps of each family (the
dataset's test map-seed range, never training maps), at least 2 m apart, as `navlearn evaluate
global --family` draws them. Each query runs every planner once, in rotating order, after one
warm-up query. Times are whole `plan_cells` calls (window, encoding, network, rollout, mapping
back, string pulling for the neural planner; the search for A*), on `--threads` torch threads
(A* is single-threaded). The table gives the mean and median milliseconds per query, the ratio
of means to A*, and each planner's success rate (no fallback).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from navlearn.evaluation.global_planners import sample_pairs
from navlearn.maps import Costmap, MapGenConfig, generate_map
from navlearn.planning import AStarPlanner
from navlearn.planning.neural import DEFAULT_BACKTRACK
from navlearn.planning.neural.dataset import SPLIT_MAP_SEED_BASE
from navlearn.planning.neural.deploy import export_onnx
from navlearn.planning.neural.planner import NeuralPlanner, shipped_model_path


def test_maps(seed: int) -> list[Costmap]:
    base = SPLIT_MAP_SEED_BASE["test"] + 500_000 + seed * 1000
    return [
        Costmap.from_grid(generate_map(MapGenConfig.for_family(family), base + i), robot_radius=0.105)
        for family in ("open", "obstacle_rich")
        for i in range(2)
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, help="fast-variant .pt checkpoint (default: the shipped model)")
    parser.add_argument("--paper-model", type=Path, help="paper-variant checkpoint (optional)")
    parser.add_argument("--paper-device", default="cpu", help="torch device of the paper variant (default cpu)")
    parser.add_argument("--pairs", type=int, default=25, help="pairs per map (4 maps; default 25 -> 100 queries)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    parser.add_argument("--tries", type=int, default=4, help="neural planners' tries (default 4; the paper: 1)")
    parser.add_argument(
        "--backtrack",
        type=int,
        default=DEFAULT_BACKTRACK,
        help=f"neural planners' backtracking (default {DEFAULT_BACKTRACK}; the paper: 0)",
    )
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    fast = args.model or shipped_model_path()
    rollout = {"tries": args.tries, "backtrack": args.backtrack}
    with tempfile.TemporaryDirectory() as tmp:
        onnx_path = export_onnx(fast, Path(tmp) / "fast.onnx")
        planners = {
            "astar": AStarPlanner(),
            "neural fast (torch)": NeuralPlanner.from_checkpoint(fast, backend="torch", **rollout),
            "neural fast (onnxruntime)": NeuralPlanner.from_checkpoint(onnx_path, **rollout),
        }
    if args.paper_model:
        planners[f"neural (paper, {args.paper_device})"] = NeuralPlanner.from_checkpoint(
            args.paper_model, device=args.paper_device, **rollout
        )
    rng = np.random.default_rng(args.seed)
    queries = [(cm, a, b) for cm in test_maps(args.seed) for a, b in sample_pairs(cm, args.pairs, rng)]
    names = list(planners)
    for name in names:  # warm-up: numba compilation, torch's first call
        planners[name].plan_cells(*queries[0])
    times: dict[str, list[float]] = {n: [] for n in names}
    solved: dict[str, list[bool]] = {n: [] for n in names}
    for q, (cm, a, b) in enumerate(queries):
        for name in names[q % len(names) :] + names[: q % len(names)]:
            t0 = time.perf_counter()
            result = planners[name].plan_cells(cm, a, b)
            times[name].append(time.perf_counter() - t0)
            solved[name].append(result.ok)
    base = statistics.fmean(times["astar"])
    rows = {
        n: {
            "mean_ms": 1e3 * statistics.fmean(t),
            "median_ms": 1e3 * statistics.median(t),
            "ratio_to_astar": statistics.fmean(t) / base,
            "success_rate": float(np.mean(solved[n])),
        }
        for n, t in times.items()
    }
    print(
        f"{len(queries)} queries on 4 generated test maps, torch threads {args.threads}, "
        f"neural rollouts: tries {args.tries}, backtrack {args.backtrack}"
    )
    print("| planner | mean (ms) | median (ms) | mean / A* | success (%) |")
    print("|---|---|---|---|---|")
    for n, r in rows.items():
        print(
            f"| {n} | {r['mean_ms']:.2f} | {r['median_ms']:.2f} | {r['ratio_to_astar']:.2f}x "
            f"| {100 * r['success_rate']:.0f} |"
        )
    if args.json:
        args.json.write_text(json.dumps({"queries": len(queries), "threads": args.threads, "planners": rows}, indent=1))


if __name__ == "__main__":
    main()
