"""Numba kernels of the cost-aware A* search (private; call through `AStarPlanner`).

Grids arrive padded with a one-cell blocked border and flattened, so neighbours are flat-index
offsets with no bounds checks. A state is a cell (`search_cells`) or a (cell, incoming direction)
pair, index ``cell * 8 + d`` (`search_headings`). `stamp[s]` is ``2 * gen`` once state s is open
and ``2 * gen + 1`` once closed in query number `gen`, so buffers are reused across queries
without clearing.

The open list is a binary heap ordered by f, ties broken toward larger g (deeper nodes), with lazy
deletion of stale entries. Its arrays live in the caller's workspace; growing them inside the
loop would cost 20% (the arrays could no longer be kept in registers), so a full heap ends the
query with STATUS_HEAP_FULL and the caller retries with a larger one.
"""

from __future__ import annotations

import numpy as np

from navlearn._jit import inline_kernel, kernel

SQRT2 = np.sqrt(2.0)
STATUS_OK = 0
STATUS_NO_PATH = 1
STATUS_TIMEOUT = 2
STATUS_HEAP_FULL = 3  # the caller grows the heap and runs the query again


@inline_kernel
def _before(fa, ga, fb, gb):
    """Heap order: smaller f first, then larger g."""
    return fa < fb or (fa == fb and ga > gb)


@inline_kernel
def _push(hf, hg, hn, size, f, g, node):
    """Push (f, g, node) onto a heap of `size` entries with room for one more."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if not _before(f, g, hf[p], hg[p]):
            break
        hf[i] = hf[p]
        hg[i] = hg[p]
        hn[i] = hn[p]
        i = p
    hf[i] = f
    hg[i] = g
    hn[i] = node


@inline_kernel
def _sift_last_from_top(hf, hg, hn, size):
    """After the top was taken: move entry `size` (the old last) down from the root."""
    f = hf[size]
    g = hg[size]
    node = hn[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _before(hf[c + 1], hg[c + 1], hf[c], hg[c]):
            c += 1
        if not _before(hf[c], hg[c], f, g):
            break
        hf[i] = hf[c]
        hg[i] = hg[c]
        hn[i] = hn[c]
        i = c
    hf[i] = f
    hg[i] = g
    hn[i] = node


@inline_kernel
def _octile(cell, width, goal_row, goal_col):
    """Octile distance [cells] from a flat padded cell to the goal."""
    r = cell // width
    dy = abs(goal_row - r)
    dx = abs(goal_col - (cell - r * width))
    return (dx + dy) + (SQRT2 - 2.0) * min(dx, dy)


@inline_kernel
def _euclid(cell, width, goal_row, goal_col):
    """Euclidean distance [cells] from a flat padded cell to the goal."""
    r = cell // width
    dy = goal_row - r
    dx = goal_col - (cell - r * width)
    return np.sqrt(dx * dx + dy * dy)


@inline_kernel
def _heuristic(cell, width, goal_row, goal_col, octile):
    """Octile or Euclidean distance [cells] from a flat padded cell to the goal."""
    if octile:
        return _octile(cell, width, goal_row, goal_col)
    return _euclid(cell, width, goal_row, goal_col)


@inline_kernel
def _goal_on_ray(cell, d, width, goal_row, goal_col, drow, dcol):
    """Whether the goal lies on the ray from `cell` in direction d (reachable with no turn)."""
    r = cell // width
    dy = goal_row - r
    dx = goal_col - (cell - r * width)
    sr = drow[d]
    sc = dcol[d]
    if sr == 0:
        return dy == 0 and dx * sc >= 0
    if sc == 0:
        return dx == 0 and dy * sr >= 0
    return dx * sc == dy * sr and dy * sr >= 0


@inline_kernel
def _open_sides(mult, cell, offsets, orth):
    """Fill orth[q] with whether the orthogonal neighbour in direction 2q (N, E, S, W) is free."""
    for q in range(4):
        orth[q] = mult[cell + offsets[2 * q]] >= 0.0


@inline_kernel
def _move_allowed(k, orth, corner_cutting):
    """Whether the corner rule allows move k, given the free orthogonal sides (`_open_sides`).
    The destination itself is checked by the caller."""
    if k % 2 == 0:
        return orth[k >> 1]
    a = orth[k >> 1]
    b = orth[((k + 1) % 8) >> 1]
    return (a or b) if corner_cutting else (a and b)


@kernel
def search_cells(mult, width, start, goal, octile, corner_cutting, max_expansions, g, parent, stamp, gen, hf, hg, hn):
    """A* over cells. mult: flat padded step multiplier for entering each cell (< 0: blocked).
    Returns (status, goal state, expansions)."""
    goal_row = goal // width
    goal_col = goal - goal_row * width
    offsets = np.array([width, width + 1, 1, 1 - width, -width, -width - 1, -1, width - 1])
    steps = np.array([1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2])
    is_open = 2 * gen
    is_closed = 2 * gen + 1
    orth = np.empty(4, np.bool_)
    g[start] = 0.0
    parent[start] = -1
    stamp[start] = is_open
    _push(hf, hg, hn, 0, _heuristic(start, width, goal_row, goal_col, octile), 0.0, start)
    size = 1
    expansions = 0
    while size > 0:
        g_cur = hg[0]
        cur = hn[0]
        size -= 1
        _sift_last_from_top(hf, hg, hn, size)
        if stamp[cur] == is_closed or g_cur > g[cur]:
            continue
        if cur == goal:
            return STATUS_OK, cur, expansions
        if max_expansions >= 0 and expansions >= max_expansions:
            return STATUS_TIMEOUT, -1, expansions
        stamp[cur] = is_closed
        expansions += 1
        if size + 8 > hf.shape[0]:
            return STATUS_HEAP_FULL, -1, expansions
        _open_sides(mult, cur, offsets, orth)
        for k in range(8):
            nxt = cur + offsets[k]
            m = mult[nxt]
            if m < 0.0 or not _move_allowed(k, orth, corner_cutting):
                continue
            st = stamp[nxt]
            if st == is_closed:
                continue
            g_new = g_cur + steps[k] * m
            if st == is_open and g_new >= g[nxt]:
                continue
            stamp[nxt] = is_open
            g[nxt] = g_new
            parent[nxt] = cur
            f = g_new + _heuristic(nxt, width, goal_row, goal_col, octile)
            _push(hf, hg, hn, size, f, g_new, nxt)
            size += 1
    return STATUS_NO_PATH, -1, expansions


@inline_kernel
def _dominated(g, stamp, is_open, cell, d, g_d, turn_weight):
    """Whether another heading e at `cell` has g_e + turn_weight * turns(e, d) <= g_d: then
    every continuation of (cell, d) is matched at no more cost from (cell, e)."""
    base = cell * 8
    for e in range(8):
        if e == d or stamp[base + e] < is_open:
            continue
        t = abs(e - d)
        t = min(t, 8 - t)
        if g[base + e] + turn_weight * t <= g_d:
            return True
    return False


@kernel
def search_headings(
    mult, width, start, goal, octile, corner_cutting, max_expansions, turn_weight, g, parent, stamp, gen, hf, hg, hn
):
    """A* over (cell, incoming direction) states with the exact turning penalty
    turn_weight * (45-degree units between successive moves); the first move is free.
    Dominated states (see `_dominated`) are pruned, which keeps optimality. The heuristic adds
    turn_weight when the goal is off the current heading's ray (at least one turn remains),
    which stays consistent. Returns (status, goal state, expansions)."""
    goal_row = goal // width
    goal_col = goal - goal_row * width
    offsets = np.array([width, width + 1, 1, 1 - width, -width, -width - 1, -1, width - 1])
    drow = np.array([1, 1, 0, -1, -1, -1, 0, 1])
    dcol = np.array([0, 1, 1, 1, 0, -1, -1, -1])
    steps = np.array([1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2])
    is_open = 2 * gen
    is_closed = 2 * gen + 1
    orth = np.empty(4, np.bool_)
    h0 = _heuristic(start, width, goal_row, goal_col, octile)
    size = 0
    for d in range(8):
        s = start * 8 + d
        g[s] = 0.0
        parent[s] = -1
        stamp[s] = is_open
        _push(hf, hg, hn, size, h0, 0.0, s)
        size += 1
    expansions = 0
    while size > 0:
        g_cur = hg[0]
        cur = hn[0]
        size -= 1
        _sift_last_from_top(hf, hg, hn, size)
        if stamp[cur] == is_closed or g_cur > g[cur]:
            continue
        cell = cur >> 3
        d = cur & 7
        if cell == goal:
            return STATUS_OK, cur, expansions
        if _dominated(g, stamp, is_open, cell, d, g_cur, turn_weight):
            continue
        if max_expansions >= 0 and expansions >= max_expansions:
            return STATUS_TIMEOUT, -1, expansions
        stamp[cur] = is_closed
        expansions += 1
        if size + 8 > hf.shape[0]:
            return STATUS_HEAP_FULL, -1, expansions
        _open_sides(mult, cell, offsets, orth)
        for k in range(8):
            ncell = cell + offsets[k]
            m = mult[ncell]
            if m < 0.0 or not _move_allowed(k, orth, corner_cutting):
                continue
            nxt = ncell * 8 + k
            st = stamp[nxt]
            if st == is_closed:
                continue
            t = abs(k - d)
            t = min(t, 8 - t)
            g_new = g_cur + steps[k] * m + turn_weight * t
            if st == is_open and g_new >= g[nxt]:
                continue
            if _dominated(g, stamp, is_open, ncell, k, g_new, turn_weight):
                continue
            stamp[nxt] = is_open
            g[nxt] = g_new
            parent[nxt] = cur
            h = _heuristic(ncell, width, goal_row, goal_col, octile)
            if ncell != goal and not _goal_on_ray(ncell, k, width, goal_row, goal_col, drow, dcol):
                h += turn_weight
            _push(hf, hg, hn, size, g_new + h, g_new, nxt)
            size += 1
    return STATUS_NO_PATH, -1, expansions


@kernel
def trace_path(parent, goal_state, stride):
    """Follow parents from `goal_state` back to the start; returns flat padded cells, start first.
    `stride` is 1 for cell states and 8 for (cell, heading) states."""
    n = 0
    s = goal_state
    while s >= 0:
        n += 1
        s = parent[s]
    out = np.empty(n, np.int64)
    s = goal_state
    i = n - 1
    while s >= 0:
        out[i] = s // stride
        i -= 1
        s = parent[s]
    return out
