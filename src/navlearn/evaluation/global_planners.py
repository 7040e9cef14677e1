"""Paired evaluation of global planners: the same start-goal pairs for every planner.

Pairs are drawn (seeded) among traversable cells of the largest connected traversable region of
each costmap, at least `min_distance_m` apart. For each planner: success rate (an OK plan that is
not an A* fallback), fallback rate, path-length ratio (mean of length / the A* expert's length
over pairs both solved) and median runtime. Generated maps for `--family` come from the
dataset's test map-seed range, so they are never training maps.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import ndimage

from navlearn.errors import ConfigError
from navlearn.maps import Costmap
from navlearn.planning.astar import AStarPlanner

FALLBACK_MARK = "fallback"


def sample_pairs(
    costmap: Costmap, n: int, rng: np.random.Generator, min_distance_m: float = 2.0
) -> list[tuple[Any, Any]]:
    """n (start, goal) cell pairs on the largest connected traversable region."""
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


def evaluate_global(
    costmaps: Sequence[Costmap], planners: Mapping[str, Any], pairs: int, seed: int = 0, min_distance_m: float = 2.0
) -> dict[str, dict[str, Any]]:
    """Per planner: pairs, success_rate, fallback_rate, path_length_ratio, runtime_ms_median."""
    rng = np.random.default_rng(seed)
    expert = AStarPlanner()
    rows: dict[str, list[dict[str, Any]]] = {name: [] for name in planners}
    for cm in costmaps:
        for start, goal in sample_pairs(cm, pairs, rng, min_distance_m):
            reference = expert.plan_cells(cm, start, goal)
            for name, planner in planners.items():
                result = planner.plan_cells(cm, start, goal)
                fallback = FALLBACK_MARK in result.message
                rows[name].append(
                    {
                        "ok": result.ok and not fallback,
                        "fallback": fallback,
                        "runtime": result.runtime_s,
                        "ratio": result.length_m / reference.length_m
                        if result.ok and reference.ok and reference.length_m > 0
                        else None,
                    }
                )
    out = {}
    for name, r in rows.items():
        ratios = [x["ratio"] for x in r if x["ok"] and x["ratio"] is not None]
        out[name] = {
            "pairs": len(r),
            "success_rate": float(np.mean([x["ok"] for x in r])),
            "fallback_rate": float(np.mean([x["fallback"] for x in r])),
            "path_length_ratio": float(np.mean(ratios)) if ratios else None,
            "runtime_ms_median": 1e3 * statistics.median(x["runtime"] for x in r),
        }
    return out
