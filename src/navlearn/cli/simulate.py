"""`navlearn simulate`: one closed-loop episode in the simulator."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from navlearn.cli.common import (
    EXIT_NO_PATH,
    add_episode_config_options,
    add_global_planner_options,
    add_live_options,
    add_realism_option,
    add_robot_option,
    episode_config_from_args,
    live_view_from_args,
    max_windows,
    non_negative_int,
    path_arg,
    realism_from_args,
    warn_if_blind,
)
from navlearn.cli.learned import TAKE_MODEL
from navlearn.errors import InputError
from navlearn.paths import check_writable_folder
from navlearn.registry import LOCAL_PLANNERS

OTHER_IMAGES = (".gif", ".jpg", ".jpeg", ".svg", ".pdf", ".bmp", ".tif", ".tiff", ".webp", ".eps")
"""Image suffixes `--plot` refuses (its figure is a PNG; any other name is a folder)."""


def add_parser(sub: Any) -> None:
    sim = sub.add_parser("simulate", help="run one closed-loop episode in the simulator")
    sim.add_argument("--scenario", required=True, help="a built-in scenario (static, obstacle) or a scenario YAML")
    sim.add_argument(
        "--controller",
        default="dwa",
        help=f"local planner: {', '.join(LOCAL_PLANNERS.names())} (learned: --model) or a model file",
    )
    sim.add_argument("--model", type=path_arg, help="model file of the local planner (learned; or bc, ppo)")
    add_global_planner_options(sim, many=False)
    sim.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        help="seed of the episode's noise: the lidar's and the realism profile's draws (default 0)",
    )
    add_episode_config_options(sim)
    add_realism_option(sim)
    add_robot_option(sim)
    sim.add_argument(
        "--plot",
        type=path_arg,
        help="trajectory figure: a .png file, or a folder for SCENARIO_[GLOBAL+]LOCAL_SEED.png",
    )
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--bag", type=path_arg, help="write the episode as a ROS 2 bag (MCAP) folder")
    add_live_options(sim)

    sim.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from navlearn.evaluation.metrics import episode_summary
    from navlearn.registry import make_global_planner
    from navlearn.sim.episode import run_episode
    from navlearn.sim.scenarios import load_scenario

    scenario = load_scenario(args.scenario)
    if args.robot:
        scenario = replace(scenario, robot=args.robot)
    if args.bag and Path(args.bag).exists():
        raise InputError(f"--bag {args.bag} already exists")
    if args.plot is not None and args.plot.suffix.lower() in OTHER_IMAGES:  # a.gif became a folder a.gif
        raise InputError(f"--plot {args.plot}: a .png file or a folder (the figure is a PNG)")
    figure_file = args.plot is not None and args.plot.suffix.lower() == ".png"
    config, realism = episode_config_from_args(args), realism_from_args(args)  # before any folder is made
    plot_folder = args.plot.parent if figure_file else args.plot
    for folder in (plot_folder, args.bag and Path(args.bag).parent):  # a place that cannot hold the
        if folder:  # outputs fails now, not after the episode
            check_writable_folder(folder)
    if args.model is not None and args.controller not in TAKE_MODEL:  # as evaluate local refuses it
        raise InputError(f"--model PATH goes with --controller {', '.join(TAKE_MODEL)}, not {args.controller}")
    from navlearn.control.kinematics import robot_profile
    from navlearn.registry import make_local_planner

    local = make_local_planner(args.controller, robot_profile(scenario.robot), config.dwa, args.model)
    warn_if_blind({args.controller: local}, config.navigation.movers)
    global_planner = make_global_planner(args.global_planner, args.global_model)
    for side in max_windows({args.global_planner: global_planner}, args.max_window).values():
        global_planner.set_max_size(side)  # type: ignore[attr-defined]
    live = live_view_from_args(args)
    try:
        record = run_episode(
            scenario,
            controller=args.controller,
            seed=args.seed,
            config=config,
            model=args.model,
            keep_scans=args.bag is not None,
            global_planner=global_planner,
            realism=realism,
            **(live.episode_hooks({"controller": args.controller, "seed": args.seed}) if live else {}),
        )
        if live:
            live.show_end(record)
    finally:
        if live:
            live.close()
    summary = {**episode_summary(record), "global_planner": args.global_planner}
    if record.outcome == "no_path":
        summary["no_path_reason"] = record.no_path_reason
    if args.bag:
        from navlearn.ros.bag import write_episode_bag

        summary["bag"] = str(write_episode_bag(args.bag, record, scenario))
    if args.plot:
        from navlearn.paths import output_file
        from navlearn.sim.render import save_episode_figure

        planners = args.controller if args.global_planner == "astar" else f"{args.global_planner}+{args.controller}"
        name = args.plot if figure_file else output_file(args.plot, f"{scenario.name}_{planners}_{args.seed}", ".png")
        title = f"{scenario.name}: {args.global_planner}+{args.controller}"
        figure = save_episode_figure(name, scenario, [record], title)
        summary["figure"] = str(figure)
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{scenario.name} with {args.global_planner}+{args.controller} (seed {args.seed}): {record.outcome} "
            f"after {summary['time_s']} s, driven {summary['path_length_m']} m "
            f"(first plan {summary['reference_length_m']} m), "
            f"goal error {summary['goal_error_m']} m"
            + (f": {record.no_path_reason}" if record.outcome == "no_path" else "")
        )
        if args.plot:
            print(f"figure: {summary['figure']}")
        if args.bag:
            print(f"bag: {summary['bag']}")
    return 0 if record.outcome == "success" else EXIT_NO_PATH
