"""The ROS commands: `navlearn ros navigate`, `navlearn ros sim` and `navlearn replay BAG|LOG`."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
import re
import sys
import textwrap
from pathlib import Path
from typing import Any

from navlearn.cli.common import add_live_options, live_view_from_args, non_negative_int, path_arg
from navlearn.errors import ConfigError, InputError
from navlearn.ros.config import MAX_SIM_SPEED, NodeConfig

ROS_APT = "ros-core python3-rospy python3-nav-msgs python3-sensor-msgs python3-geometry-msgs python3-visualization-msgs"


BOOLEANS = {"true": True, "false": False, "1": True, "0": False, "on": True, "off": False, "yes": True, "no": False}


def boolean(text: str) -> bool:
    """argparse type of the node's switches: true / false (also 1 / 0, on / off, yes / no)."""
    value = BOOLEANS.get(text.strip().lower())
    if value is None:
        raise argparse.ArgumentTypeError(f"must be true or false, got {text!r}")
    return value


def add_parsers(sub: Any) -> None:
    """Add `ros` and `replay` to the top-level subcommands."""
    ros = sub.add_parser("ros", help="the ROS 1 navigation node and the ROS sim")
    ros_sub = ros.add_subparsers(dest="ros_command", required=True, metavar="ACTION")
    nav = ros_sub.add_parser(
        "navigate",
        help="run the navigation node (options override the private parameters ~NAME)",
        description="Parameters: the options below, else the private ROS parameters of the same names "
        "(~rate, ~local_planner, ...), else the defaults. Remap topics the ROS way: scan:=/base_scan.",
    )
    docs = field_docs(NodeConfig)
    for field in dataclasses.fields(NodeConfig):
        default = field.default
        nav.add_argument(
            f"--{field.name.replace('_', '-')}",
            dest=field.name,
            type=boolean if isinstance(default, bool) else type(default),
            metavar="{true,false}" if isinstance(default, bool) else None,
            default=None,
            help=f"{docs.get(field.name, '')} (default {_shown(default)})",
        )
    nav.add_argument("remap", nargs="*", metavar="NAME:=VALUE", help="ROS remappings")
    nav.set_defaults(handler=run_ros)

    sim = ros_sub.add_parser("sim", help="the navlearn simulator as ROS topics (map, odom, scan, tf, /clock; cmd_vel)")
    sim.add_argument("--scenario", default="static", help="a built-in scenario or a scenario YAML (default static)")
    sim.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall-clock second (default 1)")
    sim.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        help="seed of the episode's noise: the lidar's and the realism profile's draws (default 0)",
    )
    sim.add_argument("--send-goal", action="store_true", help="publish the scenario's goal (latched)")
    add_live_options(sim, speed=False)
    sim.add_argument("remap", nargs="*", metavar="NAME:=VALUE", help="ROS remappings")
    sim.set_defaults(handler=run_ros)

    replay = sub.add_parser("replay", help="run a local planner over a recorded bag and compare its commands")
    replay.add_argument(
        "bag",
        type=path_arg,
        help="a ROS 2 bag folder (MCAP) from `navlearn simulate --bag`, or a CARMEN log file (.log, .gz)",
    )
    replay.add_argument(
        "--lookahead", type=float, help="CARMEN log: the goal this far ahead along the trajectory [m] (3)"
    )
    replay.add_argument(
        "--local-planner",
        help="a local planner name or a model file (default: a bag's recorded planner, else dwa)",
    )
    replay.add_argument("--local-model", default="", help="model of the learned local planner")
    replay.add_argument("--robot", help="robot profile name or YAML (default: the bag's, else turtlebot3_burger)")
    replay.add_argument("--dwa-config", type=path_arg, help="YAML file of DWAConfig fields")
    replay.add_argument("--json", action="store_true", help="print one JSON object")
    replay.set_defaults(handler=run_replay)


def _remaps(args: argparse.Namespace) -> list[str]:
    bad = [r for r in args.remap if r.count(":=") != 1 or r.startswith(":=") or r.endswith(":=")]
    if bad:
        raise InputError(f"unexpected argument(s) {bad}: ROS remappings look like NAME:=VALUE")
    return ["navlearn", *args.remap]


def _require_rospy() -> None:
    try:
        import rospy  # noqa: F401
    except ImportError:
        raise ConfigError(
            "ROS 1's rospy is not importable: install it (Debian: apt-get install "
            f"{ROS_APT}) and use a virtual environment made with `/usr/bin/python3 -m venv --system-site-packages`"
        ) from None


def run_ros(args: argparse.Namespace) -> int:
    """`navlearn ros navigate|sim`: run until shutdown (Ctrl-C)."""
    remaps = _remaps(args)  # the arguments' own errors first, before rospy waits for a master
    if args.ros_command == "sim":
        return _run_sim(args, remaps)
    _require_rospy()
    from navlearn.ros import node

    overrides = {f: getattr(args, f) for f in NodeConfig.field_names() if getattr(args, f) is not None}
    node.run(overrides, remaps)
    return 0


def _run_sim(args: argparse.Namespace, remaps: list[str]) -> int:
    """`navlearn ros sim`: its speed, scenario and the robot's placement checked before rospy
    waits for a master, then run until shutdown."""
    if not 0.0 < args.speed <= MAX_SIM_SPEED:
        raise InputError(
            f"--speed must be in (0, {MAX_SIM_SPEED:g}] (simulated seconds per wall-clock second), got {args.speed}"
        )
    from navlearn.sim.episode import SimulatedRobot
    from navlearn.sim.scenarios import load_scenario

    scenario = load_scenario(args.scenario)
    SimulatedRobot(scenario, args.seed)  # refuses a start or goal in a wall
    _require_rospy()
    from navlearn.ros import sim_node

    live = live_view_from_args(args, own_clock=False)
    try:
        sim_node.run(scenario, args.speed, args.seed, args.send_goal, remaps, live)
    finally:
        if live:
            live.close()
    return 0


def run_replay(args: argparse.Namespace) -> int:
    """`navlearn replay BAG`: print how the planner's commands compare with the recorded ones."""
    from navlearn.ros.replay import replay_bag

    dwa_config = None
    if args.dwa_config:
        from navlearn.config import load_yaml
        from navlearn.control.dwa import DWAConfig

        dwa_config = load_yaml(DWAConfig, args.dwa_config)
    bag = Path(args.bag)
    if not bag.exists():
        raise InputError(f"{bag}: no such bag folder or log file")
    if bag.suffix in (".mcap", ".db3") and bag.is_file():
        raise InputError(f"{bag} is a file of a ROS 2 bag: replay its folder, {bag.parent}")
    if bag.is_file():
        return _replay_carmen(args, dwa_config)
    if args.lookahead is not None:  # it would be ignored: a bag holds its plans
        raise InputError("--lookahead is for CARMEN logs; a bag is replayed along the plans it recorded")
    result = replay_bag(args.bag, args.local_planner, args.robot, dwa_config, args.local_model)
    if args.robot and result.recorded_robot and args.robot != result.recorded_robot:
        print(
            f"navlearn: warning: the bag was recorded with {result.recorded_robot}, replayed with {args.robot}: "
            "other limits give other commands",
            file=sys.stderr,
        )
    summary = result.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{args.bag}: {summary['commands']} commands replayed with {result.local_planner}: "
            f"{100 * summary['match_rate']:.1f}% the recorded command (within {result.tolerance[0]:g} m/s and "
            f"{result.tolerance[1]:g} rad/s), RMSE v {summary['rmse_v']:.4f} m/s, "
            f"w {summary['rmse_w']:.4f} rad/s, max |dv| {summary['max_dv']:.4f}, max |dw| {summary['max_dw']:.4f}"
        )
    return 0


def _replay_carmen(args: argparse.Namespace, dwa_config: Any) -> int:
    """`navlearn replay LOG`: the local planner on every scan of a CARMEN log."""
    from navlearn.ros.replay import replay_carmen

    planner, lookahead = args.local_planner or "dwa", 3.0 if args.lookahead is None else args.lookahead
    result = replay_carmen(args.bag, planner, args.robot, dwa_config, args.local_model, lookahead)
    s: dict[str, Any] = result.summary()
    if not s["commands"]:  # else every check below would pass on nothing
        raise InputError(
            f"{args.bag}: none of its {s['scans']} scans could be run: the logged path never goes "
            f"{lookahead} m (--lookahead) beyond a scan's pose"
        )
    if args.json:
        print(json.dumps(s))
    else:
        cycle = s["cycle_ms"]
        print(
            f"{args.bag}: {s['commands']} of {s['scans']} scans run with {planner}: "
            f"commands {'finite' if s['finite'] else 'NOT FINITE'}, "
            f"{'within' if s['within_profile'] else 'OUTSIDE'} the profile, v {_span(s['v_range'])} m/s, "
            f"w {_span(s['w_range'])} rad/s; cycle {cycle['mean']:.3f} ms mean, {cycle['p95']:.3f} p95, "
            f"{cycle['max']:.3f} max "
            f"(first {s['first_cycle_ms']:.0f} ms); skipped: {_skipped(s['skipped'])}; "
            f"invalid ranges {s['invalid_ranges']}; velocities {VELOCITY_SOURCES[s['velocities']]}"
            + (
                f"; turned as the log's robot did next on {100 * s['turn_agreement']:.1f}% of the "
                f"{s['turn_scans']} scans it turned after"
                if s["turn_agreement"] is not None
                else ""
            )
            + (
                f"; the log's robot drove faster than the {s['robot']} profile allows on "
                f"{s['faster_than_profile']} of {s['commands']} scans (up to {s['logged_v_max']:.2f} m/s): "
                "--robot names the robot's own"
                if s["faster_than_profile"]
                else ""
            )
        )
    return 0 if s["finite"] and s["within_profile"] else 1  # a failed check, as a failed episode


VELOCITY_SOURCES = {
    "odom": "from its ODOM lines",
    "poses": "from the odometry poses (its ODOM velocities are all zero: not recorded)",
}


SKIPPED = {
    "beam_count": "scans of another beam count",
    "stamp_order": "scans out of time order",
    "odom_order": "odometry out of time order",
    "truncated_end": "line cut short at the end",
}
"""What a log's skip counts (`CarmenLog.skipped`) count."""


def _skipped(counts: dict[str, int]) -> str:
    """'4 scans out of time order, 4819 odometry out of time order', or 'nothing'."""
    return ", ".join(f"{n} {SKIPPED.get(k, k)}" for k, n in counts.items() if n) or "nothing"


def field_docs(cls: type) -> dict[str, str]:
    """The first sentence of each field's docstring (the string under it) in a dataclass's source."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs = {}
    for field, doc in zip(body, body[1:], strict=False):
        named = isinstance(field, ast.AnnAssign) and isinstance(field.target, ast.Name)
        text = doc.value.value if isinstance(doc, ast.Expr) and isinstance(doc.value, ast.Constant) else None
        if named and isinstance(text, str):
            docs[field.target.id] = re.split(r"\. (?=[A-Z])", " ".join(text.split()))[0].rstrip(".")
    return docs


def _shown(default: object) -> str:
    """A default as the command line writes it: true/false, text quoted."""
    return str(default).lower() if isinstance(default, bool) else repr(default)


def _span(values: Any) -> str:
    return f"{values[0]:.3f} to {values[1]:.3f}" if values else "-"
