"""How long the ROS node's control tick takes on a large map, and how long a new map holds the
node's lock (issue: a robotics user's walk, session 35).

    OMP_NUM_THREADS=1 python benchmarks/bench_tick_large_map.py [--planner astar|neural] [--seconds 25] [--json FILE]

The node's own navigation loop (`ros.core.node_navigator`, re-plans in its worker thread) on a
generated 80 x 60 m warehouse (1600 x 1200 cells at 0.05 m, seed 0), a goal 133 m away; the
robot's odometry stays at its start, so the progress check stalls it and drops its marks, and
each scan's 30 returns, turning a degree a cycle, mark new cells: the cases that made the tick
build the re-planner's costmap whole. A cycle every 0.1 s of wall time for `--seconds`. Reported:
the node's map callback split into the part outside its lock (`prepare_map`) and the part under
it (`set_map`), and the ticks' wall time: median, 95th percentile, largest.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from navlearn.control.base import Scan
from navlearn.maps import MapGenConfig, generate_map
from navlearn.ros.config import NodeConfig
from navlearn.ros.core import node_navigator

ANGLES = np.linspace(-np.pi, np.pi, 360, endpoint=False)


def run(planner: str, seconds: float) -> dict[str, object]:
    """The map callback's and the ticks' wall times [ms] with `planner`."""
    nav = node_navigator(NodeConfig(global_planner=planner))
    grid = generate_map(MapGenConfig.for_family("warehouse", width_m=80.0, height_m=60.0), 0)
    prepare = getattr(nav, "prepare_map", None)  # navlearn before session 35: set_map built all under the lock
    t0 = time.perf_counter()
    ready = prepare(grid) if prepare else grid
    t1 = time.perf_counter()
    nav.set_map(ready)
    t2 = time.perf_counter()
    free = np.argwhere(nav.costmap.data == 0)  # type: ignore[union-attr]
    near, far = free[np.argmin(free.sum(axis=1))], free[np.argmax(free.sum(axis=1))]
    start, goal = nav.costmap.cell_to_world(np.stack([near, far]))  # type: ignore[union-attr]

    def feed(now: float, k: int) -> None:
        nav.update_odometry([start[0], start[1], 0.0], [0.0, 0.0], now)
        ranges = np.full(360, np.inf)
        ranges[(np.arange(360) + k) % 360 < 30] = 1.0 + 0.01 * k  # returns that mark new cells
        nav.update_scan(Scan(ranges, ANGLES, 12.0), now)

    now = 0.0
    feed(now, 0)
    nav.set_goal(goal, now)
    ticks, k, end = [], 0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        k, now = k + 1, now + 0.1
        feed(now, k)
        t = time.perf_counter()
        nav.step(now)
        ticks.append(1e3 * (time.perf_counter() - t))
        time.sleep(max(0.0, 0.1 - ticks[-1] / 1e3))
    return {
        "planner": planner,
        "cells": list(grid.shape),
        "prepare_map_ms": round(1e3 * (t1 - t0), 1),
        "set_map_ms": round(1e3 * (t2 - t1), 2),
        "ticks": len(ticks),
        "tick_ms_median": round(float(np.median(ticks)), 2),
        "tick_ms_p95": round(float(np.percentile(ticks, 95)), 2),
        "tick_ms_max": round(max(ticks), 1),
        "stalls": nav.stalls,
        "replans": nav.replans,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planner", default="astar", choices=["astar", "neural"])
    parser.add_argument("--seconds", type=float, default=25.0)
    parser.add_argument("--json", type=Path, help="also write the result as JSON")
    args = parser.parse_args()
    result = run(args.planner, args.seconds)
    print(json.dumps(result))
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
