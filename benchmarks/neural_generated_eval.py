"""Paired A* / neural evaluation on held-out generated maps of a dataset preset's distribution.

    python benchmarks/neural_generated_eval.py [--preset real] [--split test] [--n-maps 12] [--pairs 10]
                                               [--seed 0] [--model PATH] [--tries 4] [--backtrack 32] [--search on|off]
                                               [--refine on|off] [--bidirectional on|off] [--max-window 1024]
                                               [--map-size LOW,HIGH --max-cells N --classic-fraction F]
                                               [--min-distance 2] [--json out.json]

Maps: `dataset.map_for(preset, seed, index)` for map seeds in the `--split` range (test, or val
for model selection and tuning) offset by 600,000 (so neither training, validation nor
test-episode maps), index 0.. `--n-maps` - 1 (the
families in turn, sizes, resolutions and SLAM artefacts drawn from each seed). Pairs as
`navlearn evaluate global` draws them (>= `--min-distance` m apart on the largest connected
region). `--map-size`, `--max-cells` and `--classic-fraction` override the preset's map sizes [m],
largest side [cells] and share of the paper's small maps (large maps: `--map-size 30,60
--max-cells 2400 --classic-fraction 0 --min-distance 10`). Prints `results_table` (success without
fallback, length / A*, runtimes, win rates).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from navlearn.cli.common import add_neural_options, neural_planner_from_args, parse_pair, positive_int
from navlearn.evaluation.global_planners import results_table, run_pairs, summarise
from navlearn.maps import Costmap, GridMap
from navlearn.planning import AStarPlanner
from navlearn.planning.neural.dataset import SPLIT_MAP_SEED_BASE, map_for, preset


def generated_maps(preset_name: str, split: str, n_maps: int, seed: int, **overrides: Any) -> list[GridMap]:
    """The held-out generated maps of a preset's distribution, with `overrides` of its
    `DatasetConfig` fields (module docstring)."""
    cfg = preset(preset_name, **overrides)
    base = SPLIT_MAP_SEED_BASE[split] + 600_000 + seed * 1000
    return [map_for(cfg, base + i, i) for i in range(n_maps)]


def add_map_options(parser: argparse.ArgumentParser) -> None:
    """--map-size, --max-cells, --classic-fraction (`map_overrides`) and --min-distance."""
    parser.add_argument(
        "--map-size", type=lambda t: parse_pair(t, "--map-size"), help="map width and height range LOW,HIGH [m]"
    )
    parser.add_argument("--max-cells", type=positive_int, help="largest map side [cells]")
    parser.add_argument("--classic-fraction", type=float, help="share of the paper's 12 x 9.6 m maps")
    parser.add_argument("--min-distance", type=float, default=2.0, help="least start-goal distance [m] (default 2)")


def map_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The `DatasetConfig` fields that `add_map_options`' arguments set."""
    given = {
        "map_size_range_m": args.map_size,
        "max_cells": args.max_cells,
        "classic_fraction": args.classic_fraction,
    }
    return {name: value for name, value in given.items() if value is not None}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="real")
    parser.add_argument("--split", choices=["val", "test"], default="test", help="map-seed range (default test)")
    parser.add_argument("--n-maps", type=int, default=12)
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    add_map_options(parser)
    add_neural_options(parser)  # --model, --tries, --backtrack, --search, ...
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    overrides = map_overrides(args)
    cfg = preset(args.preset, **overrides)
    grids = generated_maps(args.preset, args.split, args.n_maps, args.seed, **overrides)
    costmaps = [Costmap.from_grid(g, robot_radius=cfg.robot_radius) for g in grids]
    planners = {
        "astar": AStarPlanner(),
        "neural": neural_planner_from_args(args),
    }
    summary = summarise(run_pairs(costmaps, planners, args.pairs, args.seed, args.min_distance))
    title = (
        f"{args.n_maps} held-out generated {args.preset} {args.split}-seed maps ({', '.join(g.name for g in grids)}), "
        f"{overrides or 'the preset sizes'}, {args.pairs} pairs each >= {args.min_distance} m apart, seed {args.seed}, "
        f"model {args.model or 'shipped'}, tries {args.tries}, backtrack {args.backtrack}, "
        f"search {args.search or 'default'}, refine {args.refine or 'off'}, "
        f"bidirectional {args.bidirectional or 'off'}, max window {args.max_window}"
    )
    print(results_table(title, summary), end="")
    if args.json:
        args.json.write_text(json.dumps({"title": title, "planners": summary}, indent=1))


if __name__ == "__main__":
    main()
