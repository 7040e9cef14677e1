"""Table I's validation metrics of any neural-planner checkpoint on any dataset's split.

    python benchmarks/neural_table_i.py MODEL.pt DATA [DATA ...] [--split val] [--rollout-episodes 200]
                                        [--device cpu|cuda]

For each dataset folder: the paper's loss (CE + 0.5 BCE path mask, no dense term) and action
accuracy over the split's states, and the paper rollout's success on its first
`--rollout-episodes` episodes, as `navlearn train global` computes them each epoch (so a shipped
model can be put beside a run's epochs on the same split).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from navlearn.planning.neural.dataset import load_split, read_meta
from navlearn.planning.neural.model import load_model
from navlearn.train.global_planner import TrainConfig, _evaluate, _loader, rollout_success


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", type=Path)
    parser.add_argument("data", type=Path, nargs="+")
    parser.add_argument("--split", choices=["val", "test"], default="val")
    parser.add_argument("--rollout-episodes", type=int, default=200)
    parser.add_argument("--device", default="cpu", help="torch device (default cpu; cuda for the paper variant)")
    args = parser.parse_args()
    model, model_config = load_model(args.model, args.device)
    config = TrainConfig(model=model_config, episodes_per_batch=16)
    print(f"| data ({args.split}) | loss | action accuracy (%) | rollout success (%) |\n|---|---|---|---|")
    for data in args.data:
        split = load_split(data, args.split)
        cost_weight = float(read_meta(data)["config"]["cost_weight"])
        loader = _loader(split, config, False, cost_weight)
        loss, accuracy = _evaluate(model, loader, config.lambda_path, args.device)
        success = rollout_success(model, split, args.rollout_episodes, args.device)
        print(f"| {data} | {loss:.4f} | {100 * accuracy:.2f} | {100 * success:.2f} |")


if __name__ == "__main__":
    main()
