"""Dense expert labels for the fast variant: the optimal moves of every cell of a window.

The expert's path labels one action per path cell; the fast variant reads an action at any
cell, so it can also be taught at every cell. From the cost-to-go D to the goal on the coarse grid
(Dijkstra, scipy.sparse.csgraph, with the A* expert's step cost ``step * (1 + cost_weight * c /
252)`` for entering a cell, no corner cutting, the goal's cell always enterable as in the
rollout), a move k is optimal at cell u when step_k * mult(u + d_k) + D(u + d_k) = D(u). Following
any optimal move strictly lowers D, so a policy that picks one everywhere reaches the goal
without loops. The expert's turning penalty is left out of D, so the expert's own move, which
pays for turns, is not always among these moves (about 97 % of the states on the val splits);
the path labels keep it. `optimal_moves_turning` keeps it: D over (cell, entering move) states,
the expert's whole cost, so the moves it marks are exactly the expert's ties.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from navlearn.maps.costmap import INSCRIBED, MAX_NON_OBSTACLE
from navlearn.planning.base import DIRECTIONS
from navlearn.planning.distance import Move, grid_moves

TOLERANCE = 1e-9
"""Relative slack under which two routes' costs count as equal."""


def _grid(
    coarse: NDArray[np.uint8], goal: NDArray[np.int64], cost_weight: float
) -> tuple[list[Move], NDArray[np.float64]]:
    """The valid moves (`grid_moves`, the goal's cell always enterable) and each cell's step
    multiplier 1 + cost_weight * c / 252 (flat)."""
    blocked = coarse >= INSCRIBED
    blocked[goal[0], goal[1]] = False
    mult = 1.0 + cost_weight * np.minimum(coarse, MAX_NON_OBSTACLE).astype(np.float64).ravel() / MAX_NON_OBSTACLE
    return grid_moves(blocked), mult


def optimal_moves(coarse: NDArray[np.uint8], goal: NDArray[np.int64], cost_weight: float = 3.0) -> NDArray[np.uint8]:
    """(S, S) bit masks: bit k set where move k (DIRECTIONS order) is optimal towards `goal`;
    0 at the goal, at blocked cells and where the goal is unreachable."""
    s = coarse.shape[0]
    moves, mult = _grid(coarse, goal, cost_weight)
    src = np.concatenate([m[0] for m in moves])
    dst = np.concatenate([m[1] for m in moves])
    step = np.concatenate([np.full(len(m[0]), np.hypot(*DIRECTIONS[m[2]])) for m in moves])
    weight = step * mult[dst]
    # distances *to* the goal: Dijkstra from the goal over the reversed edges
    graph = csr_matrix((weight, (dst, src)), shape=(s * s, s * s))
    dist = dijkstra(graph, directed=True, indices=int(goal[0] * s + goal[1]))
    out = np.zeros(s * s, np.uint8)
    for (a, b, k), w in zip(moves, np.split(weight, np.cumsum([len(m[0]) for m in moves])[:-1]), strict=True):
        through = w + dist[b]
        best = np.isfinite(dist[a]) & (through <= dist[a] * (1 + TOLERANCE) + TOLERANCE)
        out[a[best]] |= np.uint8(1 << k)
    out[goal[0] * s + goal[1]] = 0
    return out.reshape(s, s)


def optimal_moves_turning(
    coarse: NDArray[np.uint8], goal: NDArray[np.int64], cost_weight: float = 3.0, turn_weight: float = 0.5
) -> NDArray[np.uint8]:
    """(9, S, S) bit masks, as `optimal_moves` but under the expert's whole cost (its turning
    penalty too): [e, r, c] has bit k set where move k is optimal at cell (r, c) entered by move e
    (DIRECTIONS order; e = 8: entered by none, the first move, which turns for free)."""
    s = coarse.shape[0]
    n = s * s
    moves, mult = _grid(coarse, goal, cost_weight)
    entering = np.arange(9)[:, None]
    turns = np.abs(entering - np.arange(8)[None, :])
    turn_cost = np.where(entering == 8, 0.0, turn_weight * np.minimum(turns, 8 - turns))  # (9 entering, 8 moves)
    # state e * n + cell: the cell entered by move e; node 9 n: the goal, entered any way
    edges = [
        (e * n + a, k * n + b, np.hypot(*DIRECTIONS[k]) * mult[b] + turn_cost[e, k], k)
        for a, b, k in moves
        for e in range(9)
    ]
    goal_cell = int(goal[0] * s + goal[1])
    src = np.concatenate([edge[0] for edge in edges] + [np.arange(9) * n + goal_cell])
    dst = np.concatenate([edge[1] for edge in edges] + [np.full(9, 9 * n)])
    weight = np.concatenate([edge[2] for edge in edges] + [np.zeros(9)])
    graph = csr_matrix((weight, (dst, src)), shape=(9 * n + 1, 9 * n + 1))  # reversed: distances to the goal
    dist = dijkstra(graph, directed=True, indices=9 * n)
    out = np.zeros(9 * n, np.uint8)
    for a, b, w, k in edges:
        best = np.isfinite(dist[a]) & (w + dist[b] <= dist[a] * (1 + TOLERANCE) + TOLERANCE)
        out[a[best]] |= np.uint8(1 << k)
    out = out.reshape(9, s, s)
    out[:, goal[0], goal[1]] = 0
    return out
