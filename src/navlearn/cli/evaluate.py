"""`navlearn evaluate local|global|offline`: closed-loop suites, paired global-planner comparisons, Table VI."""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from navlearn.cli import learned as learned_cli
from navlearn.cli.common import (
    DEFAULT_OUT,
    add_episode_config_options,
    add_executor_options,
    add_global_planner_options,
    add_live_options,
    add_neural_options,
    add_realism_option,
    add_robot_option,
    at_most,
    check_executor_args,
    episode_config_from_args,
    executor_from_args,
    global_planners_from_args,
    live_view_from_args,
    max_windows,
    neural_planner_from_args,
    non_negative_int,
    parse_names,
    path_arg,
    positive_int,
    realism_from_args,
    warn_if_blind,
)
from navlearn.config import save_yaml
from navlearn.errors import ConfigError, InputError
from navlearn.evaluation.suites import DISTRACTED_FRACTION, LATE_NOTICE_M, WALKER_MODES
from navlearn.registry import LOCAL_PLANNERS, SUITES, make_global_planner

MAX_MAPS = 10_000
"""Most generated maps of `evaluate global --family` (each is made before the first plan)."""

DEFAULT_GLOBAL_PLANNERS = "astar,neural"
"""The planners `evaluate global` compares by default."""


def add_parser(sub: Any) -> None:
    ev = sub.add_parser("evaluate", help="run evaluation suites")
    ev_sub = ev.add_subparsers(dest="evaluate_command", required=True, metavar="KIND")
    local = ev_sub.add_parser("local", help="closed-loop suites of local planners (paired trials)")
    local.add_argument("--suite", required=True, choices=SUITES.names(), help="an evaluation suite")
    local.add_argument(
        "--maps", nargs="+", default=(), help="maps of the maps suite: map_server files or built-in names"
    )
    local.add_argument(
        "--scenarios",
        nargs="+",
        default=(),
        help="scenarios of the scenarios suite: scenario YAML files or built-in scenario names",
    )
    local.add_argument("--barn-dir", type=path_arg, help="BARN folder with grid_files/ and path_files/")
    local.add_argument("--worlds", help="BARN world ids, e.g. 3,9,15 (default: all in --barn-dir)")
    local.add_argument(
        "--controller",
        default="dwa",
        help=f"local planners, comma-separated: {', '.join(LOCAL_PLANNERS.names())} or model files (default dwa)",
    )
    add_global_planner_options(local, many=True)
    add_episode_config_options(local)
    add_realism_option(local)
    add_robot_option(local)
    local.add_argument(
        "--walkers",
        choices=WALKER_MODES,
        help="pedestrians of dynamic, crowd and barn_dynamic: they give way to the robot (yield), walk on as if "
        f"it were not there (ignore), give way only once it is within {LATE_NOTICE_M} m (late) or "
        f"{100 * DISTRACTED_FRACTION:.0f}%% of them, distracted, walk on and the others give way (mixed); "
        "default the suite's (yield; barn_dynamic: ignore, as DynaBARN)",
    )
    local.add_argument("--model", type=path_arg, help="model file for the learned controller (or for bc or ppo)")
    local.add_argument(
        "--runs",
        type=int,
        default=10,
        help="runs per scenario (static, obstacle, scenarios), per base scenario (dynamic: static and obstacle, so "
        "2 x N), per world (barn, barn_dynamic), per map (maps); scenarios drawn (random, crowd); default 10",
    )
    local.add_argument("--seed", type=non_negative_int, default=0, help="first seed (default 0)")
    add_executor_options(local, "the runs (with --live: one at a time in this process)")
    local.add_argument(
        "--batch",
        type=int,
        help="runs each worker steps together, batched, the next run starting as one ends (default 16, "
        "navlearn.evaluation.runner.BATCH; the same results as 1, one at a time; runs with --bags or --live go one "
        "at a time)",
    )
    local.add_argument("--out", type=path_arg, help="output folder (default navlearn_out/eval/SUITE)")
    local.add_argument("--bags", type=path_arg, help="also write every run as a ROS 2 bag (MCAP) into this folder")
    local.add_argument("--json", action="store_true", help="print one JSON object")
    add_live_options(local)
    local.set_defaults(handler=run_local)
    learned_cli.add_offline_parser(ev_sub)

    glob = ev_sub.add_parser("global", help="paired comparison of global planners on the same start-goal pairs")
    where = glob.add_mutually_exclusive_group(required=True)
    where.add_argument("--maps", nargs="+", help="map files (map_server yaml, MovingAI .map, BARN .npy)")
    where.add_argument("--family", choices=["open", "obstacle_rich"], help="generated test maps (never training maps)")
    where.add_argument(
        "--data", type=path_arg, help="rollout success of the neural planner on a dataset split's episodes (--split)"
    )
    glob.add_argument("--split", choices=["train", "val", "test"], default="test", help="with --data (default test)")
    glob.add_argument(
        "--n-maps",
        type=at_most(MAX_MAPS),
        default=5,
        help=f"generated maps with --family (default 5, at most {MAX_MAPS})",
    )
    glob.add_argument("--pairs", type=positive_int, default=20, help="start-goal pairs per map (default 20)")
    glob.add_argument("--seed", type=non_negative_int, default=0, help="seed of the pairs drawn (default 0)")
    glob.add_argument(
        "--planner",
        default=DEFAULT_GLOBAL_PLANNERS,
        help=f"comma-separated planners (default {DEFAULT_GLOBAL_PLANNERS})",
    )
    glob.add_argument(
        "--paper-model", type=path_arg, help="checkpoint of the paper variant, for the planner neural_paper"
    )
    add_neural_options(glob)
    glob.add_argument(
        "--out",
        type=path_arg,
        help="write summary.json, results.md, examples.md, figures and pairs.jsonl here (each map's plans as it "
        "ends: a re-run with the same options reuses them)",
    )
    glob.add_argument("--robot-radius", type=float, default=0.105, help="robot radius [m] (default 0.105)")
    glob.add_argument("--json", action="store_true", help="print one JSON object")
    add_executor_options(glob, "the maps (one task each; runtimes are measured in the worker that ran a map)")
    glob.set_defaults(handler=run_global)


def run_local(args: argparse.Namespace) -> int:
    from navlearn.evaluation.records import aggregate
    from navlearn.evaluation.report import write_figures, write_outputs
    from navlearn.evaluation.runner import BATCH, build_trials, check_suite_folder, run_suite, scenario_for, suite_of
    from navlearn.evaluation.suites import BarnSuite, MapsSuite, ScenariosSuite
    from navlearn.paths import check_folder, check_writable_folder, claim_folder

    suite = suite_of(args.suite)
    if args.maps and not isinstance(suite, MapsSuite):
        raise InputError(f"--maps is for the maps suite; the {args.suite} suite would ignore it")
    if args.scenarios and not isinstance(suite, ScenariosSuite):
        raise InputError(f"--scenarios is for the scenarios suite; the {args.suite} suite would ignore them")
    if (args.barn_dir or args.worlds) and not isinstance(suite, BarnSuite):
        raise InputError(f"--barn-dir and --worlds are for the BARN suites; the {args.suite} suite would ignore them")
    if args.walkers and not hasattr(suite, "walkers"):  # the people's suites name their default mode
        raise InputError(f"--walkers is for the suites with people; the {args.suite} suite has none")
    controllers = parse_names(args.controller, "--controller")
    worlds = None
    if args.worlds:
        try:
            worlds = [int(w) for w in args.worlds.split(",")]
        except ValueError:
            raise InputError(f"--worlds must be comma-separated integers, got {args.worlds!r}") from None
        if len(set(worlds)) < len(worlds):  # each would count twice in the means
            raise InputError(f"--worlds names a world more than once: {args.worlds}")
    from navlearn.control.kinematics import TURTLEBOT3_BURGER
    from navlearn.registry import make_local_planner

    config = episode_config_from_args(args)
    realism = realism_from_args(args)
    models = learned_cli.model_map(controllers, args.model)
    global_planners = parse_names(args.global_planner, "--global-planner")
    global_models = {g: str(args.global_model) for g in global_planners if g != "astar"} if args.global_model else {}
    if args.global_model and not global_models:
        raise InputError("--global-model goes with a neural global planner in --global-planner (astar takes none)")
    local = {n: make_local_planner(n, TURTLEBOT3_BURGER, config.dwa, models.get(n)) for n in controllers}
    warn_if_blind(local, config.navigation.movers)  # and a bad name or model fails before any run
    made = {name: make_global_planner(name, global_models.get(name)) for name in global_planners}
    global_max_windows = max_windows(made, args.max_window)
    trials = build_trials(
        args.suite,
        controllers,
        args.runs,
        args.seed,
        args.maps,
        args.barn_dir,
        worlds,
        models,
        global_planners,
        global_models,
        config,
        realism,
        args.robot or "",
        args.walkers or "",
        global_max_windows,
        args.scenarios,
    )
    out = check_folder(args.out or DEFAULT_OUT / "eval" / args.suite, "evaluate local")
    check_suite_folder(out, args.suite)
    if args.batch is not None and args.batch < 1:  # before the folder is claimed
        raise ConfigError(f"--batch must be >= 1, got {args.batch}")
    if args.bags is not None and Path(args.bags).exists() and not Path(args.bags).is_dir():
        raise InputError(f"--bags {args.bags}: a file is in the way of the bags' folder")
    if args.bags is not None:  # a folder it cannot write in fails now, not in the first run's task
        check_writable_folder(args.bags)
    if args.live and (args.executor != "local" or (args.workers or 1) > 1):
        print("live view: the runs go one at a time in this process (--executor, --workers ignored)", file=sys.stderr)
    live = live_view_from_args(args)
    check_executor_args(args)
    claim_folder(out, "evaluate local")
    try:
        with nullcontext() if live else executor_from_args(args) as executor:
            results = run_suite(
                trials,
                out,
                progress=not args.json,
                bag_dir=args.bags,
                live=live,
                batch=BATCH if args.batch is None else args.batch,
                executor=executor,
            )
    finally:
        if live:
            live.close()
    files = [out / "runs.jsonl", save_yaml(config, out / "config.yaml"), save_yaml(realism, out / "realism.yaml")]
    summary = aggregate(results)
    files += write_outputs(out, args.suite, results, summary, run_conditions(args, suite, config, realism, len(trials)))
    first_key = trials[0].key
    files += write_figures(out, scenario_for(trials[0]), [r for r in results if r.key == first_key])
    if args.json:
        print(json.dumps({"suite": args.suite, "controllers": summary, "out": str(out)}))
    else:
        from navlearn.evaluation.report import summary_table

        print(summary_table(args.suite, summary))
        print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def run_conditions(args: argparse.Namespace, suite: Any, config: Any, realism: Any, runs: int) -> dict[str, str]:
    """What a suite's runs were made under, for its summary.json and table.md."""
    from navlearn import __version__
    from navlearn.report import git_commit

    walkers = args.walkers or getattr(suite, "walkers", "")
    return {
        "command": getattr(args, "command_line", "navlearn evaluate local"),
        "navlearn": f"{__version__} (commit {git_commit()})",
        "robot": args.robot or "each scenario's own (turtlebot3_burger; jackal on BARN)",
        "realism": realism.name,
        "movers told to the local planner": config.navigation.movers,
        **({"walkers": walkers} if walkers else {}),
        "seeds": f"{args.seed}..{args.seed + args.runs - 1}",
        "runs, every planner pair": str(runs),
    }


def run_global(args: argparse.Namespace) -> int:
    from navlearn.evaluation.global_planners import (
        check_pairs,
        results_table,
        run_pairs,
        split_rollout_success,
        summarise,
        write_global_outputs,
    )
    from navlearn.maps import Costmap, MapGenConfig, generate_map, resolve_map
    from navlearn.paths import check_writable_folder, claim_folder
    from navlearn.planning.neural.dataset import SPLIT_MAP_SEED_BASE

    if args.data:  # options of the paired comparison would be ignored without a word
        if args.out:
            raise ConfigError("--out goes with --maps or --family; with --data the result is printed (--json)")
        if args.planner not in (DEFAULT_GLOBAL_PLANNERS, "neural"):
            raise ConfigError(
                "with --data the neural planner's rollout is measured (--model, --tries, --backtrack); "
                f"--planner {args.planner} goes with --maps or --family"
            )
        result = split_rollout_success(neural_planner_from_args(args), args.data, args.split)
        print(
            json.dumps(result)
            if args.json
            else f"{args.split} episodes {result['episodes']}: rollout success "
            f"{100 * result['success_rate']:.1f}% {result['statuses']} "
            + (
                "(the paper's rollout, as Table I's)"
                if args.tries == 1 and args.backtrack == 0
                else "(the planner's rollout with its tries, backtracking and search; Table I's is the paper's: "
                "--tries 1 --backtrack 0)"
            )
        )
        return 0
    check_executor_args(args)
    check_pairs(args.pairs)
    if args.maps:
        grids = [resolve_map(m) for m in args.maps]
    else:
        base = SPLIT_MAP_SEED_BASE["test"] + 500_000 + args.seed * 1000
        grids = [generate_map(MapGenConfig.for_family(args.family), base + i) for i in range(args.n_maps)]
    costmaps = [Costmap.from_grid(g, robot_radius=args.robot_radius) for g in grids]
    names = parse_names(args.planner, "--planner")
    planners = global_planners_from_args(names, args, args.paper_model)
    if args.out:  # once the options are taken; a place that cannot hold the outputs fails before any pair
        check_writable_folder(claim_folder(args.out, "evaluate global"))
    cache = (Path(args.out) / "pairs.jsonl", _planners_digest(args, names)) if args.out else None
    with executor_from_args(args) as executor:
        records = run_pairs(costmaps, planners, args.pairs, args.seed, executor=executor, cache=cache)
    summary = summarise(records)
    where = ", ".join(args.maps) if args.maps else f"{args.n_maps} generated {args.family} test maps"
    title = f"Global planners on {where}: {args.pairs} pairs per map, seed {args.seed}"
    if args.out:
        write_global_outputs(args.out, title, costmaps, records)
    if args.json:
        print(json.dumps({"planners": summary}))
    else:
        print(results_table(title, summary), end="")
        if args.out:
            print(f"wrote {args.out}/summary.json, results.md, examples.md, pairs.jsonl and example figures")
    return 0


RUN_ONLY_OPTIONS = ("out", "json", "executor", "ray_address", "workers", "handler")
"""Options of `evaluate global` that change where and how it runs, not what it plans."""


def _planners_digest(args: argparse.Namespace, names: list[str]) -> str:
    """What makes the planners of `evaluate global`: its options (but `RUN_ONLY_OPTIONS`) and
    the contents of the model files they name."""
    from navlearn.evaluation.runner import file_digest

    options = {k: v for k, v in vars(args).items() if k not in RUN_ONLY_OPTIONS}
    files = [args.model, args.paper_model, *(n for n in names if Path(n).is_file())]
    digests = {str(f): file_digest(str(f)) for f in files if f and Path(f).is_file()}
    text = json.dumps([options, digests], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
