"""CLI of the learned DWA: `navlearn train bc|ppo` and `navlearn evaluate offline` (Table VI).
Builders add the sub-commands to main's parsers; handlers run them (torch is imported only in
the handlers)."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

from navlearn.cli.common import (
    add_executor_options,
    add_preset_options,
    executor_from_args,
    non_negative_int,
    parse_names,
    path_arg,
)
from navlearn.errors import InputError
from navlearn.evaluation.tables import table_vi


def add_train_parsers(train_sub: Any) -> None:
    """`train bc` and `train ppo`."""
    bc = train_sub.add_parser("bc", help="behaviour cloning of the learned DWA on the teacher's choices")
    add_preset_options(bc, "bc", "quick", "data and training size")
    bc.add_argument(
        "--out", type=path_arg, required=True, help="run folder (data_*.npz, metrics.csv, last.pt, best.pt)"
    )
    bc.add_argument("--epochs", type=int, help="maximum epochs (default: the preset's)")
    bc.add_argument(
        "--seed", type=non_negative_int, help="seed of the initialisation and batches (default: the preset's, 0)"
    )
    add_executor_options(bc, "the teacher's episodes")
    bc.set_defaults(handler=run_train)
    ppo = train_sub.add_parser("ppo", help="PPO fine-tuning of a BC model under the soft validity mask")
    add_preset_options(ppo, "ppo", "quick", "training size")
    ppo.add_argument("--bc-model", type=path_arg, required=True, help="best.pt of `navlearn train bc`")
    ppo.add_argument("--data", type=path_arg, help="BC run folder for Table VI (default: the folder of --bc-model)")
    ppo.add_argument("--out", type=path_arg, required=True, help="run folder (metrics.csv, last.zip, best.pt)")
    ppo.add_argument("--timesteps", type=int, help="environment steps (default: the preset's)")
    ppo.add_argument(
        "--seed", type=non_negative_int, help="seed of SB3 and the environments (default: the preset's, 0)"
    )
    add_executor_options(
        ppo, "the environments (Ray: --workers actors behind one VecEnv)", "this process, --workers not taken"
    )
    ppo.set_defaults(handler=run_train)


def add_offline_parser(ev_sub: Any) -> None:
    """`evaluate offline` (Table VI)."""
    off = ev_sub.add_parser("offline", help="Table VI: accuracy and loss of learned-DWA models on BC data")
    off.add_argument("--data", type=path_arg, required=True, help="BC run folder with data_val.npz and data_meta.npz")
    off.add_argument(
        "--controller",
        default="bc,ppo",
        help=f"comma-separated shipped models, of {', '.join(OFFLINE_MODELS)} (default bc,ppo)",
    )
    off.add_argument(
        "--model",
        type=path_arg,
        nargs="*",
        action="extend",  # `--model A --model B` is both, as `--model A B`
        default=[],
        help="model files instead of the shipped ones",
    )
    off.add_argument("--json", action="store_true", help="print one JSON object")
    off.set_defaults(handler=run_offline)


OFFLINE_MODELS = {
    "bc": "bc",
    "ppo": "ppo",
    "bc_crowd": "crowd_bc",
    "ppo_crowd": "crowd_ppo",
    "bc_fast": "fast_bc",
    "ppo_fast": "fast_ppo",
}
"""`evaluate offline --controller` names (the registry's local planners) -> their shipped model
(`selector.SHIPPED`)."""


TAKE_MODEL = ("bc", "ppo", "learned")
"""The local planner names that --model gives a model file to."""


def model_map(controllers: list[str], model: Path | None) -> dict[str, str]:
    """`evaluate local --model PATH`: the file of the `learned` controller (also bc or ppo when it
    is the only learned name given)."""
    learned = [c for c in controllers if c in TAKE_MODEL]
    if model is None:
        if "learned" in learned:
            raise InputError("--controller learned needs --model PATH")
        return {}
    if not Path(model).is_file():
        from navlearn.control.learned.model import load_model

        load_model(model)  # its words: a folder (and the run's best.pt in it), or no such file
    if len(learned) != 1:
        raise InputError("--model PATH goes with exactly one of bc, ppo, learned in --controller")
    return {learned[0]: str(model)}


def _command() -> str:
    return "navlearn " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def run_train(args: argparse.Namespace) -> int:
    """`train bc` / `train ppo`."""
    from navlearn.train.common import with_overrides

    if args.train_command == "bc":
        from navlearn.train import bc

        bc_config = with_overrides(bc.preset(args.preset, args.config), epochs=args.epochs, seed=args.seed)
        with executor_from_args(args) as executor:
            summary = bc.train(bc_config, args.out, command=_command(), executor=executor)
        print(table_vi({"bc": summary}))
        best_round = summary["best_round"]
        rounds = (f"DAgger round {best_round}, " if best_round else "plain BC, ") if bc_config.dagger_rounds else ""
        print(f"model {Path(args.out) / 'best.pt'} (best: {rounds}epoch {summary['best_epoch']})")
        return 0
    from navlearn.train import ppo

    if args.executor == "local" and (args.workers or 1) > 1:  # it would be ignored
        raise InputError(
            "train ppo runs its environments in this process with --executor local; --workers goes with "
            "--executor ray (actors behind one VecEnv)"
        )
    ppo_config = with_overrides(ppo.preset(args.preset, args.config), timesteps=args.timesteps, seed=args.seed)
    with executor_from_args(args) as executor:
        summary = ppo.train(ppo_config, args.bc_model, args.out, data=args.data, command=_command(), executor=executor)
    print(table_vi({"ppo": summary}))
    best = summary["best"]
    print(
        f"model {Path(args.out) / 'best.pt'} (after {best['timesteps']} timesteps: validation return "
        f"{best['val_return']:.2f}, success {best['val_success']:.2f})"
    )
    return 0


def run_offline(args: argparse.Namespace) -> int:
    """`evaluate offline`: Table VI."""
    from navlearn.control.learned.model import load_model
    from navlearn.control.learned.selector import shipped_model_path
    from navlearn.train.bc import load_data, offline_metrics

    if args.model:
        if len(set(args.model)) < len(args.model):
            raise InputError("--model: each model file at most once")
        models = {str(m) if len(args.model) > 1 else "learned": Path(m) for m in args.model}
    else:
        names = parse_names(args.controller, "--controller")
        if unknown := [n for n in names if n not in OFFLINE_MODELS]:
            raise InputError(f"--controller: unknown {', '.join(unknown)}; shipped models: {', '.join(OFFLINE_MODELS)}")
        models = {n: shipped_model_path(OFFLINE_MODELS[n]) for n in names}
    splits = {split: load_data(args.data, split) for split in ("val", "meta")}
    table = {}
    width = splits["val"]["obs"].shape[1]
    for name, path in models.items():
        model, _ = load_model(path)
        if model.config.obs_size != width:
            raise InputError(
                f"{name} ({path}) reads {model.config.obs_size} values per observation, the data in {args.data} "
                f"holds {width} (another observation variant: `--dwa-config` of its `navlearn train bc`)"
            )
        table[name] = {split: offline_metrics(model, arrays) for split, arrays in splits.items()}
    if args.json:
        print(json.dumps({"data": str(args.data), "models": table}))
    else:
        print(table_vi(table))
    return 0
