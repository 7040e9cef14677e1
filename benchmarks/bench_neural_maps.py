"""CPU time per query of the neural global planner against navlearn's A* expert on map files
(issue 15's time target: the neural median <= 1.0x A*'s, onnxruntime, on real maps).

    OMP_NUM_THREADS=1 python benchmarks/bench_neural_maps.py --maps tests/data/external/ros_maps/*/*.yaml
                                                             [--pairs 10] [--seed 0] [--rounds 3] [--json out.json]
                                                             [--variants defaults,bidirectional,refine,both]
                                                             [--also MODEL.onnx ...]

The pairs are `navlearn evaluate global --maps ... --pairs N --seed S`'s (the same draw, at least
2 m apart, robot radius 0.105 m). Each query is timed `--rounds` times for each planner in turn and
the fastest kept, in the calling thread's CPU time (time.thread_time: the machine is shared, and
wall-clock medians move with its load); whole `plan_cells` calls, after one warm-up query per
map. The neural planner is the shipped model in onnxruntime with the planner's defaults (and,
with `--variants`, also with `--bidirectional on`, `--refine on` or both, timed in the same
rounds; with `--also`, other ONNX models with the defaults, in the same rounds too); its failures
count in its times. Prints the medians and means, their ratios and the
neural planner's success (no fallback); JSON keys `neural_*` for the defaults, `neural_<variant>_*`
for the others, `neural_<file stem>_*` for `--also`.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from navlearn.evaluation.global_planners import sample_pairs
from navlearn.maps import Costmap, resolve_map
from navlearn.planning import AStarPlanner
from navlearn.planning.neural.planner import NeuralPlanner

VARIANTS = {
    "defaults": {},
    "bidirectional": {"bidirectional": True},
    "refine": {"refine": True},
    "both": {"bidirectional": True, "refine": True},
}
"""Neural planner settings `--variants` can time, by name (keyword arguments of `from_checkpoint`)."""


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--maps", nargs="+", required=True, help="map YAML files (ROS map_server)")
    parser.add_argument("--pairs", type=int, default=10, help="start-goal pairs per map (default 10)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=3, help="time each query this many times, keep the fastest")
    parser.add_argument("--json", type=Path, help="also write the results as JSON")
    parser.add_argument("--variants", default="defaults", help=f"comma-separated, of {', '.join(VARIANTS)}")
    parser.add_argument("--also", nargs="*", type=Path, default=[], help="other .onnx models, timed with the defaults")
    args = parser.parse_args(argv)
    names = args.variants.split(",")
    if unknown := sorted(set(names) - set(VARIANTS)):
        parser.error(f"unknown variants {unknown}; known: {list(VARIANTS)}")
    costmaps = [Costmap.from_grid(resolve_map(m), robot_radius=0.105) for m in args.maps]
    rng = np.random.default_rng(args.seed)
    jobs = [(cm, sample_pairs(cm, args.pairs, rng, 2.0)) for cm in costmaps]
    neural = {
        "neural" if name == "defaults" else f"neural_{name}": NeuralPlanner.from_checkpoint(
            backend="onnx", **VARIANTS[name]
        )
        for name in names
    } | {f"neural_{m.stem}": NeuralPlanner.from_checkpoint(m, backend="onnx") for m in args.also}
    ms: dict[str, list[float]] = {"astar": [], **{key: [] for key in neural}}
    successes = dict.fromkeys(neural, 0)
    for cm, pairs in jobs:
        planners = {"astar": AStarPlanner(), **neural}
        for planner in planners.values():  # warm-up: the map's buffers, JIT load
            planner.plan_cells(cm, *pairs[0])
        for start, goal in pairs:
            best, solved = dict.fromkeys(planners, float("inf")), dict.fromkeys(planners, False)
            for _ in range(args.rounds):
                for name, planner in planners.items():
                    t0 = time.thread_time()
                    result = planner.plan_cells(cm, start, goal)
                    best[name] = min(best[name], time.thread_time() - t0)
                    solved[name] = result.ok and not result.fallback
            for name in neural:
                successes[name] += solved[name]
            for name in planners:
                ms[name].append(1e3 * best[name])
    out: dict[str, float] = {
        "queries": len(ms["astar"]),
        "astar_median_ms": statistics.median(ms["astar"]),
        "astar_mean_ms": statistics.fmean(ms["astar"]),
    }
    print(
        f"{out['queries']} queries, CPU ms per query (fastest of {args.rounds}): A* median {out['astar_median_ms']:.2f}"
        f" / mean {out['astar_mean_ms']:.2f}"
    )
    for key in neural:
        ratio = "" if key == "neural" else f"{key}_"  # the defaults keep the earlier files' keys
        out[f"{key}_median_ms"] = statistics.median(ms[key])
        out[f"{key}_mean_ms"] = statistics.fmean(ms[key])
        out[f"{key}_success"] = successes[key] / len(ms[key])
        out[f"{ratio}median_ratio"] = out[f"{key}_median_ms"] / out["astar_median_ms"]
        out[f"{ratio}mean_ratio"] = out[f"{key}_mean_ms"] / out["astar_mean_ms"]
        print(
            f"{key}: median {out[f'{key}_median_ms']:.2f} / mean {out[f'{key}_mean_ms']:.2f}; / A* "
            f"{out[f'{ratio}median_ratio']:.2f}x (median), {out[f'{ratio}mean_ratio']:.2f}x (mean); "
            f"success {100 * out[f'{key}_success']:.1f}%"
        )
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
