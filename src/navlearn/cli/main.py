"""`navlearn` command line entry point: one module per command builds its options and runs it
(`cli/plan.py`, `cli/simulate.py`, ...). Errors in the input print one line on stderr and exit 2;
a planning query that finds no path exits 1; Ctrl-C prints one line and exits 130."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from navlearn import __version__
from navlearn.cli import data, evaluate, experiments, export, maps, parts, plan, simulate, train
from navlearn.cli.common import EXIT_BAD_INPUT, EXIT_NO_PATH, join_negative_pairs, parse_pair
from navlearn.cli.entry import EXIT_INTERRUPTED, EXIT_TERMINATED, TERMINATED
from navlearn.cli.ros import add_parsers as add_ros_parsers
from navlearn.errors import NavlearnError, interrupted

__all__ = ["EXIT_BAD_INPUT", "EXIT_INTERRUPTED", "EXIT_NO_PATH", "build_parser", "main", "parse_pair"]


class OneLineErrors(argparse.ArgumentParser):
    """An ArgumentParser (and, through `add_subparsers`, its subcommands') whose usage errors are
    one line naming the command and where its options are listed, as navlearn's other errors."""

    def error(self, message: str) -> NoReturn:
        if message.startswith("argument KIND: invalid choice"):  # `train --preset tiny bc`: an option first
            message += f"; options go after the kind: {self.prog} KIND [OPTIONS]"
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineErrors(prog="navlearn", description="Learning-based indoor robot navigation.")
    parser.add_argument("--version", action="version", version=f"navlearn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    experiments.add_demo_parser(sub)
    for module in (plan, simulate, data, train, evaluate):
        module.add_parser(sub)
    experiments.add_reproduce_parser(sub)
    export.add_parser(sub)
    maps.add_parser(sub)
    add_ros_parsers(sub)
    parts.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    words = join_negative_pairs(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(words)
    args.command_line = "navlearn " + " ".join(shlex.quote(w) for w in words)  # what the outputs say ran
    try:
        return int(args.handler(args))
    except NavlearnError as exc:
        return _error(str(exc))
    except BrokenPipeError:  # the reader of stdout left (`| head`): as other Unix tools, no word
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # Python's own flush at exit
        return EXIT_BROKEN_PIPE
    except OSError as exc:
        if isinstance(exc, FileExistsError) and exc.filename and Path(exc.filename).is_file():
            return _error(f"{exc.filename} is a file where a folder is to be made")
        return _error(f"{exc.strerror or exc}: {exc.filename or ''}".rstrip(": "))
    except MemoryError:
        return _error("out of memory (smaller inputs may help: a map, NAVLEARN_MAX_MAP_CELLS, --runs)")
    except KeyboardInterrupt:  # what was written so far stays (atomic files, resumable runs)
        return _interrupted(args)
    except Exception as exc:  # a Ctrl-C another library wrapped: numba's SystemErrors around a kernel, torch's
        if interrupted(exc):  # exporter's error for an import the Ctrl-C cut short
            return _interrupted(args)
        raise


EXIT_BROKEN_PIPE = 141
"""Exit status when stdout's reader left (128 + SIGPIPE, as a shell reports a tool killed by it)."""


def _error(message: str) -> int:
    """Exit status 2, after the open progress bars end and one line "navlearn: error: MESSAGE"."""
    _close_progress_bars()
    print(f"navlearn: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _interrupted(args: argparse.Namespace) -> int:
    """Exit status 130 (143 after SIGTERM), after one line naming the command and its action
    (`evaluate local`)."""
    _close_progress_bars()
    command = " ".join(filter(None, [args.command, getattr(args, f"{args.command}_command", "")]))
    terminated = TERMINATED.is_set()
    TERMINATED.clear()  # a later Ctrl-C in this process (a caller of `main`) is its own
    print(f"navlearn: {'terminated' if terminated else 'interrupted'} ({command})", file=sys.stderr)
    return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED


def _close_progress_bars() -> None:
    """End the open tqdm bars' lines now, so that the last line on stderr is navlearn's."""
    if "tqdm" in sys.modules:
        from tqdm import tqdm

        for bar in list(getattr(tqdm, "_instances", ())):
            bar.close()


if __name__ == "__main__":
    raise SystemExit(main())
