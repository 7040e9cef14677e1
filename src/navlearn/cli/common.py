"""What the command modules share: exit codes, the output root, option parsing and the option
groups several commands take (defaults from the config dataclasses)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from navlearn.config import MAX_SEED
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.errors import ConfigError, InputError
from navlearn.maps import CostmapConfig
from navlearn.planning.neural import DEFAULT_BACKTRACK, DEFAULT_MAX_SIZE, DEFAULT_TRIES, MAX_WINDOW
from navlearn.presets import preset_names
from navlearn.registry import GLOBAL_PLANNERS, make_global_planner

EXIT_NO_PATH = 1
EXIT_BAD_INPUT = 2
DEFAULT_OUT = Path("navlearn_out")


def _integer(text: str) -> int:
    """`text` as an integer; an ArgumentTypeError saying so (argparse's own message would name
    the type function: "invalid positive_int value")."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def non_negative_int(text: str) -> int:
    """argparse type of seeds: an integer in 0..MAX_SEED (numpy's, SB3's and gymnasium's seeding
    refuse others)."""
    value = _integer(text)
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be in 0..{MAX_SEED} (2^32 - 1), got {value}")
    return value


def positive_int(text: str) -> int:
    """argparse type of counts: an integer >= 1."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def at_most(high: int) -> Callable[[str], int]:
    """argparse type of counts from 1 to `high`."""

    def count(text: str) -> int:
        value = positive_int(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be <= {high}, got {value}")
        return value

    return count


def path_arg(text: str) -> Path:
    """argparse type of a file or folder option: a non-empty path (Path("") is the current
    folder, so `--out ""` wrote a run there and `--model ""` read ./best.pt)."""
    return Path(name_or_path(text))


def name_or_path(text: str) -> str:
    """argparse type of an option naming a built-in or a file: non-empty (an empty one was taken
    as the option left out)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a file or folder, got an empty path ('.' is the current folder)")
    return text


def file_of(suffix: str) -> Callable[[str], Path]:
    """argparse type of an output file that must end in `suffix` (".png", ".onnx"): a figure
    written over a model file, or a model that the loaders would not know by its name, is refused."""

    def path(text: str) -> Path:
        if not text.endswith(suffix):  # the loaders know a model by its suffix, case and all
            raise argparse.ArgumentTypeError(f"must name a {suffix} file, got {text!r}")
        return path_arg(text)

    return path


def window_side(text: str) -> int:
    """argparse type of --max-window: an integer 1..MAX_WINDOW [coarse cells]."""
    value = _integer(text)
    if not 1 <= value <= MAX_WINDOW:
        raise argparse.ArgumentTypeError(f"must be 1..{MAX_WINDOW} coarse cells, got {value}")
    return value


def parse_names(text: str, option: str) -> list[str]:
    """'astar, neural' -> ['astar', 'neural']; raises InputError naming the option when the list
    is empty, has an empty item ('bc,,ppo': a name left out?) or names one twice."""
    names = [n.strip() for n in text.split(",")]
    if not any(names):
        raise InputError(f"{option} needs at least one name, got {text!r}")
    if "" in names:
        raise InputError(f"{option} has an empty item in {text!r} (item {names.index('') + 1}): a name left out?")
    if twice := sorted({n for n in names if names.count(n) > 1}):
        raise InputError(f"{option} names {', '.join(twice)} more than once")
    return names


def parse_pair(text: str, name: str, kind: type = float) -> tuple[float, float]:
    """'1.5,-2' -> (1.5, -2.0); raises InputError naming the option."""
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        a, b = (kind(p) for p in parts)
    except ValueError:
        raise InputError(f"{name} must be two {'integers' if kind is int else 'numbers'} 'A,B', got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(f"{name} must be finite, got {text!r}")
    if kind is int and not all(-(2**62) <= v <= 2**62 for v in (a, b)):
        raise InputError(f"{name} is beyond any map: cells must lie within +-2^62, got {text!r}")
    return (a, b)


def add_costmap_options(p: argparse.ArgumentParser) -> None:
    """--robot-radius (default: the TurtleBot3 Burger's), --inflation-radius, --cost-scaling
    (defaults: `CostmapConfig`)."""
    robot, costmap = TURTLEBOT3_BURGER, CostmapConfig()
    p.add_argument(
        "--robot-radius",
        type=float,
        default=robot.radius,
        help=f"robot radius [m] (default {robot.radius}, TurtleBot3 Burger)",
    )
    p.add_argument(
        "--inflation-radius",
        type=float,
        default=costmap.inflation_radius,
        help=f"Nav2 inflation radius [m] (default {costmap.inflation_radius})",
    )
    p.add_argument(
        "--cost-scaling",
        type=float,
        default=costmap.cost_scaling,
        help=f"Nav2 cost_scaling_factor [1/m] (default {costmap.cost_scaling})",
    )


NEURAL_OPTION_DEFAULTS = {
    "fallback": False,
    "backtrack": DEFAULT_BACKTRACK,
    "tries": DEFAULT_TRIES,
    "search": None,
    "refine": None,
    "bidirectional": None,
    "max_window": DEFAULT_MAX_SIZE,
    "backend": "auto",
}
"""`add_neural_options`' settings of the planner itself (not --model), with their defaults (the parser's)."""


def add_neural_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model", type=path_arg, help="neural planner checkpoint (default: the model shipped in the package)"
    )
    p.add_argument("--fallback", action="store_true", help="neural planner: fall back to A* when the rollout fails")
    p.add_argument(
        "--backtrack",
        type=int,
        default=NEURAL_OPTION_DEFAULTS["backtrack"],
        help="neural planner: steps a rollout may take back out of dead ends (default %(default)s)",
    )
    p.add_argument(
        "--tries",
        type=int,
        default=NEURAL_OPTION_DEFAULTS["tries"],
        help="neural planner: symmetries of the window tried in turn, 1..8 (default %(default)s; 1 + --backtrack 0: "
        "the paper)",
    )
    p.add_argument(
        "--search",
        choices=["on", "off"],
        help="neural planner: a failed rollout followed by the search guided by the network's move probabilities "
        "(default on, off for the paper's rollout)",
    )
    p.add_argument(
        "--refine",
        choices=["on", "off"],
        help="neural planner: a long path from a coarse window planned again on finer cells, the cheaper by "
        "A*'s own cost kept (default off: it harms the closed loop, BENCHMARKS.md)",
    )
    p.add_argument(
        "--bidirectional",
        choices=["on", "off"],
        help="neural planner: also planned from the goal to the start, the path cheaper by A*'s own cost kept "
        "(default off: twice the time)",
    )
    p.add_argument(
        "--max-window",
        type=window_side,
        metavar="CELLS",
        default=NEURAL_OPTION_DEFAULTS["max_window"],
        help="neural planner: largest window side [coarse cells; a window spans side x k fine cells]: the sides S, "
        "2S, 3S, 4S, 6S, 8S, 12S, 16S up to this value, at most 1024, are tried where no smaller one keeps start and "
        "goal connected or a rollout on it failed (S = 64 for the shipped model, which a smaller value leaves "
        "the only side; default %(default)s)",
    )
    p.add_argument(
        "--backend",
        choices=["auto", "torch", "onnx"],
        default=NEURAL_OPTION_DEFAULTS["backend"],
        help="neural planner inference: auto = onnxruntime for the shipped model when installed (default auto)",
    )


def add_global_planner_options(p: argparse.ArgumentParser, many: bool) -> None:
    p.add_argument(
        "--global-planner",
        default="astar",
        help=f"global planner{'s, comma-separated' if many else ''}: {', '.join(GLOBAL_PLANNERS.names())} "
        "or a model file (default astar)",
    )
    p.add_argument(
        "--global-model", type=path_arg, help="model file of the neural global planner (default: the shipped)"
    )
    p.add_argument(
        "--max-window",
        type=window_side,
        metavar="CELLS",
        help="largest window side of every neural global planner [coarse cells; 1..1024], the bound `navlearn plan` "
        f"sets with the same option (default {DEFAULT_MAX_SIZE}; a smaller one bounds a re-plan's time and memory)",
    )


def max_windows(planners: dict[str, Any], max_window: int | None) -> dict[str, int]:
    """`--max-window` of the closed loop: `max_window` for each of `planners` (name -> planner)
    that plans on windows (the neural planners), {} when it is unset or the default (so that the
    runs keep their ids); InputError when it is set and none of them has windows."""
    windowed = [name for name, planner in planners.items() if hasattr(planner, "set_max_size")]
    if max_window is not None and not windowed:
        raise InputError(f"--max-window sets the neural global planners' windows; none among {', '.join(planners)}")
    if max_window is None or max_window == DEFAULT_MAX_SIZE:
        return {}
    return dict.fromkeys(windowed, max_window)


COSTMAP_OPTIONS = {
    "robot_radius": "--robot-radius",
    "inflation_radius": "--inflation-radius",
    "cost_scaling_factor": "--cost-scaling",
}
"""The costmap options for the `Costmap.from_grid` settings they give."""


def costmap_from_args(args: argparse.Namespace, grid):
    """The costmap of `grid` under the costmap options; a bad value's error names its option."""
    from navlearn.maps import Costmap

    try:
        return Costmap.from_grid(
            grid,
            robot_radius=args.robot_radius,
            inflation_radius=args.inflation_radius,
            cost_scaling_factor=args.cost_scaling,
        )
    except ConfigError as exc:
        message = str(exc)
        for field, option in COSTMAP_OPTIONS.items():
            message = message.replace(f"Costmap.{field}", option)
        raise ConfigError(message) from None


def neural_planner_from_args(args: argparse.Namespace, model: Path | None = None) -> Any:
    """The neural planner of `model` (default --model, else the shipped one); torch is imported
    only here."""
    from navlearn.planning.neural.planner import NeuralPlanner

    return NeuralPlanner.from_checkpoint(
        model or args.model,
        fallback=args.fallback,
        backtrack=args.backtrack,
        backend=args.backend,
        tries=args.tries,
        search=None if args.search is None else args.search == "on",
        refine=args.refine == "on",
        bidirectional=args.bidirectional == "on",
        max_size=args.max_window,
    )


TUNABLE = ("neural", "neural_paper")
"""The planner names the neural options set (the other neural names fix their own rollout)."""


def refuse_unused_neural_options(names: Sequence[str], args: argparse.Namespace) -> None:
    """InputError when a neural option is set but no planner of `TUNABLE` is among `names`, or
    --model but only A*."""
    changed = [
        f"--{k.replace('_', '-')}" for k, default in NEURAL_OPTION_DEFAULTS.items() if getattr(args, k) != default
    ]
    if changed and not set(TUNABLE) & set(names):
        verb = "sets" if len(changed) == 1 else "set"
        raise InputError(
            f"{', '.join(changed)} {verb} the planners {' and '.join(TUNABLE)} only (the other neural names fix their "
            f"own rollout; A* has none), not {', '.join(names)}"
        )
    if args.model is not None and all(n == "astar" for n in names):
        raise InputError(f"--model goes with a neural planner in --planner (astar takes none), not {','.join(names)}")


def global_planners_from_args(
    names: Sequence[str], args: argparse.Namespace, paper_model: Path | None = None
) -> dict[str, Any]:
    """The planners of `plan` and `evaluate global` by registered name (or model file), in order:
    `neural` from --model and the neural options, `neural_paper` from `paper_model` (default
    --model) and the neural options, the other names (`neural_fallback`, `neural_paper_rollout`,
    ...) from the registry with --model. Raises InputError when a neural option is set but no
    planner of `TUNABLE` is named: it would be ignored."""
    refuse_unused_neural_options(names, args)
    planners = {}
    for name in names:
        if name == "neural":
            planners[name] = neural_planner_from_args(args)
        elif name == "neural_paper":
            model = paper_model or args.model
            if model is None:
                raise InputError(
                    "the planner neural_paper needs a paper-variant model (a best.pt of `navlearn train global "
                    "--variant paper`): --paper-model PATH for evaluate global, --model PATH for plan"
                )
            planners[name] = neural_planner_from_args(args, model)
            from navlearn.planning.neural.model import PaperNet

            if not isinstance(planners[name].model, PaperNet):
                raise InputError(f"the planner neural_paper needs a paper-variant model; {model} is a fast one")
        else:  # --model is the neural planners' (A* beside them in the list takes none)
            planners[name] = make_global_planner(name, None if name == "astar" else args.model)
    return planners


def add_episode_config_options(p: argparse.ArgumentParser) -> None:
    """--config FILE (an `EpisodeConfig` YAML: sections navigation, dwa) and --dwa-config FILE."""
    p.add_argument(
        "--config",
        type=path_arg,
        help="YAML of the episode settings: sections `navigation` (NavigatorConfig: replan_period, costmap, ...) "
        "and `dwa` (DWAConfig); unset fields keep their defaults",
    )
    p.add_argument(
        "--dwa-config",
        type=name_or_path,
        help="the DWA, over --config's `dwa` section: an observation variant, paper (the default critic table) or "
        "motion (plus the dynamic critic and the motion features the crowd models read), or a YAML of DWAConfig "
        "fields (those it sets replace the section's)",
    )
    p.add_argument(
        "--movers",
        choices=("off", "lidar", "oracle"),
        help="moving obstacles the local planner is told of: none, the lidar tracker's, or the simulator's truth "
        "(NavigatorConfig.movers; default: the config's, off)",
    )


def episode_config_from_args(args: argparse.Namespace) -> Any:
    """The `EpisodeConfig` of --config, --movers and --dwa-config."""
    from dataclasses import replace

    from navlearn.config import load_yaml
    from navlearn.control.dwa import DWAConfig
    from navlearn.control.dwa.planner import OBSERVATION_VARIANTS
    from navlearn.sim.episode import EpisodeConfig

    config = load_yaml(EpisodeConfig, args.config) if args.config else EpisodeConfig()
    if args.movers:
        config = replace(config, navigation=replace(config.navigation, movers=args.movers))
    if not args.dwa_config:
        return config
    if args.dwa_config in OBSERVATION_VARIANTS:
        return replace(config, dwa=replace(config.dwa, critics=OBSERVATION_VARIANTS[args.dwa_config]))
    if not Path(args.dwa_config).exists():
        variants = ", ".join(OBSERVATION_VARIANTS)
        raise InputError(f"--dwa-config {args.dwa_config}: neither an observation variant ({variants}) nor a file")
    return replace(config, dwa=load_yaml(DWAConfig, args.dwa_config, config.dwa))


def warn_if_blind(planners: dict[str, Any], movers: str) -> None:
    """A warning on stderr for each local planner whose critics read moving obstacles
    (dwa_dynamic, the crowd models) while the loop tells it of none (`movers` "off")."""
    from navlearn.control.dwa.planner import DWA_CRITICS, MOTION_CRITICS

    motion = set(MOTION_CRITICS) - set(DWA_CRITICS)  # the critics that read the movers
    critics = {n: set(getattr(getattr(p, "config", None), "critics", ())) for n, p in planners.items()}
    blind = [n for n, read in critics.items() if read & motion]
    if movers == "off" and blind:
        reads, sees = ("reads", "it sees") if len(blind) == 1 else ("read", "they see")
        print(
            f"navlearn: warning: {', '.join(blind)} {reads} moving obstacles, but --movers is off: {sees} none "
            "(--movers lidar: the lidar tracker's; oracle: the simulator's truth)",
            file=sys.stderr,
        )


def add_realism_option(p: argparse.ArgumentParser) -> None:
    """--realism NAME|FILE (default ideal)."""
    p.add_argument(
        "--realism",
        default="ideal",
        help="realism profile: ideal (the perfect world, default), realistic (latency, motor lag, wheel errors, "
        "localised odometry, the robot's real lidar) or a profile YAML (RealismConfig fields)",
    )


def add_robot_option(
    p: argparse.ArgumentParser,
    what: str = "driven instead of each scenario's",
    default: str = "the scenario's, the TurtleBot3 Burger or BARN's Jackal",
) -> None:
    """--robot NAME: a robot profile `what` (by default: driven instead of the scenarios' own)."""
    from navlearn.control.kinematics import PROFILES

    p.add_argument(
        "--robot",
        metavar="NAME|FILE.yaml",
        help=f"robot profile {what}: {', '.join(sorted(PROFILES))} (e.g. jackal_fast: the Jackal at its real "
        f"2 m/s) or a YAML file of RobotProfile fields (default: {default})",
    )


def realism_from_args(args: argparse.Namespace) -> Any:
    """The `RealismConfig` of --realism."""
    from navlearn.sim.realism import realism_profile

    return realism_profile(args.realism)


PAIR_OPTIONS = ("--start", "--goal", "--size")


def add_preset_options(p: argparse.ArgumentParser, kind: str, default: str, what: str) -> None:
    """--preset NAME|FILE (the shipped presets of `kind`, `navlearn/data/presets/`) and --config FILE."""
    names = ", ".join(preset_names(kind))
    p.add_argument(
        "--preset", default=default, help=f"{what}: {names} or a YAML file of its fields (default {default})"
    )
    p.add_argument(
        "--config", type=path_arg, help="YAML file of config fields laid over the preset (nested mappings merged)"
    )


def join_negative_pairs(argv: Sequence[str]) -> list[str]:
    """Let '--start -2,-0.5' through argparse, which takes '-2,-0.5' for an option."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1] in PAIR_OPTIONS and arg[:1] == "-" and arg[1:2].isdigit() | (arg[1:2] == "."):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def add_live_options(p: argparse.ArgumentParser, speed: bool = True) -> None:
    """--live, --live-port and (with `speed`) --speed: the Foxglove live view (`navlearn.ros.live`)."""
    p.add_argument(
        "--live",
        action="store_true",
        help="stream the run to Foxglove over a WebSocket on localhost (needs navlearn[live]); "
        "the run starts once a client subscribes",
    )
    p.add_argument("--live-port", type=int, default=8765, help="port of the live view (default 8765; 0: any free)")
    if speed:
        p.add_argument(
            "--speed",
            type=float,
            help="with --live: simulated seconds per wall-clock second (default: as fast as the simulation runs)",
        )


def live_view_from_args(args: argparse.Namespace, own_clock: bool = True) -> Any:
    """The live view of --live, or None. With `own_clock` (simulate, evaluate: the command runs the
    simulation) --speed paces it and this waits until a Foxglove client subscribes; without (the
    ROS sim, which keeps its own --speed) neither."""
    speed = getattr(args, "speed", None) if own_clock else None
    if not args.live:
        if speed is not None:
            raise InputError("--speed paces the live view: give --live too")
        return None
    from navlearn.ros.live import LAYOUT, LiveView

    live = LiveView(args.live_port, speed)
    print(
        f"live view on {live.url}: in Foxglove, Open connection > Foxglove WebSocket; layout {LAYOUT}", file=sys.stderr
    )
    if own_clock:
        print("live view: waiting for a client to subscribe (Ctrl-C to stop)", file=sys.stderr)
        live.wait_for_client()
    return live


def add_executor_options(p: argparse.ArgumentParser, what: str, local: str = "local processes") -> None:
    """--executor, --ray-address and --workers: where the tasks of `what` run (`navlearn.parallel`);
    `local` says where they run under --executor local."""
    p.add_argument(
        "--executor",
        choices=["local", "ray"],
        default="local",
        help=f"where {what} run: {local} (default) or a Ray cluster (needs navlearn[ray])",
    )
    p.add_argument(
        "--ray-address",
        help="with --executor ray: HOST:PORT of a running Ray cluster's head (default: start a local one)",
    )
    p.add_argument(
        "--workers",
        type=int,
        help="local processes (default 1); Ray: the CPUs of the local cluster it starts, or, on a joined "
        "cluster, half the tasks kept submitted (default: the cluster's CPUs)",
    )


def check_executor_args(args: argparse.Namespace) -> None:
    """`parallel.check_executor_options` of --executor, --workers and --ray-address: before a
    command takes its output folder (a refused address left the folder marked as its run)."""
    from navlearn.parallel import check_executor_options

    check_executor_options(args.executor, args.workers, args.ray_address)


def executor_from_args(args: argparse.Namespace) -> Any:
    """The `navlearn.parallel.Executor` of --executor, --ray-address and --workers (a context
    manager: a local Ray cluster it started stops on exit)."""
    from navlearn.parallel import make_executor

    return make_executor(args.executor, args.workers, args.ray_address)
