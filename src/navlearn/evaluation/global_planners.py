"""Paired evaluation of global planners: the same start-goal pairs for every planner.

Pairs are drawn (seeded) among traversable cells of the largest connected traversable region of
each costmap, at least `min_distance_m` apart. For each planner: success rate (an OK plan that is
not an A* fallback), fallback rate, path-length ratio (mean of length / the A* expert's length
over pairs both solved), median and mean runtime, and the paper's win rates against the A*
expert (Tables III and IV): on a pair both solved, a *length win* is a path shorter than A*'s by
more than `TIE_TOLERANCE` (1 %), a *tie* is within it, a loss the rest; a *runtime win* is a
faster plan (runtime ties are not distinguished at perf_counter's resolution). Generated maps for
`--family` come from the dataset's test map-seed range, so they are never training maps.
"""

from __future__ import annotations

import hashlib
import json
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage
from scipy.stats import binomtest

from navlearn import __version__, inputs
from navlearn.atomic import append_line, write_text
from navlearn.errors import ConfigError
from navlearn.evaluation.records import mean_interval
from navlearn.maps import Costmap
from navlearn.parallel import Executor, LocalExecutor
from navlearn.planning.astar import AStarConfig, AStarPlanner
from navlearn.planning.base import PlanResult, PlanStatus, warm_up

EXPERT = "astar"
TIE_TOLERANCE = 0.01
"""Relative path-length difference counted as a tie."""
MAX_PAIRS = 10_000
"""Most start-goal pairs drawn per map (200 draws each are tried before giving up)."""


METRIC_DEFINITIONS = {
    "Pairs": "start-goal cell pairs, drawn (seeded) on the largest connected traversable region, >= 2 m apart",
    "Success (%) [95 % interval]": "share of pairs with an OK plan that is not an A* fallback, with its 95 % Wilson "
    "interval",
    "Fallback (%)": "share of pairs answered by the A* fallback (0 when the fallback is off)",
    "Length / A* [95 % interval]": "mean of path length / the A* expert's path length over the pairs both solved "
    "(each planner's own pairs: two planners' means may be over different pairs), with the 95 % bootstrap interval "
    "of the mean (BCa, seeded)",
    "Length / shortest": "mean of path length / the shortest 8-connected path's (A* without cost or turn "
    "penalty, no corner cutting: MovingAI's optimal length on its maps) over the pairs solved",
    "Runtime median (ms)": "median wall time of one plan call (perf_counter) over every pair, failed and "
    "fallback calls included",
    "Runtime mean (ms)": "mean wall time of one plan call over every pair, as the median",
    "Length win / tie / loss vs A* (%)": "on pairs both solved: shorter than A*'s path by more than 1 % / within 1 % "
    "/ longer by more than 1 %",
    "Runtime win vs A* (%)": "share of the pairs both solved where the plan call was faster than A*'s",
}
"""Definition of every column of `results_table`, by label."""


def check_pairs(n: int) -> None:
    """ConfigError unless n start-goal pairs per map is at most MAX_PAIRS."""
    if n > MAX_PAIRS:
        raise ConfigError(f"at most {MAX_PAIRS} start-goal pairs per map, got {n}")


def sample_pairs(
    costmap: Costmap, n: int, rng: np.random.Generator, min_distance_m: float = 2.0
) -> list[tuple[Any, Any]]:
    """n (start, goal) cell pairs on the largest connected traversable region (n <= MAX_PAIRS)."""
    check_pairs(n)
    labels, count = ndimage.label(costmap.data < 253)
    if count == 0:
        raise ConfigError(f"map {costmap.name!r} has no traversable cell")
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    cells = np.argwhere(labels == int(np.argmax(sizes)))
    min_cells = min_distance_m / costmap.resolution
    pairs: list[tuple[Any, Any]] = []
    for _ in range(200 * n):
        if len(pairs) == n:
            break
        a, b = cells[rng.integers(len(cells), size=2)]
        if np.hypot(*(a - b)) >= min_cells:
            pairs.append((a, b))
    if len(pairs) < n:
        raise ConfigError(f"map {costmap.name!r}: fewer than {n} pairs {min_distance_m} m apart")
    return pairs


@dataclass
class PairRecord:
    """One start-goal pair: the map's index, the cells, the expert's plan, each planner's and the
    shortest path's length [m] (`SHORTEST`; 0 when there is none)."""

    map_index: int
    start: Any
    goal: Any
    expert: PlanResult
    results: dict[str, PlanResult]
    shortest_m: float = 0.0


SHORTEST = AStarConfig(cost_weight=0.0, turn_weight=0.0)
"""The shortest 8-connected path (no corner cutting): the A* expert without its penalties. On
MovingAI maps its lengths are the scenarios' optimal lengths (`tests/planning/test_movingai.py`)."""


def run_pairs(
    costmaps: Sequence[Costmap],
    planners: Mapping[str, Any],
    pairs: int,
    seed: int = 0,
    min_distance_m: float = 2.0,
    executor: Executor | None = None,
    cache: tuple[Path, str] | None = None,
) -> list[PairRecord]:
    """Plan every pair with the A* expert (default config) and with every planner, one map per
    task of `executor` (default: this process; the planners must pickle). The pairs are drawn
    here, so they do not depend on the executor; the runtimes are measured where the map ran.
    With `cache` (a JSON-lines file, a digest of what makes the planners): each map's records
    are appended to the file as its task ends, and a map whose costmap, pairs and planners are
    there already is not planned again (an interrupted run resumes)."""
    rng = np.random.default_rng(seed)
    maps = [(i, cm, sample_pairs(cm, pairs, rng, min_distance_m)) for i, cm in enumerate(costmaps)]
    keys = [_map_key(cm, drawn, cache[1]) for _, cm, drawn in maps] if cache else []
    done = _cached_maps(cache[0], keys) if cache else {}
    if done and cache:
        print(
            f"{len(done)} of {len(maps)} maps are already in {cache[0]}: reused (remove it to plan them again)",
            file=sys.stderr,
        )
    todo = [m for m in maps if m[0] not in done]
    task = partial(_plan_map, planners)
    for i, records in (executor or LocalExecutor()).map(task, todo, name=lambda m: f"map {m[0]} ({m[1].name})"):
        index = todo[i][0]
        done[index] = records
        if cache:
            append_line(cache[0], json.dumps({"key": keys[index], "records": [_record_row(r) for r in records]}))
    return [record for i in range(len(maps)) for record in done[i]]


def _map_key(costmap: Costmap, drawn: Sequence[tuple[Any, Any]], planners: str) -> str:
    """A map task's identity: the costmap's cells, resolution and origin, its pairs, the
    planners' digest and the navlearn version."""
    digest = hashlib.sha256(np.ascontiguousarray(costmap.data).tobytes())
    cells = [[np.asarray(a).tolist(), np.asarray(b).tolist()] for a, b in drawn]
    spec = [costmap.data.shape, costmap.resolution, list(costmap.origin), cells, planners, __version__]
    digest.update(json.dumps(spec).encode())
    return digest.hexdigest()[:20]


def _cached_maps(path: Path, keys: Sequence[str]) -> dict[int, list[PairRecord]]:
    """The records of the maps (by index) whose key has a readable line in `path`."""
    rows: dict[str, list[Any]] = {}
    if path.is_file():
        for line in inputs.record_lines(path):
            try:
                row = json.loads(line)
                rows[str(row["key"])] = row["records"]
            except (ValueError, KeyError, TypeError, RecursionError):
                continue  # a torn or damaged line: that map is planned again
    done = {}
    for index, key in enumerate(keys):
        try:
            done[index] = [_record_of(r, index) for r in rows[key]]
        except (KeyError, ValueError, TypeError):
            continue
    return done


def _record_row(record: PairRecord) -> dict[str, Any]:
    """A pair's record as plain data (`_record_of` reads it back)."""
    return {
        "start": np.asarray(record.start).tolist(),
        "goal": np.asarray(record.goal).tolist(),
        "expert": _result_row(record.expert),
        "results": {name: _result_row(r) for name, r in record.results.items()},
        "shortest_m": record.shortest_m,
    }


def _record_of(row: dict[str, Any], index: int) -> PairRecord:
    results = {str(name): _result_of(r) for name, r in row["results"].items()}
    start, goal = np.array(row["start"]), np.array(row["goal"])
    return PairRecord(index, start, goal, _result_of(row["expert"]), results, float(row["shortest_m"]))


def _result_row(result: PlanResult) -> dict[str, Any]:
    return {
        "status": result.status.name,
        "cells": result.cells.tolist(),
        "path": result.path.tolist(),
        "cost": result.cost,
        "length_m": result.length_m,
        "expansions": result.expansions,
        "runtime_s": result.runtime_s,
        "message": result.message,
        "fallback": result.fallback,
    }


def _result_of(row: dict[str, Any]) -> PlanResult:
    cells = np.asarray(row["cells"], np.int64).reshape(-1, 2)
    path = np.asarray(row["path"], np.float64).reshape(-1, 2)
    numbers = float(row["cost"]), float(row["length_m"]), int(row["expansions"]), float(row["runtime_s"])
    return PlanResult(PlanStatus[row["status"]], cells, path, *numbers, str(row["message"]), bool(row["fallback"]))


def _plan_map(planners: Mapping[str, Any], job: tuple[int, Costmap, list[tuple[Any, Any]]]) -> list[PairRecord]:
    """The records of one map's pairs (map index, costmap, pairs)."""
    i, cm, drawn = job
    expert, shortest = AStarPlanner(), AStarPlanner(SHORTEST)
    for planner in [expert, *planners.values()]:
        warm_up(planner)  # the runtimes leave out the process's one-time set-up
    records = []
    for start, goal in drawn:
        results = {name: _timed(planner, cm, start, goal) for name, planner in planners.items()}
        best = shortest.plan_cells(cm, start, goal)
        records.append(PairRecord(i, start, goal, _timed(expert, cm, start, goal), results, best.length_m))
    return records


def _timed(planner: Any, costmap: Costmap, start: Any, goal: Any) -> PlanResult:
    """`planner.plan_cells`'s result with its runtime_s measured here, around the whole call [s]
    (not the planner's own account of itself, which a planner may leave at 0)."""
    t0 = time.perf_counter()
    result = planner.plan_cells(costmap, start, goal)
    return replace(result, runtime_s=time.perf_counter() - t0)


def _solved(result: PlanResult) -> bool:
    return result.ok and not result.fallback


def summarise(records: Sequence[PairRecord]) -> dict[str, dict[str, Any]]:
    """Per planner: pairs, success_rate (and its 95 % Wilson interval, success_interval),
    fallback_rate, path_length_ratio (to the A* expert's; its 95 % bootstrap interval,
    path_length_ratio_interval),
    shortest_length_ratio (to the shortest path's), runtime_ms_median, runtime_ms_mean and,
    against the planner named `astar` when it ran, the win rates."""
    names = list(records[0].results) if records else []
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        results = [r.results[name] for r in records]
        ratios = [
            res.length_m / r.expert.length_m
            for r, res in zip(records, results, strict=True)
            if _solved(res) and r.expert.ok and r.expert.length_m > 0
        ]
        pairs = list(zip(records, results, strict=True))
        to_shortest = [res.length_m / r.shortest_m for r, res in pairs if _solved(res) and r.shortest_m > 0]
        runtimes = [res.runtime_s for res in results]
        solved = sum(_solved(res) for res in results)
        row: dict[str, Any] = {
            "pairs": len(results),
            "success_rate": solved / len(results),
            "success_interval": [float(v) for v in binomtest(solved, len(results)).proportion_ci(method="wilson")],
            "fallback_rate": float(np.mean([res.fallback and res.ok for res in results])),
            "path_length_ratio": float(np.mean(ratios)) if ratios else None,
            "path_length_ratio_interval": list(mean_interval(ratios)),
            "shortest_length_ratio": float(np.mean(to_shortest)) if to_shortest else None,
            "runtime_ms_median": 1e3 * statistics.median(runtimes),
            "runtime_ms_mean": 1e3 * statistics.fmean(runtimes),
        }
        if EXPERT in names and name != EXPERT:
            row.update(_win_rates(records, name))
        out[name] = row
    return out


def _win_rates(records: Sequence[PairRecord], name: str) -> dict[str, Any]:
    """Length and runtime win/tie/loss rates of `name` against `astar` over pairs both solved."""
    both = [r for r in records if _solved(r.results[name]) and _solved(r.results[EXPERT])]
    if not both:
        return {"compared_pairs": 0}
    rel = np.array([r.results[name].length_m / r.results[EXPERT].length_m - 1.0 for r in both])
    faster = np.array([r.results[name].runtime_s < r.results[EXPERT].runtime_s for r in both])
    return {
        "compared_pairs": len(both),
        "length_win_rate": float(np.mean(rel < -TIE_TOLERANCE)),
        "length_tie_rate": float(np.mean(np.abs(rel) <= TIE_TOLERANCE)),
        "length_loss_rate": float(np.mean(rel > TIE_TOLERANCE)),
        "runtime_win_rate": float(np.mean(faster)),
    }


def evaluate_global(
    costmaps: Sequence[Costmap], planners: Mapping[str, Any], pairs: int, seed: int = 0, min_distance_m: float = 2.0
) -> dict[str, dict[str, Any]]:
    """`summarise` of `run_pairs`."""
    return summarise(run_pairs(costmaps, planners, pairs, seed, min_distance_m))


def results_table(title: str, summary: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown: success, fallbacks, length ratio, runtimes and win rates per planner."""

    def pct(v: Any) -> str:
        return "n/a" if v is None else f"{100 * v:.1f}"

    lines = [
        title,
        "",
        "| Planner | Pairs | Success (%) [95 % interval] | Fallback (%) | Length / A* [95 % interval] "
        "| Length / shortest | Runtime median (ms) | Runtime mean (ms) | Length win / tie / loss vs A* (%) "
        "| Runtime win vs A* (%) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in summary.items():
        ratio = "n/a" if s["path_length_ratio"] is None else f"{s['path_length_ratio']:.3f}"
        if s["path_length_ratio"] is not None and (ci := s.get("path_length_ratio_interval")) and ci[0] is not None:
            ratio += f" [{ci[0]:.3f}, {ci[1]:.3f}]"
        success = pct(s["success_rate"])
        if ci := s.get("success_interval"):
            success += f" [{pct(ci[0])}, {pct(ci[1])}]"
        shortest = "n/a" if s.get("shortest_length_ratio") is None else f"{s['shortest_length_ratio']:.3f}"
        wins = (
            f"{pct(s['length_win_rate'])} / {pct(s['length_tie_rate'])} / {pct(s['length_loss_rate'])}"
            if "length_win_rate" in s
            else "-"
        )
        lines.append(
            f"| {name} | {s['pairs']} | {success} | {pct(s['fallback_rate'])} | {ratio} | {shortest} "
            f"| {s['runtime_ms_median']:.2f} | {s['runtime_ms_mean']:.2f} | {wins} "
            f"| {pct(s.get('runtime_win_rate')) if 'runtime_win_rate' in s else '-'} |"
        )
    return "\n".join(lines) + "\n"


def representative_pairs(records: Sequence[PairRecord], name: str) -> list[PairRecord]:
    """Two examples (the paper's Table V): among pairs both `name` and A* solved, the one with the
    median length ratio and the one with the longest A* route."""
    both = [r for r in records if _solved(r.results[name]) and r.expert.ok]
    if not both:
        return []
    by_ratio = sorted(both, key=lambda r: r.results[name].length_m / r.expert.length_m)
    median = by_ratio[len(by_ratio) // 2]
    longest = max((r for r in both if r is not median), key=lambda r: r.expert.length_m, default=None)
    return [median] + ([longest] if longest is not None else [])


def write_global_outputs(
    out: str | Path, title: str, costmaps: Sequence[Costmap], records: Sequence[PairRecord], name: str = "neural"
) -> list[Path]:
    """In `out`: summary.json, results.md (the summary table), examples.md (Table V) and one
    figure per example (the A* path in red, the neural path in blue); the example figures of an
    earlier run there beyond this run's are removed."""
    from navlearn.viz import save_plan_figure

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarise(records)
    written = [
        write_text(out / "summary.json", json.dumps({"title": title, "planners": summary}, indent=1)),
        write_text(out / "results.md", results_table(title, summary)),
    ]
    examples = representative_pairs(records, name) if records and name in records[0].results else []
    lines = [
        "Representative examples (Table V): A* (red) and the neural planner (blue)",
        "",
        "| Example | Map | Start (row, col) | Goal (row, col) | A* length (m) | Neural length (m) "
        "| A* time (ms) | Neural time (ms) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, r in enumerate(examples, 1):
        cm, res = costmaps[r.map_index], r.results[name]
        lines.append(
            f"| {k} | {cm.name} | {tuple(int(v) for v in r.start)} | {tuple(int(v) for v in r.goal)} "
            f"| {r.expert.length_m:.2f} | {res.length_m:.2f} | {1e3 * r.expert.runtime_s:.2f} "
            f"| {1e3 * res.runtime_s:.2f} |"
        )
        start_xy, goal_xy = cm.cell_to_world(np.stack([r.start, r.goal]))
        written.append(
            save_plan_figure(
                out / f"example_{k}.png",
                cm,
                {"A*": r.expert, name: res},
                start_xy,
                goal_xy,
                title=f"Example {k}: {cm.name}",
            )
        )
    written.append(write_text(out / "examples.md", "\n".join(lines) + "\n"))
    for old in out.glob("example_*.png"):  # an earlier run's figures beyond this one's examples
        if old not in written and old.stem.removeprefix("example_").isdigit():
            old.unlink()
    return written


def split_rollout_success(planner: Any, folder: str | Path, split: str = "test") -> dict[str, Any]:
    """Rollout success of a `NeuralPlanner` on the episodes of a dataset split (their coarse
    windows, start to goal, as in training's validation): {"episodes", "success_rate",
    "statuses": {STATUS: count}}."""
    from navlearn.planning.neural.dataset import load_split
    from navlearn.planning.neural.encoding import static_channels

    data = load_split(folder, split)
    if data.arrays["coarse"].shape[-1] != planner.encoding.size:
        raise ConfigError(f"{folder}: S = {data.arrays['coarse'].shape[-1]}, the model's S = {planner.encoding.size}")
    statuses: dict[str, int] = {}
    for e in range(data.episodes):
        path = data.episode_path(e)
        status = planner.rollout_window(static_channels(data.arrays["coarse"][e]), path[0], path[-1]).status.name
        statuses[status] = statuses.get(status, 0) + 1
    return {
        "episodes": data.episodes,
        "success_rate": statuses.get("OK", 0) / max(data.episodes, 1),
        "statuses": statuses,
    }
