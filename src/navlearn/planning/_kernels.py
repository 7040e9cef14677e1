"""Numba kernels of the cost-aware A* search (private; call through `AStarPlanner`).

Inputs are prepared once per costmap (`move_masks`): the grid of Nav2 costs padded with a
blocked border and flattened (`codes`, one byte per cell), and an 8-bit mask per cell of the
moves that the destination and the corner rule allow. `step_costs[diagonal, code]` is the cost of
a straight (0) or diagonal (1) step into a cell of that code: a 4 KB table in L1 instead of an
8-byte multiplier per cell (a third less memory traffic per cell, -5 to -10% time), the same
float64 values. A state is a cell (`search_cells`) or a
(cell, incoming direction) pair, index ``cell * 8 + d`` (`search_headings`).

Buffers live in the caller's workspace and are reused across queries: `g` is all inf between
queries; each query lists the states it touches and resets only those before returning.
`parent` holds one byte per state (a direction, see `trace_path`), a quarter of an index's
memory traffic. No closed list is kept: the heuristics are consistent, so an expanded state is
never improved again (a float-rounding improvement would only re-expand it, still correctly).

The open list is a 4-ary heap of (key, state) (measured 25-30% faster than a binary heap here: half
the depth, and the four children share a cache line; 2- and 8-ary measured slower again). The key is
``f - TIE_BREAK * g``: among equal f it serves the deeper state first (the classic tie-break that
keeps A* from flooding plateaus of equal f), at the price of one comparison per heap step instead
of two (a separate (f, g) comparison cost a third of the search time). Ordering by this key is
weighted A* with weight 1 / (1 - TIE_BREAK) on the heuristic, so a returned cost is at most
(1 + 1.5e-11) times the optimum: below the rounding of the costs themselves.

`search_cells` keeps one heap entry per state (decrease-key: `pos` holds each state's heap slot,
-1 outside the heap, and is all -1 between queries), so no stale entry is ever popped (a third of
the pops of a lazy heap here, -15% time).
`search_headings` keeps lazy deletion (a state is re-pushed when improved, a popped entry whose
key exceeds the key recomputed from the state's current g is stale): there a state has few
predecessors, stale pops are rare, and the slot bookkeeping measured 20% slower. Growing a heap
inside the loop would cost ~20% (its arrays could no longer stay in registers), so a full heap ends
the query with STATUS_HEAP_FULL and the caller retries with a larger one (both searches). Heap
slots past the heap's end hold +inf, so the smallest of four children is found without branches.

In `search_cells` an expanded state is not popped before its successors are pushed: its slot at the
top becomes a hole (key -inf, so no sift-up passes it), the successor of smallest key among those
new to the heap takes the top and sifts down, the others sift up from the end. Moving toward the
goal over equal costs that successor has the smallest key of all and stays at the top; a pop first
would sift the last entry down the whole depth and the successor back up it (1.24-1.48x faster side
by side, BENCHMARKS.md). Entries of exactly equal key may then leave the heap in another order, so
an equal-cost path may differ. `search_headings` keeps the pop first: the same change gained only
3-12% there, and its paths are what the closed loop drives (the recorded runs of `tests/regression`
would change by such ties).
"""

from __future__ import annotations

import numpy as np

from navlearn._jit import inline_kernel, kernel

SQRT2 = np.sqrt(2.0)
STATUS_OK = 0
STATUS_NO_PATH = 1
STATUS_TIMEOUT = 2
STATUS_HEAP_FULL = 3  # the caller grows the heap and runs the query again
STATUS_CANCELED = 4  # `stop[0]` was set by another thread

#: Expansions between two reads of the cancel flag `stop` (a power of 2: a mask test).
STOP_EVERY = 1024

#: Weight of g in the heap key f - TIE_BREAK * g (2**-36).
TIE_BREAK = 2.0**-36

#: `parent` entry of a start state.
NO_PARENT = 255

#: (d_row, d_col) of the 8 directions, N NE E SE S SW W NW (rows grow with y).
DROW = np.array([1, 1, 0, -1, -1, -1, 0, 1], np.int64)
DCOL = np.array([0, 1, 1, 1, 0, -1, -1, -1], np.int64)


@kernel
def move_masks(passable, corner_cutting):
    """Per cell of a padded bool grid, a uint8 mask whose bit k allows the move in direction k
    (`DROW`, `DCOL`): the destination is passable and, for a diagonal, both orthogonal neighbours
    are (one is enough with `corner_cutting`). Border cells get 0. Flat (rows * cols,); once per
    costmap."""
    rows, cols = passable.shape
    masks = np.zeros(rows * cols, np.uint8)
    for r in range(1, rows - 1):
        for c in range(1, cols - 1):
            n, e, s, w = passable[r + 1, c], passable[r, c + 1], passable[r - 1, c], passable[r, c - 1]
            ne, se, sw, nw = n and e, s and e, s and w, n and w
            if corner_cutting:
                ne, se, sw, nw = n or e, s or e, s or w, n or w
            mask = (
                n
                | (passable[r + 1, c + 1] and ne) << 1
                | e << 2
                | (passable[r - 1, c + 1] and se) << 3
                | s << 4
                | (passable[r - 1, c - 1] and sw) << 5
                | w << 6
                | (passable[r + 1, c - 1] and nw) << 7
            )
            masks[r * cols + c] = mask
    return masks


@inline_kernel
def _key(g, h):
    """Heap key of a state with cost-to-come g and heuristic h."""
    return g + h - TIE_BREAK * g


@inline_kernel
def _push(hk, hn, size, key, node):
    """Push (key, node) onto a 4-ary heap of `size` entries with room for one more."""
    i = size
    while i > 0:
        p = (i - 1) >> 2
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        hn[i] = hn[p]
        i = p
    hk[i] = key
    hn[i] = node


@inline_kernel
def _min_child(hk, c):
    """Slot and key of the smallest of the four heap entries c..c+3 (slots past the heap's end
    hold +inf), by arithmetic instead of branches (a mispredicted branch per level cost more)."""
    k0 = hk[c]
    k1 = hk[c + 1]
    k2 = hk[c + 2]
    k3 = hk[c + 3]
    i01 = c + np.int64(k1 < k0)
    m01 = min(k0, k1)
    i23 = c + 2 + np.int64(k3 < k2)
    m23 = min(k2, k3)
    b = np.int64(m23 < m01)
    return i01 + b * (i23 - i01), min(m01, m23)


@inline_kernel
def _sift_last_from_top(hk, hn, size):
    """After the top was taken: move entry `size` (the old last) down from the root. Slots from
    `size` on hold +inf (kept so here)."""
    key = hk[size]
    node = hn[size]
    hk[size] = np.inf
    if size == 0:
        return
    i = 0
    while True:
        c = 4 * i + 1
        if c >= size:
            break
        best, best_key = _min_child(hk, c)
        if best_key >= key:
            break
        hk[i] = best_key
        hn[i] = hn[best]
        i = best
    hk[i] = key
    hn[i] = node


@inline_kernel
def _sift_up(hk, hn, pos, i, key, node):
    """Place (key, node) at slot i of a 4-ary heap or above it, recording every moved entry's
    slot in `pos` (a decrease-key heap: one entry per state)."""
    while i > 0:
        p = (i - 1) >> 2
        pk = hk[p]
        if pk <= key:
            break
        q = hn[p]
        hk[i] = pk
        hn[i] = q
        pos[q] = i
        i = p
    hk[i] = key
    hn[i] = node
    pos[node] = i


@inline_kernel
def _sift_down(hk, hn, pos, size, i, key, node):
    """Place (key, node) at slot i of a 4-ary heap of `size` entries or below it (slots from
    `size` on hold +inf), recording every moved entry's slot in `pos`."""
    while True:
        c = 4 * i + 1
        if c >= size:
            break
        best, best_key = _min_child(hk, c)
        if best_key >= key:
            break
        q = hn[best]
        hk[i] = best_key
        hn[i] = q
        pos[q] = i
        i = best
    hk[i] = key
    hn[i] = node
    pos[node] = i


@inline_kernel
def _drop_top(hk, hn, pos, size):
    """Remove the top of a heap of `size` >= 1 entries (its `pos` already -1): the last entry
    moves down from the root, its slot becomes +inf. Returns the new size."""
    size -= 1
    key = hk[size]
    node = hn[size]
    hk[size] = np.inf
    if size > 0:
        _sift_down(hk, hn, pos, size, 0, key, node)
    return size


@inline_kernel
def _heuristic(dx, dy, octile):
    """Octile or Euclidean distance [cells] for offsets |dx|, |dy| [cells]."""
    if octile:
        return (dx + dy) + (SQRT2 - 2.0) * min(dx, dy)
    return np.sqrt(dx * dx + dy * dy)


@inline_kernel
def _goal_on_ray(dx, dy, d):
    """Whether the goal, at signed offset (dx cols, dy rows), lies on the ray of direction d."""
    sr = DROW[d]
    sc = DCOL[d]
    if sr == 0:
        return dy == 0 and dx * sc >= 0
    if sc == 0:
        return dx == 0 and dy * sr >= 0
    return dx * sc == dy * sr and dy * sr >= 0


@inline_kernel
def _reset(g, touched, n_touched):
    """Restore g to inf on every state this query touched."""
    for i in range(n_touched):
        g[touched[i]] = np.inf


@inline_kernel
def _next_check(expansions, max_expansions):
    """The expansion count at which a search next reads its cancel flag and its budget, from a
    read at `expansions` (a multiple of STOP_EVERY, below `max_expansions` unless that is -1,
    none): STOP_EVERY later, or at `max_expansions` if that comes first."""
    at = expansions + STOP_EVERY
    return min(at, max_expansions) if max_expansions >= 0 else at


@kernel
def search_cells(
    codes, step_costs, moves, width, start, goal, octile, max_expansions, g, parent, touched, pos, hk, hn, stop
):
    """A* over cells of the padded grid; heap slots past its end hold +inf (and all do between
    queries); it stops (STATUS_CANCELED) within `STOP_EVERY` expansions of another thread setting
    `stop[0]` (uint8 (1,)). Returns (status, goal state, cost, expansions)."""
    goal_row = goal // width
    goal_col = goal - goal_row * width
    offsets = DROW * width + DCOL
    g[start] = 0.0
    parent[start] = NO_PARENT
    touched[0] = start
    n_touched = 1
    r0 = start // width
    h0 = _heuristic(abs(goal_col - (start - r0 * width)), abs(goal_row - r0), octile)
    _sift_up(hk, hn, pos, 0, _key(0.0, h0), start)
    size = 1
    expansions = 0
    status = STATUS_NO_PATH
    end = -1
    cost = np.inf
    new_keys = np.empty(8)  # successors new to the heap, pushed after the expansion
    check_at = 0
    new_nodes = np.empty(8, np.int64)
    while size > 0:
        cur = hn[0]
        if cur == goal:
            status, end, cost = STATUS_OK, goal, g[goal]
            break
        if expansions >= check_at:  # one comparison per expansion for both ends (`_next_check`)
            if expansions == max_expansions:
                status = STATUS_TIMEOUT
                break
            if stop[0] != 0:
                status = STATUS_CANCELED
                break
            check_at = _next_check(expansions, max_expansions)
        if size + 8 > hk.shape[0]:
            status = STATUS_HEAP_FULL
            break
        pos[cur] = -1
        hk[0] = -np.inf  # the hole (module docstring)
        expansions += 1
        g_cur = g[cur]
        row = cur // width
        col = cur - row * width
        m = moves[cur]
        n_new = 0
        best = 0
        for k in range(8):
            if not (m >> k) & 1:
                continue
            nxt = cur + offsets[k]
            g_new = g_cur + step_costs[k & 1, codes[nxt]]
            g_old = g[nxt]
            if g_new >= g_old:
                continue
            if g_old == np.inf:
                touched[n_touched] = nxt
                n_touched += 1
            g[nxt] = g_new
            parent[nxt] = k
            key = _key(g_new, _heuristic(abs(goal_col - col - DCOL[k]), abs(goal_row - row - DROW[k]), octile))
            p = pos[nxt]
            if p >= 0:
                _sift_up(hk, hn, pos, p, key, nxt)
            else:
                new_keys[n_new] = key
                new_nodes[n_new] = nxt
                if n_new == 0 or key < new_keys[best]:
                    best = n_new
                n_new += 1
        if n_new == 0:
            size = _drop_top(hk, hn, pos, size)
        else:
            _sift_down(hk, hn, pos, size, 0, new_keys[best], new_nodes[best])
            for j in range(n_new):
                if j != best:
                    _sift_up(hk, hn, pos, size, new_keys[j], new_nodes[j])
                    size += 1
    _reset(g, touched, n_touched)
    for i in range(size):
        pos[hn[i]] = -1
        hk[i] = np.inf
    return status, end, cost, expansions


@inline_kernel
def _heading_heuristic(dx, dy, d, octile, turn_weight):
    """Heuristic of a (cell, heading d) state with the goal at signed offset (dx cols, dy rows):
    the distance, plus one turn when the goal is off the heading's ray."""
    h = _heuristic(abs(dx), abs(dy), octile)
    if (dx != 0 or dy != 0) and not _goal_on_ray(dx, dy, d):
        h += turn_weight
    return h


@inline_kernel
def _dominated(g, cell, d, g_d, turn_cost):
    """Whether another heading e at `cell` has g_e + turn_weight * turns(e, d) <= g_d: then
    every continuation of (cell, d) is matched at no more cost from (cell, e). `turn_cost[d, e]`
    is turn_weight * turns(e, d), +inf for e = d; the 8 headings are checked without branches."""
    base = cell * 8
    best = np.inf
    for e in range(8):
        best = min(best, g[base + e] + turn_cost[d, e])
    return best <= g_d


@kernel
def turn_costs(turn_weight):
    """(8, 8) table: turn_weight * turns(d, e) in 45-degree units, +inf on the diagonal."""
    out = np.empty((8, 8))
    for d in range(8):
        for e in range(8):
            t = abs(e - d)
            out[d, e] = np.inf if t == 0 else turn_weight * min(t, 8 - t)
    return out


@kernel
def search_headings(
    codes, step_costs, moves, width, start, goal, octile, max_expansions, turn_weight, g, parent, touched, hk, hn, stop
):
    """A* over (cell, incoming direction) states with the exact turning penalty
    turn_weight * (45-degree units between successive moves); the first move is free (the start
    has all 8 headings at g = 0). Dominated states (see `_dominated`) are pruned, which keeps
    optimality. Turns of 135 or 180 degrees are never tried: such a path is strictly improved by
    the direct orthogonal move from the cell before the turn to the cell after it (shorter, and no
    more turning, by the triangle inequality of turns), so no optimal path has one; the start's 8
    headings cover every first move. The heuristic adds turn_weight when the goal is off the current heading's ray
    (at least one turn remains), which stays consistent. `stop` as for `search_cells`.
    Returns (status, goal state, cost, expansions)."""
    goal_row = goal // width
    goal_col = goal - goal_row * width
    offsets = DROW * width + DCOL
    turn_cost = turn_costs(turn_weight)
    r0 = start // width
    dx0 = goal_col - (start - r0 * width)
    dy0 = goal_row - r0
    size = 0
    n_touched = 0
    for d in range(8):
        s = start * 8 + d
        g[s] = 0.0
        parent[s] = NO_PARENT
        touched[n_touched] = s
        n_touched += 1
        _push(hk, hn, size, _key(0.0, _heading_heuristic(dx0, dy0, d, octile, turn_weight)), s)
        size += 1
    expansions = 0
    check_at = 0
    status = STATUS_NO_PATH
    end = -1
    cost = np.inf
    while size > 0:
        key = hk[0]
        cur = hn[0]
        size -= 1
        _sift_last_from_top(hk, hn, size)
        g_cur = g[cur]
        cell = cur >> 3
        d = cur & 7
        row = cell // width
        col = cell - row * width
        if key > _key(g_cur, _heading_heuristic(goal_col - col, goal_row - row, d, octile, turn_weight)):
            continue  # stale: the state was reached more cheaply since
        if cell == goal:
            status, end, cost = STATUS_OK, cur, g_cur
            break
        if _dominated(g, cell, d, g_cur, turn_cost):
            continue
        if expansions >= check_at:
            if expansions == max_expansions:
                status = STATUS_TIMEOUT
                break
            if stop[0] != 0:
                status = STATUS_CANCELED
                break
            check_at = _next_check(expansions, max_expansions)
        if size + 8 > hk.shape[0]:
            status = STATUS_HEAP_FULL
            break
        expansions += 1
        m = moves[cell]
        for turn in range(-2, 3):
            k = (d + turn) & 7
            if not (m >> k) & 1:
                continue
            ncell = cell + offsets[k]
            nxt = ncell * 8 + k
            t = abs(turn)
            g_new = g_cur + step_costs[k & 1, codes[ncell]] + turn_weight * t
            g_old = g[nxt]
            if g_new >= g_old or _dominated(g, ncell, k, g_new, turn_cost):
                continue
            if g_old == np.inf:
                touched[n_touched] = nxt
                n_touched += 1
            g[nxt] = g_new
            parent[nxt] = d
            h = _heading_heuristic(goal_col - col - DCOL[k], goal_row - row - DROW[k], k, octile, turn_weight)
            _push(hk, hn, size, _key(g_new, h), nxt)
            size += 1
    _reset(g, touched, n_touched)
    hk[:size] = np.inf
    return status, end, cost, expansions


@kernel
def trace_path(parent, goal_state, width, headings, resolution, origin_x, origin_y):
    """The path to `goal_state`: (N, 2) (row, col) cells of the unpadded grid, start first, the
    (N, 2) world xy [m] of their centres for a grid of the given resolution [m] and origin
    corner [m] with yaw 0, and the length [cells]. `parent[state]` is the move direction that
    reached a cell state, or the previous heading of a (cell, heading) state (whose own heading
    gives the move); NO_PARENT at the start."""
    offsets = DROW * width + DCOL
    cells = np.empty(64, np.int64)
    n = 0
    diagonals = 0
    s = goal_state
    while True:
        if n == cells.shape[0]:
            bigger = np.empty(2 * n, np.int64)
            bigger[:n] = cells
            cells = bigger
        cell = s >> 3 if headings else s
        cells[n] = cell
        n += 1
        p = parent[s]
        if p == NO_PARENT:
            break
        move = s & 7 if headings else p
        diagonals += move & 1
        prev = cell - offsets[move]
        s = prev * 8 + p if headings else prev
    out = np.empty((n, 2), np.int64)
    xy = np.empty((n, 2), np.float64)
    for i in range(n):
        c = cells[n - 1 - i]
        row = c // width
        out[i, 0] = row - 1
        out[i, 1] = c - row * width - 1
        xy[i, 0] = (out[i, 1] + 0.5) * resolution + origin_x
        xy[i, 1] = (out[i, 0] + 0.5) * resolution + origin_y
    return out, xy, (n - 1 - diagonals) + SQRT2 * diagonals
