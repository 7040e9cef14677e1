"""Paired A* / neural evaluation on held-out generated maps of a dataset preset's distribution.

    python benchmarks/neural_generated_eval.py [--preset real] [--split test] [--n-maps 12] [--pairs 10]
                                               [--seed 0] [--model PATH] [--tries 4] [--backtrack 32] [--search on|off]
                                               [--refine on|off] [--bidirectional on|off]
                                               [--json out.json]

Maps: `dataset.map_for(preset, seed, index)` for map seeds in the `--split` range (test, or val
for model selection and tuning) offset by 600,000 (so neither training, validation nor
test-episode maps), index 0.. `--n-maps` - 1 (the
families in turn, sizes, resolutions and SLAM artefacts drawn from each seed). Pairs as
`navlearn evaluate global` draws them (>= 2 m apart on the largest connected region). Prints
`results_table` (success without fallback, length / A*, runtimes, win rates).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from navlearn.cli.common import add_neural_options, neural_planner_from_args
from navlearn.evaluation.global_planners import results_table, run_pairs, summarise
from navlearn.maps import Costmap, GridMap
from navlearn.planning import AStarPlanner
from navlearn.planning.neural.dataset import SPLIT_MAP_SEED_BASE, map_for, preset


def generated_maps(preset_name: str, split: str, n_maps: int, seed: int) -> list[GridMap]:
    """The held-out generated maps of a preset's distribution (module docstring)."""
    cfg = preset(preset_name)
    base = SPLIT_MAP_SEED_BASE[split] + 600_000 + seed * 1000
    return [map_for(cfg, base + i, i) for i in range(n_maps)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="real")
    parser.add_argument("--split", choices=["val", "test"], default="test", help="map-seed range (default test)")
    parser.add_argument("--n-maps", type=int, default=12)
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    add_neural_options(parser)  # --model, --tries, --backtrack, --search, ...
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    cfg = preset(args.preset)
    grids = generated_maps(args.preset, args.split, args.n_maps, args.seed)
    costmaps = [Costmap.from_grid(g, robot_radius=cfg.robot_radius) for g in grids]
    planners = {
        "astar": AStarPlanner(),
        "neural": neural_planner_from_args(args),
    }
    summary = summarise(run_pairs(costmaps, planners, args.pairs, args.seed))
    title = (
        f"{args.n_maps} held-out generated {args.preset} {args.split}-seed maps ({', '.join(g.name for g in grids)}), "
        f"{args.pairs} pairs each, seed {args.seed}, model {args.model or 'shipped'}, "
        f"tries {args.tries}, backtrack {args.backtrack}, search {args.search or 'default'}, "
        f"refine {args.refine or 'off'}, bidirectional {args.bidirectional or 'off'}"
    )
    print(results_table(title, summary), end="")
    if args.json:
        args.json.write_text(json.dumps({"title": title, "planners": summary}, indent=1))


if __name__ == "__main__":
    main()
