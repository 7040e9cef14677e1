"""`navlearn list` and `navlearn check`: the registered parts (planners, critics, suites) with
where each comes from, and whether a planner keeps the interface the navigation loop calls it
through (`evaluation.contracts`)."""

from __future__ import annotations

import argparse
from typing import Any

from navlearn.cli.common import add_robot_option, parse_names, path_arg
from navlearn.errors import InputError


def add_parsers(sub: Any) -> None:
    listing = sub.add_parser("list", help="the registered planners, critics and suites, with where each comes from")
    listing.set_defaults(handler=run_list)
    check = sub.add_parser(
        "check",
        help="check that planners keep the interface navlearn calls them through (yours, registered or by entry point)",
    )
    check.add_argument(
        "--global-planner",
        action="append",
        default=[],
        metavar="NAMES",
        help="global planners (a comma list, or repeated)",
    )
    check.add_argument("--global-model", type=path_arg, help="model file of the global planner (the neural planners)")
    check.add_argument(
        "--controller", action="append", default=[], metavar="NAMES", help="local planners (a comma list, or repeated)"
    )
    check.add_argument("--model", type=path_arg, help="model file of the local planner (learned)")
    add_robot_option(check, "the local planners are checked with", "turtlebot3_burger")
    check.set_defaults(handler=run_check)


def run_list(args: argparse.Namespace) -> int:
    from navlearn.registry import REGISTRIES

    for registry in REGISTRIES:
        print(f"{registry.kind}s (entry-point group {registry.group}):")
        for name in registry.names():
            entry = registry.entry(name)
            target = entry.target if isinstance(entry.target, str) else repr(entry.target)
            print(f"  {name:<22} {entry.description or '(no description)'} [{target}]")
    return 0


def run_check(args: argparse.Namespace) -> int:
    from navlearn.evaluation.contracts import check_global_planner, check_local_planner
    from navlearn.registry import make_global_planner

    if not args.global_planner and not args.controller:
        raise InputError("name a planner to check: --global-planner NAME or --controller NAME (see navlearn list)")
    args.global_planner = [n for text in args.global_planner for n in parse_names(text, "--global-planner")]
    args.controller = [n for text in args.controller for n in parse_names(text, "--controller")]
    for option, value, partner, names in (
        ("--model", args.model, "--controller", args.controller),
        ("--global-model", args.global_model, "--global-planner", args.global_planner),
    ):
        if value and not names:  # it would be ignored
            raise InputError(f"{option} goes with {partner}")
    for name in args.global_planner:
        check_global_planner(make_global_planner(name, args.global_model))
        print(f"global planner {name!r}: keeps the interface (plans, failed queries that say why)")
    for name in args.controller:
        check_local_planner(name, args.robot or "turtlebot3_burger", args.model)
        print(f"local planner {name!r}: keeps the interface (commands, goal check, a closed-loop episode)")
    return 0
