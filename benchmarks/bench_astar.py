"""A* speed: navlearn (with and without the exact turning penalty) against pyastar2d (C++) and
scikit-image's MCP_Geometric, on the same cost-weighted grids and queries, measured side by side.

    python benchmarks/bench_astar.py [--queries 40] [--seed 0] [--sizes 192,512] [--json out.json]

Maps: random clutter (random boxes on 10% of the area) and room-like maps from navlearn's generator
(obstacle_rich family), at 0.05 m, inflated as Nav2 does for a 0.105 m robot. Every planner gets
the same step weights w = 1 + 3 * c / 252 (blocked: inf). pyastar2d charges w per move with
diagonals at the straight price and skimage's MCP charges sqrt(2) * mean weight for diagonals, so
their paths differ slightly from ours; the times compare the same search effort on the same grid.
Each query runs every planner once, in rotating order; the table gives median milliseconds per
query and ratios to pyastar2d.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import pyastar2d
from skimage.graph import MCP_Geometric

from navlearn.maps import Costmap, GridMap, MapGenConfig, generate_map
from navlearn.planning import AStarConfig, AStarPlanner

COST_WEIGHT = 3.0
TURN_WEIGHT = 0.5


def random_clutter(size: int, rng: np.random.Generator) -> GridMap:
    """Random boxes of 0.1-0.4 m side covering about 10% of the map, inside a border wall."""
    occ = np.zeros((size, size), bool)
    while occ.mean() < 0.10:
        h, w = rng.integers(2, 9, size=2)
        r, c = rng.integers(0, size - 8, size=2)
        occ[r : r + h, c : c + w] = True
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return GridMap.from_occupancy(occ, 0.05, name=f"random_{size}")


def room_like(size: int, seed: int) -> GridMap:
    cfg = MapGenConfig.for_family("obstacle_rich", width_m=size * 0.05, height_m=size * 0.05)
    return generate_map(cfg, seed)


def queries(costmap: Costmap, n: int, rng: np.random.Generator) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """n start/goal pairs on traversable cells of the largest connected region, at least a third
    of the map size apart."""
    from scipy import ndimage

    free = costmap.data < 253
    labels, _ = ndimage.label(free)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    cells = np.argwhere(labels == np.argmax(sizes))
    out = []
    for _ in range(1000 * n):
        if len(out) == n:
            break
        a, b = cells[rng.integers(len(cells), size=2)]
        if np.hypot(*(a - b)) >= costmap.shape[0] / 3:
            out.append((tuple(int(v) for v in a), tuple(int(v) for v in b)))
    if len(out) < n:
        raise RuntimeError(f"{costmap.name}: free region too small for {n} distant queries")
    return out


def make_planners(costmap: Costmap):  # type: ignore[no-untyped-def]
    c = costmap.data.astype(np.float64)
    weights = np.where(c < 253, 1.0 + COST_WEIGHT * c / 252.0, np.inf)
    weights32 = weights.astype(np.float32)
    plain = AStarPlanner(AStarConfig(cost_weight=COST_WEIGHT, turn_weight=0.0))
    turning = AStarPlanner(AStarConfig(cost_weight=COST_WEIGHT, turn_weight=TURN_WEIGHT))

    def mcp(s, g):  # type: ignore[no-untyped-def]
        MCP_Geometric(weights, fully_connected=True).find_costs([s], [g], find_all_ends=True)

    return {
        "navlearn A*": lambda s, g: plain.plan_cells(costmap, s, g),
        "navlearn A* + turns": lambda s, g: turning.plan_cells(costmap, s, g),
        "pyastar2d": lambda s, g: pyastar2d.astar_path(weights32, s, g, allow_diagonal=True),
        "skimage MCP": mcp,
    }


def bench(grid: GridMap, n_queries: int, rng: np.random.Generator) -> dict[str, float]:
    costmap = Costmap.from_grid(grid, robot_radius=0.105, inflation_radius=0.55, cost_scaling_factor=3.0)
    planners = make_planners(costmap)
    pairs = queries(costmap, n_queries, rng)
    names = list(planners)
    for fn in planners.values():  # warm-up: JIT load, caches
        fn(*pairs[0])
    times: dict[str, list[float]] = {k: [] for k in names}
    for i, (s, g) in enumerate(pairs):
        for k in names[i % len(names) :] + names[: i % len(names)]:
            t0 = time.perf_counter()
            planners[k](s, g)
            times[k].append(time.perf_counter() - t0)
    return {k: 1e3 * statistics.median(v) for k, v in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--queries", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sizes", default="192,512")
    parser.add_argument("--json", help="also write the results as JSON")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    rows = []
    for size in (int(s) for s in args.sizes.split(",")):
        for grid in (random_clutter(size, rng), room_like(size, args.seed)):
            ms = bench(grid, args.queries, rng)
            rows.append({"map": f"{grid.name.split('_')[0]} {size}x{size}", **ms})
    names = [k for k in rows[0] if k != "map"]
    print(f"median ms per query ({args.queries} queries per map, seed {args.seed}); ratio = time / pyastar2d time")
    print("| map | " + " | ".join(names) + " | A* / pyastar2d | A*+turns / pyastar2d |")
    print("|---" * (len(names) + 3) + "|")
    for r in rows:
        base = r["pyastar2d"]
        cells = " | ".join(f"{r[k]:.2f}" for k in names)
        print(f"| {r['map']} | {cells} | {r['navlearn A*'] / base:.2f}x | {r['navlearn A* + turns'] / base:.2f}x |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
