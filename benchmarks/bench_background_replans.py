"""How long a control cycle takes while the neural planner re-plans, in the cycle and in the
ROS node's worker thread (`Navigator(background_replans=...)`).

    OMP_NUM_THREADS=1 python benchmarks/bench_background_replans.py [--cycles 40] [--json FILE]

The map: a 100 x 100 m hall (2000^2 cells at 0.05 m) split by a wall whose only door, 0.6 m wide,
is at its far end, so every re-plan between the two sides near the other end needs the window
over the whole map at a side of 512 (k = 4; coarser windows close the door). The robot's
odometry stays at its start (the planner's work is the same at every re-plan); a cycle every
0.1 s of wall time, as the node's 10 Hz timer runs them (a cycle that overruns delays the next),
a re-plan due every 1 s (the node's default). Reported per mode: how long the call that sets the
goal holds up its caller (the node's goal callback, under the lock its tick needs), the wall time
of each re-plan taken, and of the cycles: median, 99th percentile, largest. Then, with the worker
thread: how long a new goal near the robot waits for its decision when it comes 50 ms into such a
re-plan, with the re-plan cancelled (its `CancelToken`, the loop's default for a `Cancellable` planner) and without
(the running re-plan finishes first), `--goals` times each.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.maps import GridMap
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.registry import make_global_planner

START, GOAL, NEAR_GOAL = (2.0, 45.0), (2.0, 55.0), (3.0, 44.0)
NO_RETURNS = Scan(np.full(360, np.inf), np.linspace(-np.pi, np.pi, 360, endpoint=False))


def hall() -> GridMap:
    """The map of the module docstring."""
    occ = np.zeros((2000, 2000), bool)
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    occ[998:1002, :] = True
    occ[998:1002, 1980:1992] = False  # the door, 0.6 m, at x = 99-99.6 m
    return GridMap.from_occupancy(occ, 0.05)


def hall_navigator(planner: object, background: bool) -> tuple[Navigator, np.ndarray]:
    """A Burger's navigation loop on the hall with `planner`, the robot at START at t = 0, and its pose."""
    nav = Navigator(
        planner,  # type: ignore[arg-type]
        DWAPlanner(TURTLEBOT3_BURGER),
        TURTLEBOT3_BURGER,
        NavigatorConfig(progress_timeout=0.0),
        background_replans=background,
    )
    nav.set_map(hall())
    pose = np.array([*START, np.pi / 2])
    nav.update_odometry(pose, [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    return nav, pose


def run(background: bool, cycles: int) -> dict[str, object]:
    """Cycle and re-plan wall times [ms] of `cycles` cycles after the goal's first plan."""
    nav, pose = hall_navigator(make_global_planner("neural"), background)
    t0 = time.perf_counter()
    decision = nav.set_goal(GOAL, 0.0)
    set_goal_ms = 1e3 * (time.perf_counter() - t0)
    while decision.status == "planning":  # in the worker thread (background_replans)
        time.sleep(0.01)
        decision = nav.step(0.0).goal or decision
    assert decision.status == "accepted", decision.reason
    times, clock = [], time.perf_counter()
    for i in range(1, cycles + 1):
        time.sleep(max(0.0, clock + 0.1 * i - time.perf_counter()))
        now = time.perf_counter() - clock  # the loop's clock: wall time since the goal
        nav.update_odometry(pose, [0.0, 0.0], now)
        nav.update_scan(NO_RETURNS, now)
        t0 = time.perf_counter()
        nav.step(now)
        times.append(1e3 * (time.perf_counter() - t0))
    ranked = sorted(times)
    return {
        "background_replans": background,
        "set_goal_ms": round(set_goal_ms, 2),
        "replans_taken": nav.replans,
        "replan_ms": [round(1e3 * s, 1) for s in nav.plan_seconds[1:]],
        "cycle_ms_median": round(statistics.median(times), 2),
        "cycle_ms_p99": round(ranked[min(len(ranked) - 1, int(0.99 * len(ranked)))], 2),
        "cycle_ms_max": round(ranked[-1], 2),
    }


class Uncancellable:
    """A planner without `cancel`: the loop lets its running query finish."""

    def __init__(self, planner: object) -> None:
        self.plan = planner.plan  # type: ignore[attr-defined]


def goal_wait(cancel: bool) -> float:
    """Wall time [ms] from a new goal near the robot, set 50 ms into a whole-map re-plan, to its
    decision, with the loop's worker thread."""
    planner = make_global_planner("neural")
    nav, pose = hall_navigator(planner if cancel else Uncancellable(planner), True)
    decision, now, due = nav.set_goal(GOAL, 0.0), 0.0, np.inf
    while now < due:  # the goal's plan, then cycles up to the re-plan due 1 s after it was taken
        time.sleep(0.01)
        now += 0.01
        nav.update_odometry(pose, [0.0, 0.0], now)
        nav.update_scan(NO_RETURNS, now)
        step = nav.step(now)
        if step.goal is not None and step.goal.status == "accepted":
            due = now + 1.0
    time.sleep(0.05)  # the re-plan started in the last cycle runs
    t0 = time.perf_counter()
    decision = nav.set_goal(NEAR_GOAL, now)
    while decision.status == "planning":
        time.sleep(0.002)
        decision = nav.step(now).goal or decision
    assert decision.status == "accepted", decision.reason
    return 1e3 * (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=40)
    parser.add_argument("--goals", type=int, default=3, help="new goals timed during a re-plan, per mode")
    parser.add_argument("--json", type=Path, help="also write the results as JSON")
    args = parser.parse_args()
    results: list[dict[str, object]] = [run(background, args.cycles) for background in (False, True)]
    print("| plans | set_goal ms | re-plan ms (each) | cycle ms: median / p99 / max | re-plans taken |")
    print("|---|---|---|---|---|")
    for r in results:
        mode = "worker thread" if r["background_replans"] else "in the cycle"
        cycle = f"{r['cycle_ms_median']} / {r['cycle_ms_p99']} / {r['cycle_ms_max']}"
        print(f"| {mode} | {r['set_goal_ms']} | {r['replan_ms']} | {cycle} | {r['replans_taken']} |")
    waits = {cancel: [round(goal_wait(cancel), 1) for _ in range(args.goals)] for cancel in (True, False)}
    print(f"new goal 50 ms into a re-plan, ms to its decision: cancelled {waits[True]}, finished {waits[False]}")
    results.append({"goal_wait_ms_cancelled": waits[True], "goal_wait_ms_not_cancelled": waits[False]})
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
