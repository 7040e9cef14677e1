"""`navlearn train global|bc|ppo`: train the learned planners (torch is imported only in the handlers)."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any

from navlearn.cli import learned as learned_cli
from navlearn.cli.common import non_negative_int, path_arg


def add_parser(sub: Any) -> None:
    train = sub.add_parser("train", help="train learned planners")
    train_sub = train.add_subparsers(dest="train_command", required=True, metavar="KIND")
    train_global = train_sub.add_parser("global", help="the neural global planner")
    train_global.add_argument("--data", type=path_arg, required=True, help="dataset folder from `navlearn data global`")
    train_global.add_argument("--out", type=path_arg, required=True, help="run folder (metrics.csv, last.pt, best.pt)")
    train_global.add_argument(
        "--config", type=path_arg, help="YAML file of TrainConfig fields; the options below override it"
    )
    train_global.add_argument("--variant", choices=["fast", "paper"], help="network (default: the config's, fast)")
    train_global.add_argument("--width", type=int, help="channels of the first stage (default: the config's, 32)")
    train_global.add_argument("--epochs", type=int, help="epochs (default: the config's, 10)")
    train_global.add_argument("--batch-size", type=int, help="samples per batch, paper variant (default 64)")
    train_global.add_argument("--episodes-per-batch", type=int, help="episodes per batch, fast variant (default 8)")
    train_global.add_argument("--lr", type=float, help="AdamW learning rate (default: the config's, 3e-4)")
    train_global.add_argument(
        "--cosine", action="store_true", default=None, help="cosine learning-rate decay to 0 over the epochs"
    )
    train_global.add_argument("--bottleneck", type=int, help="fast variant: extra blocks at 1/8 resolution (default 4)")
    train_global.add_argument(
        "--heading",
        action="store_true",
        default=None,
        help="fast variant: the action head also sees the move that entered the cell",
    )
    train_global.add_argument(
        "--dense-cells", type=int, help="fast variant: cost-to-go-labelled cells per episode (default 256)"
    )
    train_global.add_argument(
        "--rollout-states",
        type=int,
        help="fast variant: per episode and epoch, cells of the model's own rollout taught (default 0)",
    )
    train_global.add_argument("--max-steps-per-epoch", type=int, help="cap on batches per epoch (default: all)")
    train_global.add_argument(
        "--rollout-episodes", type=int, help="validation episodes rolled out per epoch (default 50)"
    )
    train_global.add_argument("--seed", type=non_negative_int, help="seed (default: the config's, 0)")
    train_global.add_argument(
        "--init",
        type=path_arg,
        help="start from this checkpoint's weights (same network, or the same without --heading; fine-tuning)",
    )
    train_global.set_defaults(handler=run)
    learned_cli.add_train_parsers(train_sub)


def run(args: argparse.Namespace) -> int:
    from navlearn.config import load_yaml, read_yaml
    from navlearn.errors import ConfigError
    from navlearn.planning.neural.dataset import read_meta
    from navlearn.train.common import with_overrides
    from navlearn.train.global_planner import TrainConfig, train

    size = int(read_meta(args.data)["config"]["size"])
    base = load_yaml(TrainConfig, args.config) if args.config else TrainConfig()
    if args.config and _sets_model_size(read_yaml(args.config)) and base.model.size != size:
        raise ConfigError(
            f"{args.config} sets model.size {base.model.size}, but the dataset {args.data} has S = {size}; "
            "leave model.size out (the dataset's S is taken) or make a dataset of that size"
        )
    model = with_overrides(
        base.model, variant=args.variant, width=args.width, bottleneck=args.bottleneck, heading=args.heading
    )
    config = with_overrides(
        base,
        model=replace(model, size=size),
        epochs=args.epochs,
        batch_size=args.batch_size,
        episodes_per_batch=args.episodes_per_batch,
        lr=args.lr,
        cosine=args.cosine,
        dense_cells=args.dense_cells,
        rollout_states=args.rollout_states,
        rollout_episodes=args.rollout_episodes,
        max_steps_per_epoch=args.max_steps_per_epoch,
        seed=args.seed,
        init=str(args.init) if args.init else None,
    )
    best = train(config, args.data, args.out)
    print(
        f"best epoch {best['epoch']}: rollout success {best['rollout_success']:.3f}, "
        f"val accuracy {best['val_action_accuracy']:.3f}; model {Path(args.out) / 'best.pt'}, "
        f"Table I in {Path(args.out) / 'table_i.md'}"
    )
    return 0


def _sets_model_size(document: object) -> bool:
    """Whether a TrainConfig YAML document names model.size."""
    return isinstance(document, dict) and isinstance(document.get("model"), dict) and "size" in document["model"]
