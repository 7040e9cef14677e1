"""Closed-loop outcomes behind the neural planner with and without `refine` (issue 15).

    python benchmarks/neural_refine_closed_loop.py [--suite obstacle] [--maps MAP ...] [--controller dwa,bc,ppo]
                                                   [--runs 10] [--seed 0] [--fallback on|off] [--json out.json]

The suite's paired trials (`build_trials`, the shipped learned models) are run twice, behind the
shipped neural planner with `refine` off (the default) and on, with A* behind it unless
`--fallback off` (`neural_fallback`, the demo's and the ROS node's choice). Prints the runs that
reached the goal per controller, and the outcome of each seed.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from navlearn.evaluation.runner import build_trials, scenario_for
from navlearn.planning.neural.planner import NeuralPlanner
from navlearn.sim.episode import run_episode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="obstacle")
    parser.add_argument("--maps", nargs="*", default=[], help="map files of the `maps` suite")
    parser.add_argument("--controller", default="dwa,bc,ppo")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fallback", choices=["on", "off"], default="on")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    trials = build_trials(args.suite, args.controller.split(","), args.runs, args.seed, maps=args.maps)
    outcomes: dict[str, dict[str, list[str]]] = {}
    for refine in (False, True):
        planner = NeuralPlanner.from_checkpoint(fallback=args.fallback == "on", refine=refine)
        rows = outcomes.setdefault("on" if refine else "off", {})
        for t in trials:
            record = run_episode(scenario_for(t), t.controller, t.seed, global_planner=planner, config=t.config)
            rows.setdefault(t.controller, []).append(record.outcome)
    seeds = f"seeds {args.seed}..{args.seed + args.runs - 1}"
    print(f"{args.suite}, {seeds}, fallback {args.fallback}: runs reaching the goal")
    print("| refine | " + " | ".join(outcomes["off"]) + " |")
    print("|---|" + "---|" * len(outcomes["off"]))
    for refine, rows in outcomes.items():
        print(f"| {refine} | " + " | ".join(f"{v.count('success')} / {len(v)}" for v in rows.values()) + " |")
    if args.json:
        args.json.write_text(json.dumps({"suite": args.suite, "seed": args.seed, "outcomes": outcomes}, indent=1))


if __name__ == "__main__":
    main()
