"""`navlearn` command line entry point: one module per command builds its options and runs it
(`cli/plan.py`, `cli/simulate.py`, ...). Errors in the input print one line on stderr and exit 2;
a planning query that finds no path exits 1."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from navlearn import __version__
from navlearn.cli import data, evaluate, experiments, export, maps, plan, simulate, train
from navlearn.cli.common import EXIT_BAD_INPUT, EXIT_NO_PATH, join_negative_pairs, parse_pair
from navlearn.cli.ros import add_parsers as add_ros_parsers
from navlearn.errors import NavlearnError

__all__ = ["EXIT_BAD_INPUT", "EXIT_NO_PATH", "build_parser", "main", "parse_pair"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="navlearn", description="Learning-based indoor robot navigation.")
    parser.add_argument("--version", action="version", version=f"navlearn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    experiments.add_demo_parser(sub)
    for module in (plan, simulate, data, train, evaluate):
        module.add_parser(sub)
    experiments.add_reproduce_parser(sub)
    export.add_parser(sub)
    maps.add_parser(sub)
    add_ros_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(join_negative_pairs(sys.argv[1:] if argv is None else argv))
    try:
        return int(args.handler(args))
    except NavlearnError as exc:
        print(f"navlearn: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"navlearn: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    raise SystemExit(main())
