"""`navlearn data global`: the neural planner's A* expert dataset."""

from __future__ import annotations

import argparse
from typing import Any

from navlearn.cli.common import add_executor_options, add_preset_options, executor_from_args, path_arg


def add_parser(sub: Any) -> None:
    data = sub.add_parser("data", help="generate training data")
    data_sub = data.add_subparsers(dest="data_command", required=True, metavar="KIND")
    data_global = data_sub.add_parser("global", help="the A* expert dataset of the neural planner")
    add_preset_options(data_global, "dataset", "quick", "dataset size and maps")
    data_global.add_argument("--out", type=path_arg, required=True, help="dataset folder (resumes if it exists)")
    add_executor_options(data_global, "the shards")

    data_global.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from navlearn.planning.neural.dataset import generate_dataset, preset

    config = preset(args.preset, args.config)
    with executor_from_args(args) as executor:
        meta, written = generate_dataset(config, args.out, executor=executor)
    episodes = sum(meta["counts"].values())
    shards = len(meta["shards"])
    done = f"{shards} shards ({episodes} episodes, preset {args.preset}) in {args.out}"
    if written == shards:
        print(f"wrote {done}")
    elif written:
        print(f"wrote {written} missing or damaged shards; {done}")
    else:
        print(f"nothing to do: all {done} were complete")
    return 0
