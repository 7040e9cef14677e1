"""`navlearn plan`: one global path on a map."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from navlearn.cli.common import (
    EXIT_NO_PATH,
    add_costmap_options,
    add_neural_options,
    costmap_from_args,
    file_of,
    global_planners_from_args,
    parse_pair,
    refuse_unused_neural_options,
)
from navlearn.errors import InputError
from navlearn.planning import AStarConfig
from navlearn.planning.base import warm_up
from navlearn.registry import GLOBAL_PLANNERS


def add_parser(sub: Any) -> None:
    plan = sub.add_parser("plan", help="plan a global path on a map")
    plan.add_argument("--map", required=True, help="map file (.yaml, .map, .npy) or a built-in map name")
    plan.add_argument("--start", required=True, help="start 'X,Y' [m] (or 'ROW,COL' with --cells)")
    plan.add_argument("--goal", required=True, help="goal 'X,Y' [m] (or 'ROW,COL' with --cells)")
    plan.add_argument("--cells", action="store_true", help="start and goal are (row, col) cells")
    plan.add_argument(
        "--planner",
        default="astar",
        help=f"global planner: {', '.join(GLOBAL_PLANNERS.names())} or a model file (default astar; astar takes "
        "the A* options below, neural the neural planner's)",
    )
    add_neural_options(plan)
    astar = AStarConfig()
    plan.add_argument(
        "--cost-weight",
        type=float,
        default=astar.cost_weight,
        help=f"A* high-cost penalty weight (default {astar.cost_weight})",
    )
    plan.add_argument(
        "--turn-weight",
        type=float,
        default=astar.turn_weight,
        help=f"A* cost per 45-degree turn [cells] (default {astar.turn_weight})",
    )
    plan.add_argument("--allow-unknown", action="store_true", help="plan through unknown cells")
    plan.add_argument("--allow-corner-cutting", action="store_true", help="allow diagonals past one blocked side")
    add_costmap_options(plan)
    plan.add_argument("--plot", type=file_of(".png"), help="write a PNG of the costmap and the path")
    plan.add_argument("--json", action="store_true", help="print one JSON object")

    plan.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from navlearn.maps import resolve_map
    from navlearn.planning import AStarPlanner
    from navlearn.viz import save_plan_figure

    kind = int if args.cells else float
    start, goal = parse_pair(args.start, "--start", kind), parse_pair(args.goal, "--goal", kind)
    grid = resolve_map(args.map)
    costmap = costmap_from_args(args, grid)
    config = AStarConfig(
        cost_weight=args.cost_weight,
        turn_weight=args.turn_weight,
        allow_unknown=args.allow_unknown,
        allow_corner_cutting=args.allow_corner_cutting,
    )
    if args.planner != "astar":
        if args.allow_unknown or args.allow_corner_cutting:  # the price below ignores them: they would do nothing
            raise InputError(f"--allow-unknown and --allow-corner-cutting are A*'s, not {args.planner}'s")
        planner = global_planners_from_args([args.planner], args)[args.planner]
    else:
        refuse_unused_neural_options([args.planner], args)
        planner = AStarPlanner(config)
    warm_up(planner)  # the time printed is the query's, not the process's one-time set-up
    result = planner.plan_cells(costmap, start, goal) if args.cells else planner.plan(costmap, start, goal)
    label = "A*" if args.planner == "astar" else args.planner
    if args.plot and result.ok:
        save_plan_figure(
            args.plot, costmap, {label: result}, result.path[0], result.path[-1], title=f"{grid.name}: {label}"
        )
    # every planner's path priced by A*'s cost (the planners' own `cost` units differ: the neural
    # planner's is its length in cells), so that two commands' numbers compare
    astar_cost = config.path_cost(costmap.data, result.cells) if result.ok else None
    if args.json:
        print(json.dumps(result.to_dict() | {"astar_cost": astar_cost}))
    elif result.ok:
        print(
            f"{result.status.name}: {result.length_m:.3f} m, A* cost {astar_cost:.2f}, "
            f"{len(result.cells)} cells, {result.expansions} {'expansions' if label == 'A*' else 'rollout steps'}, "
            f"{1e3 * result.runtime_s:.1f} ms"
        )
        if args.plot:
            print(f"figure: {args.plot}")
    if not result.ok:
        unplotted = "; no figure written" if args.plot else ""
        print(f"navlearn: no path: {result.status.name}: {result.message}{unplotted}", file=sys.stderr)
        return EXIT_NO_PATH
    return 0
