"""Numba kernels of straight lines on a grid of Nav2 costs: the 8-connected line
between two cells, whether it is traversable, and the length of a path pulled taut along it.
The neural planner's string pulling and the evaluation's shortest path share them."""

from __future__ import annotations

import numpy as np

from navlearn._jit import inline_kernel, kernel


@inline_kernel
def _line_cell(a: np.ndarray, b: np.ndarray, i: int, n: int, axis: int) -> int:
    """Coordinate `axis` of cell i of the straight 8-connected line a -> b of n steps."""
    return a[axis] + int(np.rint((b[axis] - a[axis]) * i / n))


@kernel
def line_traversable(costs: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    """Every cell of the line a -> b traversable (< 253) and no diagonal step cutting a corner."""
    n = max(abs(b[0] - a[0]), abs(b[1] - a[1]))
    pr, pc = a[0], a[1]
    if costs[pr, pc] >= 253:
        return False
    for i in range(1, n + 1):
        r, c = _line_cell(a, b, i, n, 0), _line_cell(a, b, i, n, 1)
        if costs[r, c] >= 253:
            return False
        if r != pr and c != pc and (costs[r, pc] >= 253 or costs[pr, c] >= 253):
            return False
        pr, pc = r, c
    return True


@kernel
def taut_length(costs: np.ndarray, cells: np.ndarray) -> float:
    """Length [cells] of the path through `cells` (M, 2) pulled taut: from each kept cell to the
    farthest later one whose straight line is traversable, the Euclidean length of the
    segments. Never longer than the path; greedy, so a few % above the any-angle shortest where
    the farthest visible cell is not the corner a taut string would touch (2.6 % at a wall's end
    in `tests/planning/test_lines.py`), where the 8-connected path is up to 8 % above it."""
    m = len(cells)
    total, i = 0.0, 0
    while i < m - 1:
        j = m - 1
        while j > i + 1 and not line_traversable(costs, cells[i], cells[j]):
            j -= 1
        total += np.hypot(cells[j, 0] - cells[i, 0], cells[j, 1] - cells[i, 1])
        i = j
    return total
