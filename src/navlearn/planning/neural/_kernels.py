"""numba kernels of the neural planner: the fast variant's whole rollout (valid-move masking, the
action head on one cell's feature patch, optional backtracking) and string pulling. They follow
`planner.rollout` and `planner.shortcut` step for step (tests check equality)."""

from __future__ import annotations

import heapq

import numpy as np

from navlearn._jit import finite_kernel, inline_kernel, kernel
from navlearn.planning.lines import _line_cell, line_traversable
from navlearn.planning.neural import NO_MOVE

OK, NO_PATH, TIMEOUT = 0, 1, 2
"""Rollout status codes."""
_DR = np.array([1, 1, 0, -1, -1, -1, 0, 1], np.int64)
_DC = np.array([0, 1, 1, 1, 0, -1, -1, -1], np.int64)
"""The 8 moves in `planning.base.DIRECTIONS` order."""


@finite_kernel
def fast_rollout(
    features: np.ndarray,
    w1: np.ndarray,
    b1: np.ndarray,
    w2: np.ndarray,
    b2: np.ndarray,
    e: np.ndarray,
    blocked: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    horizon: int,
    backtrack: int,
) -> tuple[np.ndarray, int, int]:
    """(cells (N, 2), status code, backtracks) of the masked greedy rollout of the fast variant.
    features (C, S, S), zero beyond the window's edge; w1 (H, C * 9), b1 (H,), w2 (8, H), b2 (8,), e
    (H, 9): the action head (`FastNet.rollout_arrays`; column m of e is added to the hidden layer of
    a cell entered by move m, the start's by `NO_MOVE`); blocked (S, S) with the goal already
    cleared. fastmath: the head's sums are vectorised (features and weights are finite), so logits
    may differ from numpy's in the last bits."""
    s = blocked.shape[0]
    channels, hidden_size = features.shape[0], w1.shape[0]
    visited = np.zeros((s, s), np.bool_)
    stack = np.empty((horizon + 1, 2), np.int64)
    entered = np.empty(horizon + 1, np.int64)
    stack[0, 0], stack[0, 1], entered[0] = start[0], start[1], NO_MOVE
    visited[start[0], start[1]] = True
    n, backtracks = 1, 0
    valid = np.zeros(8, np.bool_)
    patch = np.empty(channels * 9, np.float32)
    hidden = np.empty(hidden_size, np.float32)
    for _ in range(horizon):
        r, c = stack[n - 1, 0], stack[n - 1, 1]
        if r == goal[0] and c == goal[1]:
            return stack[:n].copy(), OK, backtracks
        any_valid, goal_move = False, -1
        for k in range(8):
            rr, cc = r + _DR[k], c + _DC[k]
            ok = 0 <= rr < s and 0 <= cc < s and not blocked[rr, cc] and not visited[rr, cc]
            if ok and _DR[k] != 0 and _DC[k] != 0:
                ok = not blocked[rr, c] and not blocked[r, cc]
            valid[k] = ok
            if ok:
                any_valid = True
                if rr == goal[0] and cc == goal[1]:
                    goal_move = k
        if not any_valid:
            if backtracks >= backtrack or n == 1:
                return stack[:n].copy(), NO_PATH, backtracks
            n -= 1
            backtracks += 1
            continue
        move = goal_move
        if move < 0:
            _hidden_layer(features, w1, b1, e, entered[n - 1], r, c, patch, hidden)
            best = -np.inf
            for k in range(8):
                if valid[k]:
                    logit = _logit(w2, b2, hidden, k)
                    if logit > best:
                        best, move = logit, k
        stack[n, 0], stack[n, 1], entered[n] = r + _DR[move], c + _DC[move], move
        visited[stack[n, 0], stack[n, 1]] = True
        n += 1
    status = OK if stack[n - 1, 0] == goal[0] and stack[n - 1, 1] == goal[1] else TIMEOUT
    return stack[:n].copy(), status, backtracks


@finite_kernel
def policy_search(
    features: np.ndarray,
    w1: np.ndarray,
    b1: np.ndarray,
    w2: np.ndarray,
    b2: np.ndarray,
    e: np.ndarray,
    blocked: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    budget: int,
) -> tuple[np.ndarray, int, int]:
    """(cells (N, 2), status code, expansions) of a best-first search over coarse cells ordered
    by a path's policy cost: the sum over its moves of -log p(move), p the action head's softmax
    over the valid moves of the cell it leaves (in the window, traversable, no cut corner, not
    yet expanded). Each cell is expanded at most once, its cheapest path first (Dijkstra on
    these costs, which are >= 0); a valid move onto the goal ends the search (OK), as in the
    rollout; an empty frontier is NO_PATH, `budget` expansions spent TIMEOUT (cells: the path to
    the last cell expanded). With `budget` >= S^2 the search is complete on the coarse grid: it
    finds a path whenever the goal is reachable. Inputs as `fast_rollout`'s; a cell's head reads the
    move of its cheapest path into it."""
    s = blocked.shape[0]
    channels, hidden_size = features.shape[0], w1.shape[0]
    cost = np.full(s * s, np.inf)
    parent = np.full(s * s, -1, np.int64)
    entered = np.full(s * s, NO_MOVE, np.int64)
    closed = np.zeros(s * s, np.bool_)
    patch = np.empty(channels * 9, np.float32)
    hidden = np.empty(hidden_size, np.float32)
    logits = np.empty(8, np.float64)
    valid = np.zeros(8, np.bool_)
    first = start[0] * s + start[1]
    cost[first] = 0.0
    frontier = [(0.0, first)]
    last, expansions, code = first, 0, NO_PATH
    while frontier:
        g, cell = heapq.heappop(frontier)
        if closed[cell]:
            continue
        if expansions >= budget:
            code = TIMEOUT
            break
        closed[cell] = True
        last = cell
        expansions += 1
        r, c = cell // s, cell % s
        if r == goal[0] and c == goal[1]:
            code = OK
            break
        goal_move, top = -1, -np.inf
        for k in range(8):
            rr, cc = r + _DR[k], c + _DC[k]
            ok = 0 <= rr < s and 0 <= cc < s and not blocked[rr, cc] and not closed[rr * s + cc]
            if ok and _DR[k] != 0 and _DC[k] != 0:
                ok = not blocked[rr, c] and not blocked[r, cc]
            valid[k] = ok
            if ok and rr == goal[0] and cc == goal[1]:
                goal_move = k
        if goal_move >= 0:
            last = goal[0] * s + goal[1]
            parent[last] = cell
            code = OK
            break
        _hidden_layer(features, w1, b1, e, entered[cell], r, c, patch, hidden)
        for k in range(8):
            if valid[k]:
                logits[k] = _logit(w2, b2, hidden, k)
                top = max(top, logits[k])
        total = 0.0
        for k in range(8):
            if valid[k]:
                total += np.exp(logits[k] - top)
        for k in range(8):
            if valid[k]:
                nxt = (r + _DR[k]) * s + c + _DC[k]
                step = g + top + np.log(total) - logits[k]  # g - log softmax
                if step < cost[nxt]:
                    cost[nxt], parent[nxt], entered[nxt] = step, cell, k
                    heapq.heappush(frontier, (step, nxt))
    n = 1
    cell = last
    while cell != first:
        cell = parent[cell]
        n += 1
    cells = np.empty((n, 2), np.int64)
    cell = last
    for i in range(n - 1, -1, -1):
        cells[i, 0], cells[i, 1] = cell // s, cell % s
        cell = parent[cell]
    return cells, code, expansions


@inline_kernel
def _hidden_layer(
    features: np.ndarray,
    w1: np.ndarray,
    b1: np.ndarray,
    e: np.ndarray,
    move: int,
    r: int,
    c: int,
    patch: np.ndarray,
    hidden: np.ndarray,
) -> None:
    """The action head's hidden layer at cell (r, c), entered by `move`, into `hidden`:
    relu(w1 patch + b1 + e[:, move])."""
    _head_input(features, r, c, patch)
    for h in range(w1.shape[0]):
        acc = b1[h] + e[h, move]
        for i in range(w1.shape[1]):
            acc += w1[h, i] * patch[i]
        hidden[h] = max(acc, np.float32(0.0))


@inline_kernel
def _logit(w2: np.ndarray, b2: np.ndarray, hidden: np.ndarray, k: int) -> float:
    """The action head's logit of move k from its hidden layer: w2[k] hidden + b2[k]."""
    logit = b2[k]
    for h in range(hidden.shape[0]):
        logit += w2[k, h] * hidden[h]
    return logit


@inline_kernel
def _head_input(features: np.ndarray, r: int, c: int, patch: np.ndarray) -> None:
    """The 3 x 3 patch around cell (r, c) in the action head's weight order (channel, row, col),
    zero beyond the window's edge (the network's zero padding)."""
    channels, rows, cols = features.shape
    for ch in range(channels):
        for i in range(3):
            for j in range(3):
                rr, cc = r + i - 1, c + j - 1
                inside = 0 <= rr < rows and 0 <= cc < cols
                patch[ch * 9 + i * 3 + j] = features[ch, rr, cc] if inside else np.float32(0.0)


@inline_kernel
def _step_cost(costs: np.ndarray, r0: int, c0: int, r1: int, c1: int, cost_weight: float) -> float:
    """The A* expert's cost (no turn term) of the step (r0, c0) -> (r1, c1): step length times
    1 + cost_weight * c / 252 of the cell entered."""
    length = 1.4142135623730951 if r0 != r1 and c0 != c1 else 1.0
    return length * (1.0 + cost_weight * min(costs[r1, c1], 252) / 252.0)


@inline_kernel
def _line_cost(costs: np.ndarray, a: np.ndarray, b: np.ndarray, cost_weight: float) -> float:
    n = max(abs(b[0] - a[0]), abs(b[1] - a[1]))
    total, pr, pc = 0.0, a[0], a[1]
    for i in range(1, n + 1):
        r, c = _line_cell(a, b, i, n, 0), _line_cell(a, b, i, n, 1)
        total += _step_cost(costs, pr, pc, r, c, cost_weight)
        pr, pc = r, c
    return total


@kernel
def shortcut_kernel(costs: np.ndarray, cells: np.ndarray, cost_weight: float) -> np.ndarray:
    """Greedy string pulling (`planner.shortcut`): from each kept cell, the farthest later path
    cell whose straight line is traversable and costs no more, under the expert's step cost,
    than the path between them."""
    m = len(cells)
    along = np.zeros(m)
    for i in range(1, m):
        along[i] = along[i - 1] + _step_cost(
            costs, cells[i - 1, 0], cells[i - 1, 1], cells[i, 0], cells[i, 1], cost_weight
        )
    out = np.empty((m, 2), np.int64)
    out[0] = cells[0]
    k, i = 1, 0
    while i < m - 1:
        j = m - 1
        while j > i + 1 and not (
            line_traversable(costs, cells[i], cells[j])
            and _line_cost(costs, cells[i], cells[j], cost_weight) <= along[j] - along[i] + 1e-9
        ):
            j -= 1
        if j > i + 1:
            n = max(abs(cells[j, 0] - cells[i, 0]), abs(cells[j, 1] - cells[i, 1]))
            for t in range(1, n + 1):
                out[k, 0] = _line_cell(cells[i], cells[j], t, n, 0)
                out[k, 1] = _line_cell(cells[i], cells[j], t, n, 1)
                k += 1
        else:
            out[k] = cells[j]
            k += 1
        i = j
    return out[:k].copy()


@kernel
def join_points(points: np.ndarray) -> np.ndarray:
    """Fine cells (M, 2) through points (P, 2): straight 8-connected lines between consecutive
    points (`_line_cell`), with repeated cells dropped."""
    total = 1
    for p in range(len(points) - 1):
        total += max(abs(points[p + 1, 0] - points[p, 0]), abs(points[p + 1, 1] - points[p, 1]))
    out = np.empty((total, 2), np.int64)
    out[0] = points[0]
    k = 1
    for p in range(len(points) - 1):
        n = max(abs(points[p + 1, 0] - points[p, 0]), abs(points[p + 1, 1] - points[p, 1]))
        for i in range(1, n + 1):
            r, c = _line_cell(points[p], points[p + 1], i, n, 0), _line_cell(points[p], points[p + 1], i, n, 1)
            if r != out[k - 1, 0] or c != out[k - 1, 1]:
                out[k, 0], out[k, 1] = r, c
                k += 1
    return out[:k].copy()


@kernel
def block_max(data: np.ndarray, r0: int, c0: int, k: int, size: int, fill: int) -> np.ndarray:
    """(size, size) uint8: the maximum of each k x k block of `data` (rows, cols) starting at
    fine cell (r0 + i k, c0 + j k); fine cells off `data` count as `fill`."""
    rows, cols = data.shape
    out = np.empty((size, size), np.uint8)
    for i in range(size):
        top = r0 + i * k
        r_lo, r_hi = max(top, 0), min(top + k, rows)
        for j in range(size):
            left = c0 + j * k
            c_lo, c_hi = max(left, 0), min(left + k, cols)
            inside = max(r_hi - r_lo, 0) * max(c_hi - c_lo, 0)
            m = fill if inside < k * k else 0
            for r in range(r_lo, r_hi):
                for c in range(c_lo, c_hi):
                    m = max(m, data[r, c])
            out[i, j] = m
    return out
