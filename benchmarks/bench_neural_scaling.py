"""Time per query against map size: navlearn's A* and the neural planner (onnxruntime), side by side.

    python benchmarks/bench_neural_scaling.py [--model PATH.pt] [--sides 100 200 500 1000 2000]
                                              [--pairs 8] [--seed 0] [--backtrack 32] [--tries 4]
                                              [--json out.json] [--plot out.png]

For each side N (cells), two generated test-seed maps at 0.05 m (N x N cells: "open" and
"warehouse", the dataset's test map-seed range, never training maps), `--pairs` start-goal pairs
each, at least 0.4 N cells apart (long queries: the regime where map size matters). Each query
runs both planners once in rotating order after one warm-up query per side; times are whole
`plan_cells` calls on one thread. Neural failures count in its times (no fallback) and in its
success rate.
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

RESOLUTION = 0.05


def maps_of_side(side: int, seed: int) -> list[Costmap]:
    base = SPLIT_MAP_SEED_BASE["test"] + 700_000 + seed * 1000 + side
    out = []
    for i, family in enumerate(("open", "warehouse")):
        cfg = MapGenConfig.for_family(family, width_m=side * RESOLUTION, height_m=side * RESOLUTION)
        out.append(Costmap.from_grid(generate_map(cfg, base + i), robot_radius=0.105))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, help="fast-variant .pt (default: the shipped model)")
    parser.add_argument("--sides", type=int, nargs="+", default=[100, 200, 500, 1000, 2000])
    parser.add_argument("--pairs", type=int, default=8, help="pairs per map (2 maps per side)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tries", type=int, default=4)
    parser.add_argument("--backtrack", type=int, default=DEFAULT_BACKTRACK)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--plot", type=Path)
    args = parser.parse_args()
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        onnx_path = export_onnx(args.model or shipped_model_path(), Path(tmp) / "fast.onnx")
        neural = NeuralPlanner.from_checkpoint(onnx_path, tries=args.tries, backtrack=args.backtrack)
    planners = {"astar": AStarPlanner(), "neural": neural}
    rng = np.random.default_rng(args.seed)
    rows = []
    for side in args.sides:
        costmaps = maps_of_side(side, args.seed)
        min_m = 0.4 * side * RESOLUTION
        queries = [(cm, a, b) for cm in costmaps for a, b in sample_pairs(cm, args.pairs, rng, min_m)]
        for p in planners.values():
            p.plan_cells(*queries[0])
        times: dict[str, list[float]] = {n: [] for n in planners}
        solved: dict[str, list[bool]] = {n: [] for n in planners}
        names = list(planners)
        for q, (cm, a, b) in enumerate(queries):
            for name in names[q % 2 :] + names[: q % 2]:
                t0 = time.perf_counter()
                ok = planners[name].plan_cells(cm, a, b).ok
                times[name].append(time.perf_counter() - t0)
                solved[name].append(ok)
        row = {"side": side, "queries": len(queries)}
        for n in names:
            row[f"{n}_median_ms"] = 1e3 * statistics.median(times[n])
            row[f"{n}_mean_ms"] = 1e3 * statistics.fmean(times[n])
            row[f"{n}_success"] = float(np.mean(solved[n]))
        row["median_ratio"] = row["neural_median_ms"] / row["astar_median_ms"]
        rows.append(row)
        print(row, flush=True)
    print(f"\nneural: tries {args.tries}, backtrack {args.backtrack}, onnxruntime, 1 thread; seed {args.seed}")
    print(
        "| side (cells) | queries | A* median / mean (ms) | neural median / mean (ms) "
        "| neural / A* (median) | neural success (%) |"
    )
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['side']}^2 | {r['queries']} | {r['astar_median_ms']:.1f} / {r['astar_mean_ms']:.1f} "
            f"| {r['neural_median_ms']:.1f} / {r['neural_mean_ms']:.1f} | {r['median_ratio']:.2f}x "
            f"| {100 * r['neural_success']:.0f} |"
        )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 3.6), dpi=120)
        sides = [r["side"] for r in rows]
        for n, colour in (("astar", "tab:red"), ("neural", "tab:blue")):
            ax.plot(sides, [r[f"{n}_median_ms"] for r in rows], "o-", color=colour, label=f"{n} median")
            ax.plot(sides, [r[f"{n}_mean_ms"] for r in rows], "s--", color=colour, alpha=0.5, label=f"{n} mean")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("map side (cells, 0.05 m)")
        ax.set_ylabel("time per query (ms)")
        ax.set_title("Long queries (>= 0.4 side apart), 1 thread", fontsize=9)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.plot)


if __name__ == "__main__":
    main()
