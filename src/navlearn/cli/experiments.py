"""`navlearn demo` and `navlearn reproduce`: the pipelines of `navlearn.experiments`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from navlearn.cli.common import DEFAULT_OUT, add_executor_options, add_preset_options, executor_from_args, path_arg
from navlearn.paths import safe_name


def add_demo_parser(sub: Any) -> None:
    demo = sub.add_parser(
        "demo", help="A* and the neural planner, DWA and the learned DWA on built-in data; tables, report, GIF"
    )
    demo.add_argument(
        "--out", type=path_arg, default=DEFAULT_OUT / "demo", help="output folder (default navlearn_out/demo)"
    )

    demo.set_defaults(handler=run_demo)


def add_reproduce_parser(sub: Any) -> None:
    rep = sub.add_parser("reproduce", help="the paper's whole pipeline, resumable, and one report")
    add_preset_options(rep, "reproduce", "quick", "what each stage runs")
    rep.add_argument("--out", type=path_arg, help="output folder (default navlearn_out/reproduce_PRESET)")
    add_executor_options(rep, "the dataset's shards, the teacher's episodes, PPO's environments and the suites' runs")

    rep.set_defaults(handler=run_reproduce)


def run_demo(args: argparse.Namespace) -> int:
    """`navlearn demo`."""
    from navlearn.experiments.demo import run_demo as demo

    return demo(args.out)


def run_reproduce(args: argparse.Namespace) -> int:
    """`navlearn reproduce`."""
    from navlearn.experiments.reproduce import reproduce

    out = args.out or DEFAULT_OUT / f"reproduce_{safe_name(Path(args.preset).stem)}"
    with executor_from_args(args) as executor:
        html = reproduce(args.preset, out, config=args.config, executor=executor)
    print(f"report: {html} and {html.with_suffix('.md')}")
    return 0
