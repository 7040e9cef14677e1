"""How much of Table I's action error is a tie: the share of a split's states where the network's
best move is one of the expert's optimal moves, beside the paper's action accuracy.

    python benchmarks/neural_action_ties.py MODEL.pt DATA [DATA ...] [--split val]

Table I counts a state as right only when the network's best move (the 8 logits' argmax, no
masking) is the expert's own move. Where several moves lead to the goal at the same cost, the
expert's A* picked one by its tie-breaking. `cost_to_go.optimal_moves` labels every move that
is optimal under the expert's step and cost terms (not its turning penalty); this script counts
a state as a tie-aware hit when the best move is among them, and also how often the expert's own
move is (below 100 % where its turning penalty or a recovery state makes it choose otherwise).
Fast-variant checkpoints only (the paper variant has no per-cell logits).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from navlearn.planning.neural.cost_to_go import optimal_moves
from navlearn.planning.neural.dataset import load_split, read_meta
from navlearn.planning.neural.model import FastNet, load_model
from navlearn.train.global_planner import ExpertEpisodes, collate_episodes


@torch.no_grad()
def tie_counts(model: FastNet, data: Path, split_name: str) -> tuple[int, int, int, int]:
    """(states, best move = the expert's, best move optimal, expert's move optimal) over a split."""
    split = load_split(data, split_name)
    episodes = ExpertEpisodes(split, False, 0)
    cost_weight = float(read_meta(data)["config"]["cost_weight"])
    states = same = best_optimal = expert_optimal = 0
    for e in range(len(episodes)):
        static, goal, _, cells, actions, entered, index, *_ = collate_episodes([episodes[e]])
        best = model.logits_at(model.encode(static, goal), cells, index, entered).argmax(dim=1).numpy()
        path = split.episode_path(e)
        masks = optimal_moves(split.arrays["coarse"][e], path[-1], cost_weight)[cells[:, 0], cells[:, 1]]
        a = actions.numpy()
        states += len(a)
        same += int((best == a).sum())
        best_optimal += int(((masks >> best) & 1).sum())
        expert_optimal += int(((masks >> a) & 1).sum())
    return states, same, best_optimal, expert_optimal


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
        f"| data ({args.split}) | states | action accuracy (%) | best move optimal (%) | expert's move optimal (%) |\n"
        "|---|---|---|---|---|"
    )
    for data in args.data:
        n, same, best_optimal, expert_optimal = tie_counts(model, data, args.split)
        print(
            f"| {data} | {n} | {100 * same / n:.2f} | {100 * best_optimal / n:.2f} | {100 * expert_optimal / n:.2f} |"
        )


if __name__ == "__main__":
    main()
