"""Shortest distances over a grid's 8-connected free cells (scipy.sparse.csgraph's Dijkstra).

A move enters a free cell from a free cell; a diagonal one also needs both cells it passes
between free (no corner cutting, as the A* expert). `grid_moves` lists the moves;
`distance_to` gives every cell's shortest distance to a goal cell [cells].
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from navlearn.planning.base import DIRECTIONS

Move = tuple[NDArray[np.int64], NDArray[np.int64], int]
"""(from cells, to cells) as flat indices r * cols + c of every valid move k, and k."""


def grid_moves(blocked: NDArray[np.bool_]) -> list[Move]:
    """Per move k (DIRECTIONS order): the valid moves between free cells of `blocked` (rows, cols)."""
    n_rows, n_cols = blocked.shape
    rows, cols = np.mgrid[0:n_rows, 0:n_cols]
    out = []
    for k, (dr, dc) in enumerate(DIRECTIONS):
        r, c = rows + dr, cols + dc
        ok = (r >= 0) & (r < n_rows) & (c >= 0) & (c < n_cols) & ~blocked
        rr, cc = np.clip(r, 0, n_rows - 1), np.clip(c, 0, n_cols - 1)
        ok &= ~blocked[rr, cc]
        if dr and dc:
            ok &= ~blocked[rr, cols] & ~blocked[rows, cc]
        out.append(((rows * n_cols + cols)[ok], (rr * n_cols + cc)[ok], k))
    return out


def distance_to(blocked: NDArray[np.bool_], goal: tuple[int, int]) -> NDArray[np.float64]:
    """(rows, cols) shortest distance [cells] from each cell to `goal` (row, col) over steps of 1
    and sqrt(2); inf where the goal cannot be reached, and at blocked cells (the goal's cell is
    taken as free)."""
    blocked = blocked.copy()
    blocked[goal] = False
    n_rows, n_cols = blocked.shape
    moves = grid_moves(blocked)
    src = np.concatenate([m[0] for m in moves])
    dst = np.concatenate([m[1] for m in moves])
    step = np.concatenate([np.full(len(m[0]), np.hypot(*DIRECTIONS[m[2]])) for m in moves])
    graph = csr_matrix((step, (dst, src)), shape=(blocked.size, blocked.size))  # reversed: distances to the goal
    dist = dijkstra(graph, directed=True, indices=goal[0] * n_cols + goal[1])
    return np.asarray(dist, dtype=np.float64).reshape(n_rows, n_cols)
