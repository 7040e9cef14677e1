"""`navlearn` command line entry point. Errors in the input print one line on stderr and exit 2;
a planning query that finds no path exits 1."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from navlearn import __version__
from navlearn.cli import learned as learned_cli
from navlearn.cli.ros import add_parsers as add_ros_parsers
from navlearn.errors import InputError, NavlearnError

EXIT_NO_PATH = 1
EXIT_BAD_INPUT = 2
DEFAULT_OUT = Path("navlearn_out")


def parse_pair(text: str, name: str, kind: type = float) -> tuple[float, float]:
    """'1.5,-2' -> (1.5, -2.0); raises InputError naming the option."""
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        a, b = (kind(p) for p in parts)
    except ValueError:
        raise InputError(f"{name} must be two {'integers' if kind is int else 'numbers'} 'A,B', got {text!r}") from None
    if not (np.isfinite(a) and np.isfinite(b)):
        raise InputError(f"{name} must be finite, got {text!r}")
    return (a, b)


def _add_costmap_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot-radius", type=float, default=0.105, help="robot radius [m] (default 0.105, TurtleBot3 Burger)"
    )
    p.add_argument("--inflation-radius", type=float, default=0.55, help="Nav2 inflation radius [m] (default 0.55)")
    p.add_argument("--cost-scaling", type=float, default=3.0, help="Nav2 cost_scaling_factor [1/m] (default 3.0)")


def _add_neural_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", type=Path, help="neural planner checkpoint (default: the model shipped in the package)")
    p.add_argument("--fallback", action="store_true", help="neural planner: fall back to A* when the rollout fails")
    p.add_argument(
        "--backtrack", type=int, default=8, help="neural planner: dead ends a rollout may back out of (default 8)"
    )
    p.add_argument(
        "--tries",
        type=int,
        default=4,
        help="neural planner: symmetries of the window tried in turn, 1..8 (default 4; 1 + --backtrack 0: the paper)",
    )
    p.add_argument(
        "--backend",
        choices=["auto", "torch", "onnx"],
        default="auto",
        help="neural planner inference: auto = onnxruntime for the shipped model when installed (default auto)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="navlearn", description="Learning-based indoor robot navigation.")
    parser.add_argument("--version", action="version", version=f"navlearn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser(
        "demo", help="A* and the neural planner, DWA and the learned DWA on built-in data; tables, report, GIF"
    )
    demo.add_argument(
        "--out", type=Path, default=DEFAULT_OUT / "demo", help="output folder (default navlearn_out/demo)"
    )

    plan = sub.add_parser("plan", help="plan a global path on a map")
    plan.add_argument("--map", required=True, help="map file (.yaml, .map, .npy) or a built-in map name")
    plan.add_argument("--start", required=True, help="start 'X,Y' [m] (or 'ROW,COL' with --cells)")
    plan.add_argument("--goal", required=True, help="goal 'X,Y' [m] (or 'ROW,COL' with --cells)")
    plan.add_argument("--cells", action="store_true", help="start and goal are (row, col) cells")
    plan.add_argument("--planner", choices=["astar", "neural"], default="astar", help="global planner (default astar)")
    _add_neural_options(plan)
    plan.add_argument("--cost-weight", type=float, default=3.0, help="A* high-cost penalty weight (default 3.0)")
    plan.add_argument("--turn-weight", type=float, default=0.5, help="A* cost per 45-degree turn [cells] (default 0.5)")
    plan.add_argument("--allow-unknown", action="store_true", help="plan through unknown cells")
    plan.add_argument("--allow-corner-cutting", action="store_true", help="allow diagonals past one blocked side")
    _add_costmap_options(plan)
    plan.add_argument("--plot", type=Path, help="write a PNG of the costmap and the path")
    plan.add_argument("--json", action="store_true", help="print one JSON object")

    sim = sub.add_parser("simulate", help="run one closed-loop episode in the simulator")
    sim.add_argument("--scenario", required=True, help="a built-in scenario (static, obstacle) or a scenario YAML")
    sim.add_argument("--controller", choices=["dwa", "teacher", "bc", "ppo"], default="dwa", help="local planner")
    sim.add_argument("--seed", type=int, default=0, help="seed of the lidar noise (default 0)")
    sim.add_argument("--dwa-config", type=Path, help="YAML file of DWAConfig fields (critic weights, horizon, ...)")
    sim.add_argument("--plot", type=Path, help="folder for a trajectory figure")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--bag", type=Path, help="write the episode as a ROS 2 bag (MCAP) folder")

    data = sub.add_parser("data", help="generate training data")
    data_sub = data.add_subparsers(dest="data_command", required=True, metavar="KIND")
    data_global = data_sub.add_parser("global", help="the A* expert dataset of the neural planner")
    data_global.add_argument("--preset", choices=["tiny", "quick", "paper", "real"], default="quick")
    data_global.add_argument("--out", type=Path, required=True, help="dataset folder (resumes if it exists)")
    data_global.add_argument("--workers", type=int, default=1, help="processes (default 1)")

    train = sub.add_parser("train", help="train learned planners")
    train_sub = train.add_subparsers(dest="train_command", required=True, metavar="KIND")
    train_global = train_sub.add_parser("global", help="the neural global planner")
    train_global.add_argument("--data", type=Path, required=True, help="dataset folder from `navlearn data global`")
    train_global.add_argument("--out", type=Path, required=True, help="run folder (metrics.csv, last.pt, best.pt)")
    train_global.add_argument("--variant", choices=["fast", "paper"], default="fast")
    train_global.add_argument("--width", type=int, default=32, help="channels of the first stage (default 32)")
    train_global.add_argument("--epochs", type=int, default=10)
    train_global.add_argument("--batch-size", type=int, default=64, help="samples per batch, paper variant (64)")
    train_global.add_argument(
        "--episodes-per-batch", type=int, default=8, help="episodes per batch, fast variant (default 8)"
    )
    train_global.add_argument("--lr", type=float, default=3e-4, help="AdamW learning rate (default 3e-4)")
    train_global.add_argument("--cosine", action="store_true", help="cosine learning-rate decay to 0 over the epochs")
    train_global.add_argument(
        "--bottleneck", type=int, default=4, help="fast variant: extra blocks at 1/8 resolution (default 4)"
    )
    train_global.add_argument(
        "--dense-cells", type=int, default=256, help="fast variant: cost-to-go-labelled cells per episode (default 256)"
    )
    train_global.add_argument("--max-steps-per-epoch", type=int, help="cap on batches per epoch (default: all)")
    train_global.add_argument(
        "--rollout-episodes", type=int, default=50, help="validation episodes rolled out per epoch (default 50)"
    )
    train_global.add_argument(
        "--init", type=Path, help="start from this checkpoint's weights (same network; fine-tuning)"
    )
    train_global.add_argument("--seed", type=int, default=0)
    learned_cli.add_train_parsers(train_sub)

    ev = sub.add_parser("evaluate", help="run evaluation suites")
    ev_sub = ev.add_subparsers(dest="evaluate_command", required=True, metavar="KIND")
    local = ev_sub.add_parser("local", help="closed-loop suites of local planners (paired trials)")
    local.add_argument("--suite", required=True, choices=["static", "obstacle", "random", "maps", "barn"])
    local.add_argument("--maps", nargs="+", default=(), help="map_server maps for the maps suite")
    local.add_argument("--barn-dir", type=Path, help="BARN folder with grid_files/ and path_files/")
    local.add_argument("--worlds", help="BARN world ids, e.g. 0,6,12 (default: all in --barn-dir)")
    local.add_argument("--controller", default="dwa", help="comma-separated: dwa, teacher, bc, ppo, learned")
    local.add_argument("--model", type=Path, help="model file for the learned controller (or for bc or ppo)")
    local.add_argument(
        "--runs",
        type=int,
        default=10,
        help="runs per scenario (static, obstacle), per world (barn), per map (maps); scenarios (random); default 10",
    )
    local.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    local.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    local.add_argument("--out", type=Path, help="output folder (default navlearn_out/eval/SUITE)")
    local.add_argument("--bags", type=Path, help="also write every run as a ROS 2 bag (MCAP) into this folder")
    local.add_argument("--json", action="store_true", help="print one JSON object")
    learned_cli.add_offline_parser(ev_sub)

    glob = ev_sub.add_parser("global", help="paired comparison of global planners on the same start-goal pairs")
    where = glob.add_mutually_exclusive_group(required=True)
    where.add_argument("--maps", nargs="+", help="map files (map_server yaml, MovingAI .map, BARN .npy)")
    where.add_argument("--family", choices=["open", "obstacle_rich"], help="generated test maps (never training maps)")
    where.add_argument(
        "--data", type=Path, help="rollout success of the neural planner on a dataset split's episodes (--split)"
    )
    glob.add_argument("--split", choices=["train", "val", "test"], default="test", help="with --data (default test)")
    glob.add_argument("--n-maps", type=int, default=5, help="generated maps with --family (default 5)")
    glob.add_argument("--pairs", type=int, default=20, help="start-goal pairs per map (default 20)")
    glob.add_argument("--seed", type=int, default=0)
    glob.add_argument("--planner", default="astar,neural", help="comma-separated planners (default astar,neural)")
    glob.add_argument("--paper-model", type=Path, help="checkpoint of the paper variant, for the planner neural_paper")
    _add_neural_options(glob)
    glob.add_argument("--out", type=Path, help="write summary.json, results.md, examples.md and figures here")
    glob.add_argument("--robot-radius", type=float, default=0.105, help="robot radius [m] (default 0.105)")
    glob.add_argument("--json", action="store_true", help="print one JSON object")

    rep = sub.add_parser("reproduce", help="the paper's whole pipeline, resumable, and one report")
    rep.add_argument("--preset", choices=["tiny", "quick", "paper"], default="quick", help="(default quick)")
    rep.add_argument("--out", type=Path, help="output folder (default navlearn_out/reproduce_PRESET)")
    rep.add_argument("--workers", type=int, default=1, help="processes for data and suites (default 1)")

    export = sub.add_parser("export", help="export trained models")
    export_sub = export.add_subparsers(dest="export_command", required=True, metavar="FORMAT")
    onnx = export_sub.add_parser("onnx", help="a learned model as ONNX (onnxruntime inference)")
    onnx.add_argument(
        "--kind",
        choices=["global", "local"],
        default="global",
        help="global: the fast neural global planner; local: the learned DWA's selector (default global)",
    )
    onnx.add_argument(
        "--model",
        type=Path,
        help="global: a fast-variant best.pt; local: a learned-DWA model file (default: the shipped model; local: PPO)",
    )
    onnx.add_argument("--out", type=Path, required=True, help="output .onnx file")

    maps = sub.add_parser("maps", help="generate or draw maps")
    maps_sub = maps.add_subparsers(dest="maps_command", required=True, metavar="ACTION")
    gen = maps_sub.add_parser("generate", help="write a procedural indoor map (map_server yaml + pgm)")
    gen.add_argument("--family", choices=["open", "obstacle_rich"], default="open")
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--size", default=None, help="'WIDTH,HEIGHT' [m] (default 12,9.6)")
    gen.add_argument("--resolution", type=float, default=0.05, help="cell size [m] (default 0.05)")
    gen.add_argument("--out", type=Path, required=True, help="output folder")
    show = maps_sub.add_parser("show", help="draw a map with its costmap")
    show.add_argument("map", help="map file or built-in map name")
    show.add_argument("--out", type=Path, required=True, help="PNG to write")
    _add_costmap_options(show)
    add_ros_parsers(sub)
    return parser


PAIR_OPTIONS = ("--start", "--goal", "--size")


def _join_negative_pairs(argv: Sequence[str]) -> list[str]:
    """Let '--start -2,-0.5' through argparse, which takes '-2,-0.5' for an option."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1] in PAIR_OPTIONS and arg[:1] == "-" and arg[1:2].isdigit() | (arg[1:2] == "."):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(_join_negative_pairs(sys.argv[1:] if argv is None else argv))
    try:
        if args.command == "demo":
            from navlearn.cli.demo import run_demo

            return run_demo(args.out)
        if args.command == "plan":
            return _plan(args)
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "evaluate":
            return _evaluate(args)
        if args.command == "data":
            return _data_global(args)
        if args.command == "train":
            return _train_global(args) if args.train_command == "global" else learned_cli.run_train(args)
        if args.command == "export":
            return _export_onnx(args)
        if args.command == "reproduce":
            from navlearn.cli.reproduce import reproduce

            html = reproduce(args.preset, args.out or DEFAULT_OUT / f"reproduce_{args.preset}", args.workers)
            print(f"report: {html} and {html.with_suffix('.md')}")
            return 0
        if args.command in ("ros", "replay"):
            from navlearn.cli.ros import run_replay, run_ros

            return run_ros(args) if args.command == "ros" else run_replay(args)
        if args.maps_command == "generate":
            return _generate(args)
        return _show(args)
    except NavlearnError as exc:
        print(f"navlearn: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"navlearn: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_BAD_INPUT


def _costmap(args: argparse.Namespace, grid):
    from navlearn.maps import Costmap

    return Costmap.from_grid(
        grid,
        robot_radius=args.robot_radius,
        inflation_radius=args.inflation_radius,
        cost_scaling_factor=args.cost_scaling,
    )


def _plan(args: argparse.Namespace) -> int:
    from navlearn.maps import resolve_map
    from navlearn.planning import AStarConfig, AStarPlanner
    from navlearn.viz import save_plan_figure

    kind = int if args.cells else float
    start, goal = parse_pair(args.start, "--start", kind), parse_pair(args.goal, "--goal", kind)
    grid = resolve_map(args.map)
    costmap = _costmap(args, grid)
    if args.planner == "neural":
        planner = _neural_planner(args)
    else:
        config = AStarConfig(
            cost_weight=args.cost_weight,
            turn_weight=args.turn_weight,
            allow_unknown=args.allow_unknown,
            allow_corner_cutting=args.allow_corner_cutting,
        )
        planner = AStarPlanner(config)
    result = planner.plan_cells(costmap, start, goal) if args.cells else planner.plan(costmap, start, goal)
    label = "neural" if args.planner == "neural" else "A*"
    if args.plot and result.ok:
        save_plan_figure(
            args.plot, costmap, {label: result}, result.path[0], result.path[-1], title=f"{grid.name}: {label}"
        )
    if args.json:
        print(json.dumps(result.to_dict()))
    elif result.ok:
        print(
            f"{result.status.name}: {result.length_m:.3f} m, cost {result.cost:.2f}, "
            f"{len(result.cells)} cells, {result.expansions} expansions, {1e3 * result.runtime_s:.1f} ms"
        )
        if args.plot:
            print(f"figure: {args.plot}")
    if not result.ok:
        print(f"navlearn: no path: {result.status.name}: {result.message}", file=sys.stderr)
        return EXIT_NO_PATH
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from navlearn.evaluation.metrics import episode_summary
    from navlearn.sim.episode import run_episode
    from navlearn.sim.scenarios import load_scenario

    scenario = load_scenario(args.scenario)
    if args.bag and Path(args.bag).exists():
        raise InputError(f"--bag {args.bag} already exists")
    dwa_config = None
    if args.dwa_config:
        from navlearn.config import load_yaml
        from navlearn.control.dwa import DWAConfig

        dwa_config = load_yaml(DWAConfig, args.dwa_config)
    record = run_episode(
        scenario, controller=args.controller, seed=args.seed, dwa_config=dwa_config, keep_scans=args.bag is not None
    )
    summary = episode_summary(record)
    if args.bag:
        from navlearn.ros.bag import write_episode_bag

        summary["bag"] = str(write_episode_bag(args.bag, record, scenario))
    if args.plot:
        from navlearn.sim.render import save_episode_figure

        figure = save_episode_figure(
            Path(args.plot) / f"{scenario.name}_{args.controller}_{args.seed}.png", scenario, [record]
        )
        summary["figure"] = str(figure)
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{scenario.name} with {args.controller} (seed {args.seed}): {record.outcome} after {summary['time_s']} s, "
            f"driven {summary['path_length_m']} m (A* reference {summary['reference_length_m']} m), "
            f"goal error {summary['goal_error_m']} m"
        )
        if args.plot:
            print(f"figure: {summary['figure']}")
        if args.bag:
            print(f"bag: {summary['bag']}")
    return 0 if record.outcome == "success" else EXIT_NO_PATH


def _evaluate(args: argparse.Namespace) -> int:
    if args.evaluate_command == "global":
        return _evaluate_global(args)
    if args.evaluate_command == "offline":
        return learned_cli.run_offline(args)
    from navlearn.evaluation.report import write_figures, write_outputs
    from navlearn.evaluation.runner import aggregate, build_trials, run_suite, scenario_for

    controllers = [c.strip() for c in args.controller.split(",") if c.strip()]
    worlds = None
    if args.worlds:
        try:
            worlds = [int(w) for w in args.worlds.split(",")]
        except ValueError:
            raise InputError(f"--worlds must be comma-separated integers, got {args.worlds!r}") from None
    models = learned_cli.model_map(controllers, args.model)
    trials = build_trials(args.suite, controllers, args.runs, args.seed, args.maps, args.barn_dir, worlds, models)
    for name in controllers:
        from navlearn.sim.episode import make_controller

        make_controller(name, "turtlebot3_burger", model=models.get(name))  # a bad name or model fails before any run
    out = args.out or DEFAULT_OUT / "eval" / args.suite
    results = run_suite(trials, out, workers=args.workers, progress=not args.json, bag_dir=args.bags)
    summary = aggregate(results)
    files = write_outputs(out, args.suite, results, summary)
    first_key = trials[0].key
    files += write_figures(out, scenario_for(trials[0]), [r for r in results if r["key"] == first_key])
    if args.json:
        print(json.dumps({"suite": args.suite, "controllers": summary, "out": str(out)}))
    else:
        from navlearn.evaluation.report import summary_table

        print(summary_table(args.suite, summary))
        print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def _evaluate_global(args: argparse.Namespace) -> int:
    from navlearn.evaluation.global_planners import (
        results_table,
        run_pairs,
        split_rollout_success,
        summarise,
        write_global_outputs,
    )
    from navlearn.maps import Costmap, MapGenConfig, generate_map, resolve_map
    from navlearn.planning import AStarPlanner
    from navlearn.planning.neural.dataset import SPLIT_MAP_SEED_BASE

    if args.data:
        result = split_rollout_success(_neural_planner(args), args.data, args.split)
        print(
            json.dumps(result)
            if args.json
            else f"{args.split} episodes {result['episodes']}: rollout success "
            f"{100 * result['success_rate']:.1f}% {result['statuses']}"
        )
        return 0
    if args.maps:
        grids = [resolve_map(m) for m in args.maps]
    else:
        base = SPLIT_MAP_SEED_BASE["test"] + 500_000 + args.seed * 1000
        grids = [generate_map(MapGenConfig.for_family(args.family), base + i) for i in range(args.n_maps)]
    costmaps = [Costmap.from_grid(g, robot_radius=args.robot_radius) for g in grids]
    planners: dict[str, Any] = {}
    for name in (p.strip() for p in args.planner.split(",") if p.strip()):
        if name == "astar":
            planners[name] = AStarPlanner()
        elif name == "neural":
            planners[name] = _neural_planner(args)
        elif name == "neural_paper":
            if args.paper_model is None:
                raise InputError("the planner neural_paper needs --paper-model PATH (a paper-variant best.pt)")
            planners[name] = _neural_planner(args, args.paper_model)
        else:
            raise InputError(f"unknown planner {name!r}; available: astar, neural, neural_paper")
    records = run_pairs(costmaps, planners, args.pairs, args.seed)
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
            print(f"wrote {args.out}/summary.json, results.md, examples.md and example figures")
    return 0


def _data_global(args: argparse.Namespace) -> int:
    from navlearn.planning.neural.dataset import generate_dataset, preset

    meta = generate_dataset(preset(args.preset), args.out, workers=args.workers)
    episodes = sum(meta["counts"].values())
    print(f"wrote {len(meta['shards'])} shards ({episodes} episodes, preset {args.preset}) to {args.out}")
    return 0


def _train_global(args: argparse.Namespace) -> int:
    from navlearn.planning.neural.model import ModelConfig
    from navlearn.train.global_planner import TrainConfig, train

    meta_path = Path(args.data) / "meta.json"
    if not meta_path.is_file():
        raise InputError(f"{args.data}: no meta.json; make the dataset with `navlearn data global`")
    size = int(json.loads(meta_path.read_text())["config"]["size"])
    config = TrainConfig(
        model=ModelConfig(variant=args.variant, size=size, width=args.width, bottleneck=args.bottleneck),
        epochs=args.epochs,
        batch_size=args.batch_size,
        episodes_per_batch=args.episodes_per_batch,
        lr=args.lr,
        cosine=args.cosine,
        dense_cells=args.dense_cells,
        rollout_episodes=args.rollout_episodes,
        max_steps_per_epoch=args.max_steps_per_epoch,
        init=str(args.init) if args.init else None,
        seed=args.seed,
    )
    best = train(config, args.data, args.out)
    print(
        f"best epoch {best['epoch']}: rollout success {best['rollout_success']:.3f}, "
        f"val accuracy {best['val_action_accuracy']:.3f}; model {Path(args.out) / 'best.pt'}, "
        f"Table I in {Path(args.out) / 'table_i.md'}"
    )
    return 0


def _neural_planner(args: argparse.Namespace, model: Path | None = None) -> Any:
    """The neural planner of `model` (default --model, else the shipped one); torch is imported
    only here."""
    from navlearn.planning.neural.planner import NeuralPlanner

    return NeuralPlanner.from_checkpoint(
        model or args.model, fallback=args.fallback, backtrack=args.backtrack, backend=args.backend, tries=args.tries
    )


def _export_onnx(args: argparse.Namespace) -> int:
    if args.kind == "local":
        from navlearn.control.learned.deploy import export_onnx as export_local
        from navlearn.control.learned.selector import shipped_model_path as shipped_local

        path = export_local(args.model or shipped_local("ppo"), args.out)
        print(f"wrote {path} (use it with --controller learned --model {path})")
        return 0
    from navlearn.planning.neural.deploy import export_onnx
    from navlearn.planning.neural.planner import shipped_model_path

    path = export_onnx(args.model or shipped_model_path(), args.out)
    print(f"wrote {path} (use it with --model {path})")
    return 0


def _generate(args: argparse.Namespace) -> int:
    from navlearn.maps import MapGenConfig, generate_map, write_map_server

    overrides: dict[str, float] = {"resolution": args.resolution}
    if args.size:
        overrides["width_m"], overrides["height_m"] = parse_pair(args.size, "--size")
    grid = generate_map(MapGenConfig.for_family(args.family, **overrides), seed=args.seed)
    path = write_map_server(grid, Path(args.out) / f"{args.family}_{args.seed}.yaml")
    print(f"wrote {path} and {path.with_suffix('.pgm')} ({grid.shape[1]}x{grid.shape[0]} cells at {grid.resolution} m)")
    return 0


def _show(args: argparse.Namespace) -> int:
    from navlearn.maps import resolve_map
    from navlearn.viz import save_plan_figure

    grid = resolve_map(args.map)
    costmap = _costmap(args, grid)
    out = save_plan_figure(
        args.out, costmap, title=f"{grid.name} ({grid.shape[1]}x{grid.shape[0]} cells, {grid.resolution} m)"
    )
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
