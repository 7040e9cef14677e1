"""Slow, obviously-correct reference for the cost-aware A* kernels: Dijkstra (heapq) over explicit
(cell, incoming direction) states, with the same cost model and corner rule."""

from __future__ import annotations

import heapq
import math

import numpy as np

DIRS = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]


def turns(a: int, b: int) -> int:
    """Heading change between direction indices in 45-degree units (0..4)."""
    t = abs(a - b) % 8
    return min(t, 8 - t)


def passable(costs: np.ndarray, r: int, c: int, allow_unknown: bool) -> bool:
    if not (0 <= r < costs.shape[0] and 0 <= c < costs.shape[1]):
        return False
    v = int(costs[r, c])
    return v < 253 or (v == 255 and allow_unknown)


def step_cost(costs: np.ndarray, r: int, c: int, k: int, cost_weight: float, unknown_cost: int) -> float:
    v = int(costs[r, c])
    v = unknown_cost if v == 255 else v
    return (math.sqrt(2.0) if k % 2 else 1.0) * (1.0 + cost_weight * v / 252.0)


def move_allowed(costs, r, c, k, corner_cutting, allow_unknown) -> bool:
    dr, dc = DIRS[k]
    if not passable(costs, r + dr, c + dc, allow_unknown):
        return False
    if k % 2 == 0:
        return True
    a = passable(costs, r + dr, c, allow_unknown)
    b = passable(costs, r, c + dc, allow_unknown)
    return (a or b) if corner_cutting else (a and b)


def reference_cost(
    costs, start, goal, cost_weight=0.0, turn_weight=0.0, corner_cutting=False, allow_unknown=False, unknown_cost=252
):
    """Optimal cost from start to goal (cells (row, col)), or None when unreachable."""
    start, goal = tuple(start), tuple(goal)
    if not passable(costs, *start, allow_unknown) or not passable(costs, *goal, allow_unknown):
        return None
    if start == goal:
        return 0.0
    best: dict[tuple[int, int, int], float] = {}
    heap = [(0.0, start[0], start[1], -1)]
    while heap:
        g, r, c, d = heapq.heappop(heap)
        if best.get((r, c, d), math.inf) < g:
            continue
        if (r, c) == goal:
            return g
        for k in range(8):
            if not move_allowed(costs, r, c, k, corner_cutting, allow_unknown):
                continue
            nr, nc = r + DIRS[k][0], c + DIRS[k][1]
            ng = g + step_cost(costs, nr, nc, k, cost_weight, unknown_cost)
            if d >= 0:
                ng += turn_weight * turns(d, k)
            if ng < best.get((nr, nc, k), math.inf):
                best[(nr, nc, k)] = ng
                heapq.heappush(heap, (ng, nr, nc, k))
    return None


def path_cost(costs, cells, cost_weight=0.0, turn_weight=0.0, unknown_cost=252) -> float:
    """Cost of a given cell path under the same model (first move free of turn cost)."""
    total, prev = 0.0, -1
    for (r0, c0), (r1, c1) in zip(cells[:-1], cells[1:], strict=True):
        k = DIRS.index((int(r1 - r0), int(c1 - c0)))
        total += step_cost(costs, int(r1), int(c1), k, cost_weight, unknown_cost)
        if prev >= 0:
            total += turn_weight * turns(prev, k)
        prev = k
    return total
