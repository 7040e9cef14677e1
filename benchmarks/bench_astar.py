"""A* speed: navlearn (with and without the exact turning penalty) against pyastar2d (C++) and
scikit-image's MCP_Geometric, on the same cost-weighted grids and queries, measured side by side.

    python benchmarks/bench_astar.py [--queries 40] [--seed 0] [--sizes 192,512] [--json out.json]
        [--large-queries 20] [--data tests/data/external] [--rounds 1] [--clock wall|cpu]

Smoke run (CI): `--sizes 64 --queries 2 --large-queries 0` (a few seconds; the room generator needs
at least 2.6 m, 52 cells, a side).

Maps: random clutter (random boxes on 10% of the area) and room-like maps from navlearn's generator
(obstacle_rich family), at 0.05 m, and five real ROS maps of at least 1000 cells a side from the
project's external data folder (`--data`, default tests/data/external, the vendored copy; skipped
with a message when absent, or with `--large-queries 0`): Nav2's warehouse at its own 0.03 m, and
Nav2's depot, the Radish Intel lab, Willow Garage and the AWS small house resampled to a finer
resolution (each cell split into k x k cells) until both sides reach 1000 cells (skimage's MCP is
left out there, to keep the run short). All inflated as Nav2 does for a 0.105 m robot. Every
planner gets the same step weights w = 1 + 3 * c / 252 (blocked: inf). pyastar2d charges w per
move with diagonals at the straight price and skimage's MCP charges sqrt(2) * mean weight for diagonals, so
their paths differ slightly from ours; the times compare the same search effort on the same grid.
Each query runs every planner once, in rotating order (`--rounds R`: R times, rotating again, and
the fastest of the R is kept per query and planner); the table gives median milliseconds per query
and ratios to pyastar2d. `--clock cpu` times with the calling thread's CPU time instead of wall
time: on a shared machine it leaves out the time other processes hold the core.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
import pyastar2d
from skimage.graph import MCP_Geometric

from navlearn.maps import Costmap, GridMap, MapGenConfig, generate_map, load_map
from navlearn.planning import AStarConfig, AStarPlanner

COST_WEIGHT = 3.0
TURN_WEIGHT = 0.5
DEFAULT_DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "external"
#: (label, map_server yaml under ros_maps/, split factor k): real maps of >= 1000 cells a side.
LARGE_MAPS = (
    ("warehouse", "nav2_bringup/warehouse.yaml", 1),
    ("depot", "nav2_bringup/depot.yaml", 4),
    ("intel_lab", "radish_intel_lab/intel_lab.yaml", 2),
    ("willow", "turtlebot_apps_willow_2010/willow-2010-02-18-0.10.yaml", 2),
    ("small_house", "aws_small_house/map.yaml", 2),
)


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


def large_real_maps(data: Path) -> list[GridMap]:
    """The LARGE_MAPS read from `data`/ros_maps, each cell split into k x k cells."""
    out = []
    for label, rel, k in LARGE_MAPS:
        grid = load_map(data / "ros_maps" / rel)
        fine = np.repeat(np.repeat(grid.data, k, axis=0), k, axis=1)
        name = f"{label} @{grid.resolution / k:.3g}m"
        out.append(GridMap(fine, grid.resolution / k, grid.origin, name=name))
        if min(fine.shape) < 1000:
            raise RuntimeError(f"{name}: {fine.shape} is not >= 1000 cells a side")
    return out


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


def make_planners(costmap: Costmap, with_mcp: bool = True):  # type: ignore[no-untyped-def]
    c = costmap.data.astype(np.float64)
    weights = np.where(c < 253, 1.0 + COST_WEIGHT * c / 252.0, np.inf)
    weights32 = weights.astype(np.float32)
    plain = AStarPlanner(AStarConfig(cost_weight=COST_WEIGHT, turn_weight=0.0))
    turning = AStarPlanner(AStarConfig(cost_weight=COST_WEIGHT, turn_weight=TURN_WEIGHT))

    def mcp(s, g):  # type: ignore[no-untyped-def]
        MCP_Geometric(weights, fully_connected=True).find_costs([s], [g], find_all_ends=True)

    planners = {
        "navlearn A*": lambda s, g: plain.plan_cells(costmap, s, g),
        "navlearn A* + turns": lambda s, g: turning.plan_cells(costmap, s, g),
        "pyastar2d": lambda s, g: pyastar2d.astar_path(weights32, s, g, allow_diagonal=True),
        "skimage MCP": mcp,
    }
    if not with_mcp:
        del planners["skimage MCP"]
    return planners


def bench(
    grid: GridMap,
    n_queries: int,
    rng: np.random.Generator,
    with_mcp: bool = True,
    rounds: int = 1,
    clock=time.perf_counter,  # type: ignore[no-untyped-def]
) -> dict[str, float]:
    costmap = Costmap.from_grid(grid, robot_radius=0.105, inflation_radius=0.55, cost_scaling_factor=3.0)
    planners = make_planners(costmap, with_mcp)
    pairs = queries(costmap, n_queries, rng)
    names = list(planners)
    for fn in planners.values():  # warm-up: JIT load, caches
        fn(*pairs[0])
    times: dict[str, list[list[float]]] = {k: [[] for _ in pairs] for k in names}
    for r in range(rounds):
        for i, (s, g) in enumerate(pairs):
            j = (i + r) % len(names)
            for k in names[j:] + names[:j]:
                t0 = clock()
                planners[k](s, g)
                times[k][i].append(clock() - t0)
    return {k: 1e3 * statistics.median(min(q) for q in v) for k, v in times.items()}


def main(argv: list[str] | None = None) -> list[dict[str, object]]:
    """Run the benchmark (command-line arguments in `argv`), print the table and return its rows:
    per map, median ms per planner and the two ratios to pyastar2d (also what `--json` writes)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--queries", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sizes", default="192,512")
    parser.add_argument("--json", help="also write the results as JSON")
    parser.add_argument("--large-queries", type=int, default=20, help="queries per large real map (0: skip them)")
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="external data folder with ros_maps/")
    parser.add_argument("--rounds", type=int, default=1, help="time every query this many times, keep the fastest")
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall", help="wall time or the thread's CPU time")
    args = parser.parse_args(argv)
    clock = time.perf_counter if args.clock == "wall" else time.thread_time
    timing = {"rounds": args.rounds, "clock": clock}
    rng = np.random.default_rng(args.seed)
    rows = []
    for size in (int(s) for s in args.sizes.split(",") if s):
        for grid in (random_clutter(size, rng), room_like(size, args.seed)):
            ms = bench(grid, args.queries, rng, **timing)
            rows.append({"map": f"{grid.name.split('_')[0]} {size}x{size}", **ms})
    if args.large_queries > 0 and not (args.data / "ros_maps").is_dir():
        print(f"large real maps skipped: no ros_maps/ in {args.data} (pass --data)")
    elif args.large_queries > 0:
        for grid in large_real_maps(args.data):
            ms = bench(grid, args.large_queries, rng, with_mcp=False, **timing)
            rows.append({"map": f"{grid.name} {grid.shape[0]}x{grid.shape[1]}", **ms})
    if not rows:
        print("no maps benchmarked")
        return []
    names = [k for k in rows[0] if k != "map"]
    for r in rows:
        r["A* / pyastar2d"] = r["navlearn A*"] / r["pyastar2d"]
        r["A*+turns / pyastar2d"] = r["navlearn A* + turns"] / r["pyastar2d"]
    print(
        f"median {args.clock} ms per query ({args.queries} queries per generated map, {args.large_queries} per large"
        f" map, fastest of {args.rounds} rounds, seed {args.seed}); ratio = time / pyastar2d time"
    )
    print("| map | " + " | ".join(names) + " | A* / pyastar2d | A*+turns / pyastar2d |")
    print("|---" * (len(names) + 3) + "|")
    for r in rows:
        cells = " | ".join(f"{r[k]:.2f}" if k in r else "-" for k in names)
        print(f"| {r['map']} | {cells} | {r['A* / pyastar2d']:.2f}x | {r['A*+turns / pyastar2d']:.2f}x |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return rows


if __name__ == "__main__":
    main()
