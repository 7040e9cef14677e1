"""What the learned DWA adds to the DWA control cycle on the CPU, measured side by side.

    python benchmarks/bench_learned_dwa.py [--cycles 300] [--repeats 5] [--model PATH]

States are recorded along the `obstacle` scenario driven by DWA. At each state, one full cycle
of the DWAPlanner (evaluate + weighted argmin + special cases) and one of the LearnedDWAPlanner
(evaluate + 511-dim observation + MLP + soft mask + shield + special cases), over all states in
turn, the two alternating for --repeats passes; medians per cycle. The learned cycle's own parts
(observation, network, shield) are timed alone as well. Model: the shipped BC model, or --model.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.learned.features import build_observation
from navlearn.control.learned.selector import LearnedDWAPlanner, shield, shipped_model_path
from navlearn.sim.episode import Simulation
from navlearn.sim.scenarios import load_scenario


def recorded_states(n: int) -> tuple[np.ndarray, list[tuple[RobotState, Scan]]]:
    """(the path, (state, scan) at n cycles) along the obstacle scenario driven by DWA."""
    planner = DWAPlanner()
    sim = Simulation(load_scenario("obstacle"), planner, seed=0, replan_period=0.0)
    path = planner.path.copy()
    out = []
    while len(out) < n and not planner.goal_reached(sim.state):
        scan = sim.sense()
        out.append((sim.state, scan))
        sim.apply(planner.cycle(sim.state, scan).command)
    return path, out


def per_call(fn: Callable[[RobotState, Scan], object], states: list[tuple[RobotState, Scan]]) -> list[float]:
    """Seconds of fn at each state."""
    times = []
    for state, scan in states:
        t0 = time.perf_counter()
        fn(state, scan)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--model", default=str(shipped_model_path("bc")))
    args = parser.parse_args()
    path, states = recorded_states(args.cycles)
    dwa = DWAPlanner()
    learned = LearnedDWAPlanner.from_file(args.model)
    for p in (dwa, learned):
        p.set_plan(path)
        p.cycle(*states[0])  # JIT warm-up
    dwa_t: list[float] = []
    learned_t: list[float] = []
    for _ in range(args.repeats):
        for p in (dwa, learned):
            p.set_plan(path)
        dwa_t += per_call(dwa.cycle, states)
        learned_t += per_call(learned.cycle, states)
    cycles = [learned.evaluate(s, sc) for s, sc in states]
    obs = [build_observation(c, s, learned.goal, sc) for c, (s, sc) in zip(cycles, states, strict=True)]
    z = [learned.selector.adjusted(o) for o in obs]
    parts: dict[str, list[float]] = {"observation": [], "network": [], "shield": []}
    for _ in range(args.repeats):
        for c, (s, sc), o, zz in zip(cycles, states, obs, z, strict=True):
            t0 = time.perf_counter()
            build_observation(c, s, learned.goal, sc)
            t1 = time.perf_counter()
            learned.selector.adjusted(o)
            t2 = time.perf_counter()
            shield(zz, c.valid)
            t3 = time.perf_counter()
            parts["observation"].append(t1 - t0)
            parts["network"].append(t2 - t1)
            parts["shield"].append(t3 - t2)
    md, ml = 1e3 * statistics.median(dwa_t), 1e3 * statistics.median(learned_t)
    hidden = tuple(w.shape[1] for w in learned.selector.weights[:-1])
    print(f"Control cycle over {len(states)} states of the obstacle scenario x {args.repeats} passes (median ms)")
    print(f"model: {args.model} (hidden widths {hidden})")
    print("| cycle | median ms | ratio to DWA |")
    print("|---|---|---|")
    print(f"| DWAPlanner.cycle | {md:.4f} | 1.00x |")
    print(f"| LearnedDWAPlanner.cycle | {ml:.4f} | {ml / md:.2f}x |")
    print(f"added by the learned cycle: {ml - md:.4f} ms (target <= 0.2 ms)")
    print("| learned part alone | median ms |")
    print("|---|---|")
    for name, t in parts.items():
        print(f"| {name} | {1e3 * statistics.median(t):.4f} |")


if __name__ == "__main__":
    main()
