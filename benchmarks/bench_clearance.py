"""Time of one `World.clearance` call on the obstacle scenario's world, for one point and for 16
(20,000 calls each, one thread): `OMP_NUM_THREADS=1 python benchmarks/bench_clearance.py`; with
`PYTHONPATH=<another checkout>/src` it times that checkout's code (BENCHMARKS.md)."""

import time

import numpy as np

from navlearn.sim.scenarios import load_scenario
from navlearn.sim.world import World

CALLS = 20_000


def main() -> None:
    scenario = load_scenario("obstacle")
    world = World(scenario.grid, scenario.obstacles)
    one = np.array([[4.5, 7.6]])
    world.clearance(one)  # numba's compile
    for points in (one, np.random.default_rng(0).uniform([1, 1], [11, 9], (16, 2))):
        t0 = time.perf_counter()
        for _ in range(CALLS):
            world.clearance(points)
        print(f"{len(points)} point(s): {(time.perf_counter() - t0) / CALLS * 1e6:.2f} us a call")


if __name__ == "__main__":
    main()
