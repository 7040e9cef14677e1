"""`navlearn export onnx`: a learned model as one ONNX file."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

from navlearn.cli.common import file_of, path_arg


def add_parser(sub: Any) -> None:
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
        type=path_arg,
        help="global: a fast-variant best.pt; local: a learned-DWA model file (default: the shipped model; local: PPO)",
    )
    onnx.add_argument("--out", type=file_of(".onnx"), required=True, help="output .onnx file")

    onnx.set_defaults(handler=run)


def _announce(args: argparse.Namespace) -> Callable[[], None]:
    """Say on stderr that the export, silent for about 10 s, has begun."""
    what = args.model or f"the shipped {args.kind} model"
    return lambda: print(f"exporting {what} to ONNX (about 10 s)", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    if args.kind == "local":
        from navlearn.control.learned.deploy import export_onnx as export_local
        from navlearn.control.learned.selector import shipped_model_path as shipped_local

        path = export_local(args.model or shipped_local("ppo"), args.out, overwrite=False, starting=_announce(args))
        print(f"wrote {path} (use it with --controller learned --model {path})")
        return 0
    from navlearn.planning.neural.deploy import export_onnx
    from navlearn.planning.neural.planner import shipped_model_path

    path = export_onnx(args.model or shipped_model_path(), args.out, overwrite=False, starting=_announce(args))
    print(f"wrote {path} (use it with --model {path})")
    return 0
