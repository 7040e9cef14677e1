"""Classify the neural global planner's failed rollouts on a set of maps, with figures.

    python benchmarks/neural_failures.py (--maps MAP.yaml ... | --preset real --split val [--n-maps 12])
                                         [--model PATH] [--pairs 10] [--seed 0] [--tries 4]
                                         [--backtrack 32] [--search on|off] [--max-window 1024]
                                         [--map-size LOW,HIGH --max-cells N --classic-fraction F]
                                         [--min-distance 2] [--out DIR]

The same pairs as `navlearn evaluate global --maps ... --pairs N --seed S` (same sampler, same
rng order), or as `benchmarks/neural_generated_eval.py --preset P --split SPLIT` on its generated
maps (validation seeds: for deciding changes without looking at test maps). For every pair the
neural planner fails (no fallback), the planner's window choice is replayed and the failure is
put in one class, the first that applies:

The class is that of the last window the planner tried (with escalation: the widest; where no
window keeps start and goal connected, so that none is tried, the whole map at the largest side).

- ``route_leaves_window``: the A* expert's fine path leaves the window (the window cannot hold it);
- ``resampling_closed``: block-max resampling at the last window tried leaves start and goal
  in different 4-connected coarse regions (a passage narrower than 2k - 1 fine cells closed);
- ``unknown_start_goal``: the start's or goal's coarse block is not traversable (unknown or
  inflated space inside it) although the pair is connected (the planner opens such a cell to the
  network, `planner.open_ends`, since issue 15's second round);
- ``horizon``: the rollout ran out of steps (TIMEOUT) while wandering;
- ``dead_end``: no valid move left after the allowed backtracks (NO_PATH);
- ``fine_mapping``: the coarse rollout reached the goal but its fine path was not traversable.

Writes ``failures.csv`` (one row per failure: map, pair, k, S, class, rollout and expert coarse
lengths, backtracks), ``classes.md`` (counts per class and map) and ``fail_MAP_PAIR.png`` (the
coarse window: obstacles black, unknown grey, inflated cost shaded; expert coarse path red,
rollout blue, start green, goal magenta).
"""

from __future__ import annotations

import argparse
import csv
from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from navlearn.cli.common import add_neural_options, neural_planner_from_args  # noqa: E402
from navlearn.evaluation.global_planners import sample_pairs  # noqa: E402
from navlearn.maps import Costmap, resolve_map  # noqa: E402
from navlearn.planning import AStarPlanner  # noqa: E402
from navlearn.planning.base import PlanStatus  # noqa: E402
from navlearn.planning.neural.encoding import coarse_costs, map_window, static_channels  # noqa: E402
from navlearn.planning.neural.planner import NeuralPlanner, _connected  # noqa: E402
from neural_generated_eval import add_map_options, generated_maps, map_overrides  # noqa: E402

CLASSES = (
    "route_leaves_window",
    "resampling_closed",
    "unknown_start_goal",
    "horizon",
    "dead_end",
    "fine_mapping",
)


def replay(planner: NeuralPlanner, cm: Costmap, start: np.ndarray, goal: np.ndarray) -> dict[str, object]:
    """The last window `NeuralPlanner.plan_cells` rolls out on for a failed pair (its
    `_windows` in turn), with that rollout, whether resampling kept start and goal connected and
    whether their blocks were blocked before `open_ends`."""
    rep: dict[str, object] = {}
    last = planner._prepared_window(cm, start, goal, map_window(cm.shape, planner.sizes[-1]))
    windows = planner._windows(cm, start, goal, lambda: _connected(cm.data, start, goal))
    for window, coarse, s, g in [prepared for prepared, _ in windows] or [last]:
        connected = _connected(coarse, s, g)
        result = planner.rollout_window(static_channels(coarse), s, g)
        raw = coarse_costs(cm, window)  # before open_ends
        ends_blocked = bool(raw[s[0], s[1]] >= 253 or raw[g[0], g[1]] >= 253)
        rep = {"window": window, "coarse": coarse, "s": s, "g": g, "connected": connected, "rollout": result}
        rep["ends_blocked"] = ends_blocked
    return rep


def classify(rep: dict[str, object], expert_cells: np.ndarray) -> str:
    """The failure class of a replayed failure (module docstring)."""
    window, coarse = rep["window"], rep["coarse"]
    s, g = rep["s"], rep["g"]
    assert isinstance(coarse, np.ndarray) and isinstance(s, np.ndarray) and isinstance(g, np.ndarray)
    ec = window.to_coarse(expert_cells)  # type: ignore[attr-defined]
    size = coarse.shape[0]
    if ((ec < 0) | (ec >= size)).any():
        return "route_leaves_window"
    if not rep["connected"]:
        return "resampling_closed"
    if rep["ends_blocked"]:
        return "unknown_start_goal"
    status = rep["rollout"].status  # type: ignore[attr-defined]
    if status is PlanStatus.TIMEOUT:
        return "horizon"
    if status is PlanStatus.NO_PATH:
        return "dead_end"
    return "fine_mapping"


def draw(path: Path, title: str, rep: dict[str, object], expert_cells: np.ndarray) -> None:
    coarse = rep["coarse"]
    assert isinstance(coarse, np.ndarray)
    img = np.ones(coarse.shape + (3,))
    shade = np.clip(coarse / 252.0, 0, 1)[..., None]
    img = img * (1 - 0.35 * shade)
    img[coarse >= 253] = (0.0, 0.0, 0.0)
    img[coarse == 255] = (0.6, 0.6, 0.6)
    ec = rep["window"].to_coarse(expert_cells)  # type: ignore[attr-defined]
    cells = rep["rollout"].cells  # type: ignore[attr-defined]
    fig, ax = plt.subplots(figsize=(4.2, 4.4), dpi=110)
    ax.imshow(img, interpolation="nearest")
    ax.plot(ec[:, 1], ec[:, 0], "-", color="red", lw=1.2, label="A* (coarse)")
    ax.plot(cells[:, 1], cells[:, 0], "-", color="tab:blue", lw=1.2, label="rollout")
    s, g = rep["s"], rep["g"]
    ax.plot(s[1], s[0], "o", color="green", ms=5)  # type: ignore[index]
    ax.plot(g[1], g[0], "*", color="magenta", ms=8)  # type: ignore[index]
    size = coarse.shape[0]
    ax.set_xlim(-0.5, size - 0.5)
    ax.set_ylim(size - 0.5, -0.5)
    ax.set_title(title, fontsize=7)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--maps", nargs="+")
    where.add_argument("--preset", help="generated maps of this dataset preset (neural_generated_eval.py)")
    parser.add_argument("--split", choices=["val", "test"], default="val", help="with --preset (default val)")
    parser.add_argument("--n-maps", type=int, default=12, help="with --preset (default 12)")
    add_map_options(parser)  # with --preset: --map-size, ...; --min-distance
    add_neural_options(parser)  # --model (a fast-variant .pt or .onnx), --tries, --backtrack, --search, ...
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-escalate", action="store_true", help="the planner before escalation (one window)")
    parser.add_argument("--robot-radius", type=float, default=0.105)
    parser.add_argument("--out", type=Path, default=Path("navlearn_out/neural_failures"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    planner = neural_planner_from_args(args)
    if args.no_escalate:
        planner.escalate = False
    expert = AStarPlanner()
    if args.maps:
        grids = [resolve_map(m) for m in args.maps]
        names = [Path(m).stem if Path(m).stem != "map" else Path(m).parent.name for m in args.maps]
    else:
        grids = generated_maps(args.preset, args.split, args.n_maps, args.seed, **map_overrides(args))
        names = [f"{i:02d}_{g.name}" for i, g in enumerate(grids)]
    costmaps = [Costmap.from_grid(g, robot_radius=args.robot_radius) for g in grids]
    rng = np.random.default_rng(args.seed)  # the same draw order as evaluation.run_pairs
    rows: list[dict[str, object]] = []
    total = 0
    for m, cm in enumerate(costmaps):
        name = names[m]
        for i, (start, goal) in enumerate(sample_pairs(cm, args.pairs, rng, args.min_distance)):
            total += 1
            res = planner.plan_cells(cm, start, goal)
            if res.ok:
                continue
            rep = replay(planner, cm, start, goal)
            ex = expert.plan_cells(cm, start, goal)
            cls = classify(rep, ex.cells)
            window = rep["window"]
            coarse_expert = AStarPlanner().plan_cells(
                Costmap(rep["coarse"], cm.resolution * window.k),  # type: ignore[arg-type, attr-defined]
                rep["s"],
                rep["g"],
            )
            row = {
                "map": name,
                "pair": i,
                "k": window.k,  # type: ignore[attr-defined]
                "S": window.size,  # type: ignore[attr-defined]
                "class": cls,
                "rollout_cells": len(rep["rollout"].cells),  # type: ignore[attr-defined]
                "expert_coarse_cells": len(coarse_expert.cells) if coarse_expert.ok else -1,
                "backtracks": rep["rollout"].backtracks,  # type: ignore[attr-defined]
                "expert_m": round(ex.length_m, 2),
            }
            rows.append(row)
            fig = args.out / f"fail_{name}_{i:02d}.png"
            draw(fig, f"{name} pair {i}: {cls}, k={row['k']}, S={row['S']}", rep, ex.cells)
    with open(args.out / "failures.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["map"])
        writer.writeheader()
        writer.writerows(rows)
    counts = Counter(r["class"] for r in rows)
    maps = sorted({r["map"] for r in rows})
    lines = [
        f"Failed rollouts: {len(rows)} of {total} pairs (tries {args.tries}, backtrack {args.backtrack}, "
        f"seed {args.seed}, model {args.model or 'shipped'})",
        "",
        "| class | " + " | ".join(maps) + " | all |",
        "|---|" + "---|" * (len(maps) + 1),
    ]
    for cls in CLASSES:
        per = [sum(1 for r in rows if r["class"] == cls and r["map"] == m) for m in maps]
        lines.append(f"| {cls} | " + " | ".join(str(v) for v in per) + f" | {counts.get(cls, 0)} |")
    (args.out / "classes.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
