"""How much of Table I's action error is a tie: the share of a split's states where the network's
best move is one of the expert's optimal moves, beside the paper's action accuracy.

    python benchmarks/neural_action_ties.py MODEL.pt DATA [DATA ...] [--split val]

Table I counts a state as right only when the network's best move (the 8 logits' argmax, no
masking) is the expert's own move. Where several moves lead to the goal at the same cost, the
expert's A* picked one by its tie-breaking. `cost_to_go.optimal_moves` labels every move that
is optimal under the expert's step and cost terms (not its turning penalty); this script counts
a state as a tie-aware hit when the best move is among them, and also how often the expert's own
move is (below 100 % where its turning penalty or a recovery state makes it choose otherwise).
`cost_to_go.optimal_moves_turning` marks the moves optimal under the expert's whole cost, its
turning penalty too, given the move that entered the state: the expert's true ties. The expert's
own move is always among them (a check of the labels: 100 %), so "best move a true tie" minus
the action accuracy is the part of the error no policy can avoid without knowing A*'s
tie-breaking. Fast-variant checkpoints only (the paper variant has no per-cell logits).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from navlearn.planning.neural.cost_to_go import optimal_moves, optimal_moves_turning
from navlearn.planning.neural.dataset import load_split, read_meta
from navlearn.planning.neural.model import FastNet, load_model
from navlearn.train.global_planner import ExpertEpisodes, collate_episodes


@torch.no_grad()
def tie_counts(model: FastNet, data: Path, split_name: str) -> dict[str, int]:
    """Counts over a split's states: all, best move = the expert's, best move optimal and the
    expert's move optimal without the turning penalty, both with it (true ties)."""
    split = load_split(data, split_name)
    episodes = ExpertEpisodes(split, False, 0)
    config = read_meta(data)["config"]
    cost_weight, turn_weight = float(config["cost_weight"]), float(config.get("turn_weight", 0.5))
    counts = dict.fromkeys(("states", "same", "best", "expert", "best_tie", "expert_tie"), 0)
    for e in range(len(episodes)):
        static, goal, _, cells, actions, entered, index, *_ = collate_episodes([episodes[e]])
        best = model.logits_at(model.encode(static, goal), cells, index, entered).argmax(dim=1).numpy()
        coarse, path = split.arrays["coarse"][e], split.episode_path(e)
        masks = optimal_moves(coarse, path[-1], cost_weight)[cells[:, 0], cells[:, 1]]
        ties = optimal_moves_turning(coarse, path[-1], cost_weight, turn_weight)[entered, cells[:, 0], cells[:, 1]]
        a = actions.numpy()
        counts["states"] += len(a)
        counts["same"] += int((best == a).sum())
        for name, m in (("best", masks), ("best_tie", ties)):
            counts[name] += int(((m >> best) & 1).sum())
        for name, m in (("expert", masks), ("expert_tie", ties)):
            counts[name] += int(((m >> a) & 1).sum())
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", type=Path)
    parser.add_argument("data", type=Path, nargs="+")
    parser.add_argument("--split", choices=["val", "test"], default="val")
    args = parser.parse_args()
    model, _ = load_model(args.model, "cpu")
    if not isinstance(model, FastNet):
        parser.error(f"{args.model}: a fast-variant checkpoint is needed (per-cell logits)")
    model.eval()
    print(
        f"| data ({args.split}) | states | action accuracy (%) | best move optimal, no turning (%) | expert's move "
        "optimal, no turning (%) | best move a true tie (%) | expert's move a true tie (%) |\n"
        "|---|---|---|---|---|---|---|"
    )
    for data in args.data:
        c = tie_counts(model, data, args.split)
        keys = ("same", "best", "expert", "best_tie", "expert_tie")
        shares = " | ".join(f"{100 * c[k] / c['states']:.2f}" for k in keys)
        print(f"| {data} | {c['states']} | {shares} |")


if __name__ == "__main__":
    main()
