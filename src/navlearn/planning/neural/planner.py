"""`NeuralPlanner`: the paper's autoregressive rollout with invalid-move masking (torch).

From the start's coarse cell the network gives 8 logits; moves that leave the window, enter a
cell that is not traversable (or unknown), cut a corner or revisit a cell are masked; the best
remaining move is taken, except that a valid move onto the goal is always taken. The rollout
stops at the goal's coarse cell (success), when no move is left (NO_PATH) or after `horizon`
steps (TIMEOUT). Beyond the paper, `backtrack` lets the rollout take up to that many steps back
out of dead ends (depth-first, the network's ranking deciding the order) before it gives up, and
`tries` > 1 retries a failed rollout on the window turned or mirrored (the network is not exactly
equivariant, so another symmetry often succeeds where one failed). `NeuralPlanner` defaults to
backtrack `DEFAULT_BACKTRACK` (32; 8 before issue 15's second round, whose validation maps and
episodes chose 32: never worse, up to 1 point better) and tries 4; backtrack 0 and tries 1 is
the paper's rollout (`rollout` alone, as the training's validation uses it). The window's side
S starts at the model's (`EncodingConfig.size`); when block-max resampling closes every coarse
route between start and goal (a narrow door at a large k; a 4-connected flood fill tells), the
planner re-encodes at 2S, 3S, 4S, 6S ... 16S (`SIZE_MULTIPLES`, up to `max_size`), where k is
smaller (the fast variant is fully convolutional). With `escalate` (default: on unless the
rollout is the paper's, tries 1 and backtrack 0), a failed rollout is retried coarse-to-fine on
every larger connected side, then on windows widened by half the start-goal extent and by the
extent (at least `WIDE_MIN_M`) on every side, then on the whole map, each coarse to fine (routes
that leave the start-goal box): the failures on real maps were dead ends taken at a coarse k and
routes leaving the window (benchmarks/neural_failures.py), and on large maps windows whose
resampling closed every route (issue 15's eighth round). With `search` (the same
default as `escalate`, fast variant only), a rollout that fails in a window is followed there by
a best-first search over its coarse cells ordered by the network's own move probabilities
(`_kernels.policy_search`, the sum of -log p along a path; no cost model, no distance
heuristic), on the encoder pass the rollout used: it may expand every cell of the window, so a
connected window always gives a coarse path (issue 15: the rollouts that swept a room until the
horizon, or backed out of too deep a dead end). On every window, a start
or goal coarse cell whose block is not fully traversable is opened (`open_ends`): the expert's
episodes never start or end on a blocked coarse cell. A success maps back to a fine path through
traversable blocks (`encoding.to_fine_path`), so it never crosses an occupied cell. With
`fallback` the A* expert answers when the rollout fails, and `PlanResult.message` says so. The
fine path is then shortened by string pulling over traversable straight lines that cost no more
under the expert's step cost (`shortcut`): block-centre paths at k > 1 zigzag. With `refine`
(off by default), a path from a window with k > 1 that is longer than `REFINE_RATIO` times the
start-goal straight line is planned again on the next larger side (finer cells), and the one
the expert's cost (`AStarConfig.path_cost`) prefers is kept: block-max resampling closes gaps
narrower than 2k - 1 fine cells, and the network, imitating the expert on the coarse grid,
detours around them (issue 15: such closures held 94 % of the length excess on the validation maps).
It is off by default because it harms the closed loop: on the demo's obstacle scenario the
finer plan leads the robot into a narrow gap that the lidar-updated costmap then closes, and the
neural planner's runs reach the goal less often (BENCHMARKS.md, issue 15's fourth round).
With `bidirectional` (off by default), the planner also plans from the goal to the start and
keeps, of the two paths, the one the expert's cost prefers (reversed to run from the start): the
network's route choice is greedy from its own end, and most of the length excess on real maps is
whole detours (issue 15's sixth round); it doubles the planning time.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from navlearn.errors import ConfigError
from navlearn.maps import Costmap, GridMap
from navlearn.maps.costmap import costs_of
from navlearn.maps.grid import as_point
from navlearn.planning.astar import AStarPlanner
from navlearn.planning.base import DIRECTIONS, CancelToken, PlanResult, PlanStatus, QueryCancelled, path_length_cells
from navlearn.planning.neural import DEFAULT_BACKTRACK, DEFAULT_MAX_SIZE, DEFAULT_TRIES, check_window_side
from navlearn.planning.neural._kernels import NO_PATH, OK, TIMEOUT, fast_rollout, policy_search, shortcut_kernel
from navlearn.planning.neural.augment import INVERSE, transform_array, transform_cells
from navlearn.planning.neural.deploy import OnnxFastNet
from navlearn.planning.neural.encoding import (
    EncodingConfig,
    Window,
    coarse_costs,
    encode,
    make_window,
    map_window,
    static_channels,
    to_fine_path,
)
from navlearn.planning.neural.model import NO_MOVE, FastNet, PaperNet, load_model

FALLBACK_MESSAGE = "neural rollout failed; A* fallback"
BACKENDS = ("auto", "torch", "onnx")
SEARCH_NEEDS_FAST = "the policy search needs the fast variant (the paper variant runs the network per step)"
REFINE_RATIO = 1.5
"""Path length / start-goal straight line above which a k > 1 window's path is planned again on
the next larger side (`refine`); chosen on the validation maps (BENCHMARKS.md)."""
WIDE_MIN_M = 5.0
"""Least widening [m] of the last window tried on a failure (with escalation)."""
FOUR_CONNECTED = ndimage.generate_binary_structure(2, 1)
"""`ndimage.label`'s default structure, built once (rebuilt per call it took ~0.03 ms of a query)."""
SIZE_MULTIPLES = (1, 2, 3, 4, 6, 8, 12, 16)
"""Window sides tried, in multiples of the model's S, up to the planner's `max_size`."""
TRY_ORDER = (0, 5, 2, 7, 1, 4, 3, 6)
"""Symmetries (`augment.transform_array`) tried in turn with `tries` > 1: identity first, then
alternating reflections and rotations."""


Prepared = tuple[Window, NDArray[np.uint8], NDArray[np.int64], NDArray[np.int64]]
"""A window to roll out on: the window, its coarse grid (start and goal opened: `open_ends`), and
the start's and goal's coarse cells."""
WindowKind = Callable[[int], Window]
"""A kind of window (the start-goal box, a widening of it, the whole map): its window of a side."""


def shipped_model_path() -> Path:
    """The trained fast-variant checkpoint shipped in the package (model card beside it)."""
    from importlib.resources import files

    return Path(str(files("navlearn") / "data" / "models" / "neural_global.pt"))


@dataclass(frozen=True)
class RolloutResult:
    """A coarse rollout: cells (N, 2) from the start cell, whether it reached the goal, and how
    many dead ends it backed out of."""

    cells: NDArray[np.int64]
    status: PlanStatus
    backtracks: int = 0


def valid_moves(blocked: NDArray[np.bool_], cell: NDArray[np.int64], visited: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Mask (8,) of the moves from `cell` that stay inside, enter a traversable unvisited cell and
    do not cut a corner (both orthogonal neighbours of a diagonal move traversable)."""
    s = blocked.shape[0]
    ok = np.zeros(8, bool)
    for k, (dr, dc) in enumerate(DIRECTIONS):
        r, c = cell[0] + dr, cell[1] + dc
        if not (0 <= r < s and 0 <= c < s) or blocked[r, c] or visited[r, c]:
            continue
        if dr and dc and (blocked[cell[0] + dr, cell[1]] or blocked[cell[0], cell[1] + dc]):
            continue
        ok[k] = True
    return ok


@torch.no_grad()
def rollout(
    model: PaperNet | FastNet | OnnxFastNet,
    static: NDArray[np.float32],
    start: NDArray[np.int64],
    goal: NDArray[np.int64],
    horizon: int,
    device: str = "cpu",
    backtrack: int = 0,
    search: bool = False,
) -> RolloutResult:
    """Masked greedy rollout on one window (see the module docstring). With `backtrack` > 0, a
    dead end (no valid move) is backed out of, up to that many times: the rollout steps back one
    cell, the dead-end cell stays visited, and the next-best move is taken there; the path is
    the cells kept. `horizon` bounds forward and backward steps together. The fast variant runs
    the encoder once, then the whole loop in one numba kernel (`_kernels.fast_rollout`); the
    paper variant runs the network at every step (`rollout_loop`). With `search` (fast variant
    only), a failed rollout is followed by the policy-guided search of `_kernels.policy_search`
    on the same features (no second encoder pass), which may expand every cell of the window:
    it finds a coarse path whenever one exists."""
    start, goal = np.asarray(start, dtype=np.int64), np.asarray(goal, dtype=np.int64)
    blocked = static[0] > 0
    blocked[goal[0], goal[1]] = False  # the goal's fine cell is traversable even if its block is not
    if isinstance(model, FastNet | OnnxFastNet):
        features, w1, b1, w2, b2, e = model.rollout_arrays(static, encode(static, start, goal)[4])
        cells, code, backtracks = fast_rollout(features, w1, b1, w2, b2, e, blocked, start, goal, horizon, backtrack)
        if search and code != OK:
            cells, code, _ = policy_search(features, w1, b1, w2, b2, e, blocked, start, goal, blocked.size)
        return RolloutResult(cells, _STATUS[code], backtracks)
    if search:
        raise ConfigError(SEARCH_NEEDS_FAST)

    def logits(cell: NDArray[np.int64], entered: int) -> NDArray[np.float32]:
        x = torch.from_numpy(encode(static, cell, goal)[None]).to(device)  # the paper's input: no heading
        return model(x)[0][0].float().cpu().numpy()

    return rollout_loop(logits, blocked, start, goal, horizon, backtrack)


_STATUS = {OK: PlanStatus.OK, NO_PATH: PlanStatus.NO_PATH, TIMEOUT: PlanStatus.TIMEOUT}


def rollout_loop(
    logits: Callable[[NDArray[np.int64], int], NDArray[np.float32]],
    blocked: NDArray[np.bool_],
    start: NDArray[np.int64],
    goal: NDArray[np.int64],
    horizon: int,
    backtrack: int = 0,
) -> RolloutResult:
    """The rollout of `rollout` in Python, with the network behind `logits(cell, entered) -> (8,)`
    (`entered`: the move into the cell, `NO_MOVE` at the start)."""
    visited = np.zeros(blocked.shape, bool)
    stack, entered = [start.copy()], [NO_MOVE]
    visited[start[0], start[1]] = True
    backtracks = 0
    for _ in range(horizon):
        cell = stack[-1]
        if tuple(cell) == tuple(goal):
            return RolloutResult(np.array(stack), PlanStatus.OK, backtracks)
        mask = valid_moves(blocked, cell, visited)
        if not mask.any():
            if backtracks >= backtrack or len(stack) == 1:
                return RolloutResult(np.array(stack), PlanStatus.NO_PATH, backtracks)
            stack.pop()
            entered.pop()
            backtracks += 1
            continue
        to_goal = np.flatnonzero((goal - cell == DIRECTIONS).all(axis=1) & mask)
        move = int(to_goal[0]) if len(to_goal) else int(np.argmax(np.where(mask, logits(cell, entered[-1]), -np.inf)))
        step = cell + DIRECTIONS[move]
        visited[step[0], step[1]] = True
        stack.append(step)
        entered.append(move)
    status = PlanStatus.OK if tuple(stack[-1]) == tuple(goal) else PlanStatus.TIMEOUT
    return RolloutResult(np.array(stack), status, backtracks)


def _connected(coarse: NDArray[np.uint8], start: NDArray[np.int64], goal: NDArray[np.int64]) -> bool:
    """Whether start and goal lie in one 4-connected region of traversable coarse cells (the
    rollout's moves, with no corner cutting, connect exactly these)."""
    free = coarse < 253
    free[start[0], start[1]] = free[goal[0], goal[1]] = True
    labels, _ = ndimage.label(free, FOUR_CONNECTED)
    return bool(labels[start[0], start[1]] == labels[goal[0], goal[1]])


def _routable(window: Window, coarse: NDArray[np.uint8], start: NDArray[np.int64], goal: NDArray[np.int64]) -> bool:
    """Whether a prepared window (`NeuralPlanner._prepared_window`) can hold a route: exact
    (k = 1) or with start and goal `_connected` on its coarse grid."""
    return window.k == 1 or _connected(coarse, start, goal)


def open_ends(
    costs: NDArray[np.uint8], window: Window, coarse: NDArray[np.uint8], cells: NDArray[np.int64]
) -> NDArray[np.uint8]:
    """The coarse grid with each of `cells` (coarse start and goal, (N, 2)) whose block is not
    fully traversable given the largest cost of that block's traversable fine cells instead: the
    expert's episodes never start or end on a blocked coarse cell, so the network never saw one.
    `costs`: the fine Nav2 costs; each block must hold a traversable fine cell (start, goal)."""
    out = coarse.copy()
    k = window.k
    for i, j in np.asarray(cells, dtype=np.int64).reshape(-1, 2):
        if out[i, j] < 253:
            continue
        r, c = window.r0 + i * k, window.c0 + j * k
        block = costs[max(r, 0) : max(r + k, 0), max(c, 0) : max(c + k, 0)]
        out[i, j] = block[block < 253].max()
    return out


def _traversable(costs: NDArray[np.uint8], cells: NDArray[np.int64]) -> bool:
    """All cells traversable (< 253) and no diagonal step cuts a non-traversable corner."""
    if (costs[cells[:, 0], cells[:, 1]] >= 253).any():
        return False
    a, b = cells[:-1], cells[1:]
    diagonal = (a[:, 0] != b[:, 0]) & (a[:, 1] != b[:, 1])
    return not ((costs[b[diagonal, 0], a[diagonal, 1]] >= 253) | (costs[a[diagonal, 0], b[diagonal, 1]] >= 253)).any()


def shortcut(costs: NDArray[np.uint8], cells: NDArray[np.int64], cost_weight: float = 3.0) -> NDArray[np.int64]:
    """Greedy string pulling: from each kept cell, jump to the farthest later path cell whose
    straight line is traversable with no cut corner (`_traversable`) and no costlier under the
    expert's step cost (`cost_weight`, as `AStarConfig`; 0: pure length), so the shortened path
    keeps the expert's distance from obstacles. Never costlier, still safe."""
    return shortcut_kernel(costs, np.ascontiguousarray(cells, dtype=np.int64), float(cost_weight))


MAX_BACKTRACK = 1_000_000
"""The most steps a rollout may take back (a 1024-side window has about 10^6 cells)."""


class NeuralPlanner:
    """The GlobalPlanner of the neural network; returns the same PlanResult as A* (its `cost` is
    the path's length in cells: the network has no cost model)."""

    def __init__(
        self,
        model: PaperNet | FastNet | OnnxFastNet,
        encoding: EncodingConfig,
        horizon: int | None = None,
        fallback: bool = False,
        device: str = "cpu",
        backtrack: int = DEFAULT_BACKTRACK,
        tries: int = DEFAULT_TRIES,
        max_size: int = DEFAULT_MAX_SIZE,
        escalate: bool | None = None,
        search: bool | None = None,
        refine: bool = False,
        bidirectional: bool = False,
    ) -> None:
        if not 1 <= tries <= 8:
            raise ConfigError(f"tries must be 1..8 (symmetries of the square), got {tries}")
        if not 0 <= backtrack <= MAX_BACKTRACK:
            raise ConfigError(f"backtrack must be 0..{MAX_BACKTRACK} (steps), got {backtrack}")
        self.model = model if isinstance(model, OnnxFastNet) else model.to(device).eval()
        self.encoding = encoding
        self.horizon = horizon
        self.set_max_size(max_size)
        self.fallback = fallback
        self.backtrack = backtrack
        self.tries = tries
        self.escalate = (tries > 1 or backtrack > 0) if escalate is None else escalate
        fast = not isinstance(model, PaperNet)
        if search and not fast:
            raise ConfigError(SEARCH_NEEDS_FAST)
        self.search = (self.escalate and fast) if search is None else search
        """After a failed rollout in a window, the policy-guided search (`rollout`); by default
        on for the fast variant unless the rollout is the paper's."""
        self.refine = refine
        """A long path from a coarse window planned again on the next larger side, the cheaper
        under the expert's cost kept (module docstring)."""
        self.bidirectional = bidirectional
        """Also planned from the goal to the start, the cheaper path under the expert's cost kept
        (module docstring)."""
        self.device = device
        self._astar = AStarPlanner()
        self._token = CancelToken()
        """The running (or last) query's (`cancel`)."""

    def _stop_if_cancelled(self) -> None:
        """QueryCancelled once the query's token is cancelled (checked before each window and after each rollout)."""
        if self._token.cancelled:
            raise QueryCancelled

    def cancel(self) -> None:
        """Stop the query running in another thread (`Cancellable`): it answers CANCELED, an
        onnxruntime pass stopping between two of its operators, a torch pass and its rollout
        running to their end first, the A* fallback within 1024 expansions. A query begun after
        this returned is not affected."""
        self._token.cancel()

    @classmethod
    def from_checkpoint(
        cls,
        path: str | Path | None = None,
        fallback: bool = False,
        backtrack: int = DEFAULT_BACKTRACK,
        device: str = "cpu",
        backend: str = "auto",
        tries: int = DEFAULT_TRIES,
        search: bool | None = None,
        refine: bool = False,
        bidirectional: bool = False,
        max_size: int = DEFAULT_MAX_SIZE,
    ) -> NeuralPlanner:
        """The planner of a checkpoint: a `.pt` of `navlearn train global` (torch) or a `.onnx` of
        `navlearn export onnx` (onnxruntime). Default: the shipped model, in onnxruntime when it
        is installed and `backend` is "auto" or "onnx", else in torch."""
        if backend not in BACKENDS:
            raise ConfigError(f"backend must be one of {BACKENDS}, got {backend!r}")
        if path is None:
            onnx_ok = backend != "torch" and importlib.util.find_spec("onnxruntime") is not None
            path = shipped_model_path().with_suffix(".onnx" if onnx_ok else ".pt")
        path = Path(path)
        model: PaperNet | FastNet | OnnxFastNet
        if path.suffix.lower() == ".onnx":
            if backend == "torch":
                raise ConfigError(f"{path} is an ONNX model; the torch backend needs a .pt checkpoint")
            model = OnnxFastNet(path)
            size = model.config.size
        elif backend == "onnx":
            raise ConfigError(f"{path}: the onnx backend needs a .onnx file (`navlearn export onnx`)")
        else:
            model, config = load_model(path, device)
            size = config.size
        return cls(
            model,
            EncodingConfig(size=size),
            fallback=fallback,
            device=device,
            backtrack=backtrack,
            tries=tries,
            search=search,
            refine=refine,
            bidirectional=bidirectional,
            max_size=max_size,
        )

    def set_max_size(self, max_size: int) -> None:
        """The largest window side [coarse cells, 1..MAX_WINDOW]: `sizes` becomes the model's S
        times `SIZE_MULTIPLES` up to it (S at least)."""
        check_window_side("max_size", max_size)
        largest = max(max_size, self.encoding.size)
        self.sizes = tuple(m * self.encoding.size for m in SIZE_MULTIPLES if m * self.encoding.size <= largest)

    def rollout_window(
        self, static: NDArray[np.float32], start: NDArray[np.int64], goal: NDArray[np.int64]
    ) -> RolloutResult:
        """The rollout, tried under up to `tries` symmetries of the window (`TRY_ORDER`) until one
        reaches the goal; its cells are mapped back to the window's frame."""
        size = static.shape[-1]
        for t in TRY_ORDER[: self.tries]:
            s, g = transform_cells(np.stack([start, goal]), size, t)
            result = rollout(
                self.model,
                np.asarray(transform_array(static, t), np.float32),
                s,
                g,
                self.horizon or 4 * size,
                self.device,
                self.backtrack,
                self.search,
            )
            self._stop_if_cancelled()
            if result.status is PlanStatus.OK:
                break
        cells = transform_cells(result.cells, size, INVERSE[t])
        return RolloutResult(cells, result.status, result.backtracks)

    @staticmethod
    def _prepared_window(cm: Costmap, start: NDArray[np.int64], goal: NDArray[np.int64], window: Window) -> Prepared:
        """A window, its coarse grid with the start and goal cells opened (`open_ends`), and
        their coarse cells."""
        s, g = window.to_coarse([start, goal])
        return window, open_ends(cm.data, window, coarse_costs(cm, window), np.stack([s, g])), s, g

    def _windows(
        self, cm: Costmap, start: NDArray[np.int64], goal: NDArray[np.int64], connected: Callable[[], bool]
    ) -> Iterator[tuple[Prepared, WindowKind]]:
        """Windows to roll out on, each with its kind, in turn until one gives a path. Without
        `escalate`: the smallest side of `sizes` whose window keeps start and goal connected
        (`_routable`; the smallest side if none does: its rollout fails cheaply). With it: every
        connected side of the start-goal window, coarse to fine (`_connected_sides`), then, for
        routes leaving the start-goal box and unless start and goal are not connected on the
        costmap itself (`connected()`), those of the window widened on every side by half the
        start-goal extent, of the one widened by max(extent, WIDE_MIN_M), and of the window over
        the whole map (`map_window`); a window already given is not given again."""

        def box(margin_m: float) -> WindowKind:
            config = replace(self.encoding, margin_m=margin_m)
            return lambda size: make_window(cm.shape, start, goal, cm.resolution, replace(config, size=size))

        if not self.escalate:
            start_goal = box(self.encoding.margin_m)
            first = None
            for size in self.sizes:
                self._stop_if_cancelled()
                prepared = self._prepared_window(cm, start, goal, start_goal(size))
                if _routable(*prepared):
                    yield prepared, start_goal
                    return
                first = prepared if first is None else first
            assert first is not None  # sizes holds S at least
            yield first, start_goal
            return
        extent = float(np.abs(start - goal).max()) * cm.resolution
        kinds = [box(self.encoding.margin_m)]
        kinds += [box(self.encoding.margin_m + widen) for widen in sorted({extent / 2, max(extent, WIDE_MIN_M)})]
        kinds.append(lambda size: map_window(cm.shape, size))
        seen: set[Window] = set()
        for i, window_of in enumerate(kinds):
            if i == 1 and not connected():
                return
            for prepared in self._connected_sides(cm, start, goal, window_of):
                if prepared[0] not in seen:
                    seen.add(prepared[0])
                    yield prepared, window_of

    def _connected_sides(
        self, cm: Costmap, start: NDArray[np.int64], goal: NDArray[np.int64], window_of: WindowKind
    ) -> Iterator[Prepared]:
        """The windows `window_of(side)` of the sides in `sizes`, smallest first, whose coarse grid
        keeps start and goal connected, up to the first exact one (k = 1: larger sides only add
        area)."""
        for size in self.sizes:
            self._stop_if_cancelled()
            prepared = self._prepared_window(cm, start, goal, window_of(size))
            if _connected(*prepared[1:]):
                yield prepared
                if prepared[0].k == 1:
                    return

    def _attempt(
        self,
        costs: NDArray[np.uint8],
        prepared: Prepared,
        start: NDArray[np.int64],
        goal: NDArray[np.int64],
    ) -> tuple[RolloutResult, NDArray[np.int64] | None]:
        """The rollout on one prepared window (`_prepared_window`) and its shortened fine path
        (None when it failed, or when the line to a start or goal block's centre hit an obstacle:
        then NO_PATH)."""
        window, coarse, s, g = prepared
        result = self.rollout_window(static_channels(coarse), s, g)
        if result.status is not PlanStatus.OK:
            return result, None
        fine = self._fine_path(costs, window, result, start, goal)
        if fine is None:
            return RolloutResult(result.cells, PlanStatus.NO_PATH, result.backtracks), None
        return result, shortcut(costs, fine, self._astar.config.cost_weight)

    def _refined(
        self,
        cm: Costmap,
        window: Window,
        window_of: WindowKind,
        found: tuple[RolloutResult, NDArray[np.int64]],
        start: NDArray[np.int64],
        goal: NDArray[np.int64],
    ) -> tuple[RolloutResult, NDArray[np.int64]]:
        """`found` (rollout, fine path from `window`, of kind `window_of`), or the path of the same
        kind's window at the next larger side with finer cells (smaller k) when the expert's cost
        prefers it (`AStarConfig.path_cost`); planned again only when `refine` is on, k > 1 and the
        path is longer than `REFINE_RATIO` times the start-goal straight line."""
        if not self.refine or window.k == 1:
            return found
        if path_length_cells(found[1]) <= REFINE_RATIO * float(np.hypot(*(goal - start))):
            return found
        finer = (w for w in map(window_of, self.sizes) if w.size > window.size and w.k < window.k)
        larger = next(finer, None)
        if larger is None:
            return found
        prepared = self._prepared_window(cm, start, goal, larger)
        if not _routable(*prepared):
            return found
        result, fine = self._attempt(cm.data, prepared, start, goal)
        cost = self._astar.config.path_cost
        if fine is None or cost(cm.data, fine) >= cost(cm.data, found[1]):
            return found
        return result, fine

    @staticmethod
    def _fine_path(
        costs: NDArray[np.uint8],
        window: Window,
        result: RolloutResult,
        start: NDArray[np.int64],
        goal: NDArray[np.int64],
    ) -> NDArray[np.int64] | None:
        """The fine path of a successful rollout, or None when it would cross an obstacle: through
        the block centres, or, when the start's or goal's block is not fully free, straight from
        the start / to the goal past their own blocks' centres."""
        for candidate in (result.cells, result.cells[1:-1]):
            fine = to_fine_path(window, candidate, start, goal)
            if _traversable(costs, fine):
                return fine
        return None

    def _one_way(
        self, cm: Costmap, start: NDArray[np.int64], goal: NDArray[np.int64], connected: Callable[[], bool]
    ) -> tuple[RolloutResult, NDArray[np.int64] | None]:
        """The rollout and fine path (None if none) from `start` to `goal` of the first window
        that gives one (`_windows`), refined when `refine` is on."""
        result = RolloutResult(np.zeros((0, 2), np.int64), PlanStatus.NO_PATH)
        for prepared, window_of in self._windows(cm, start, goal, connected):
            result, fine = self._attempt(cm.data, prepared, start, goal)
            if fine is not None:
                return self._refined(cm, prepared[0], window_of, (result, fine), start, goal)
        return result, None

    def plan(
        self, costmap: Costmap | GridMap, start_xy: ArrayLike, goal_xy: ArrayLike, token: CancelToken | None = None
    ) -> PlanResult:
        """Plan between world points [m] (CANCELED if `token` or `cancel` stops it)."""
        cells, inside = costmap.spec.world_to_cell(np.vstack([as_point(start_xy, "start"), as_point(goal_xy, "goal")]))
        if not inside.all():
            return PlanResult(PlanStatus.OUT_OF_BOUNDS, message="start or goal lies outside the map")
        return self.plan_cells(costmap, cells[0], cells[1], token)

    def plan_cells(
        self, costmap: Costmap | GridMap, start: ArrayLike, goal: ArrayLike, token: CancelToken | None = None
    ) -> PlanResult:
        """Plan between (row, col) cells (CANCELED if `token` or `cancel` stops it)."""
        t0 = time.perf_counter()
        self._token = token = token or CancelToken()
        passes: contextlib.AbstractContextManager[None] = contextlib.nullcontext()  # a torch pass runs to its end
        if isinstance(self.model, OnnxFastNet):
            passes = token.while_running(self.model.arm())  # this query's passes, not a later one's
        try:
            with passes:
                return self._plan_cells(costmap, start, goal, t0)
        except QueryCancelled:
            return PlanResult(PlanStatus.CANCELED, runtime_s=time.perf_counter() - t0, message="query cancelled")

    def _plan_cells(self, costmap: Costmap | GridMap, start: ArrayLike, goal: ArrayLike, t0: float) -> PlanResult:
        """`plan_cells` from its start time `t0` [s] (`time.perf_counter`)."""
        start, goal = np.asarray(start, dtype=np.int64), np.asarray(goal, dtype=np.int64)
        costs = costs_of(costmap)
        cm = costmap if isinstance(costmap, Costmap) else Costmap(costs, costmap.resolution, costmap.origin)
        for cell, status, which in (
            (start, PlanStatus.START_OCCUPIED, "start"),
            (goal, PlanStatus.GOAL_OCCUPIED, "goal"),
        ):
            if not cm.spec.contains(cell[None])[0]:
                return PlanResult(PlanStatus.OUT_OF_BOUNDS, message=f"{which} cell {cell.tolist()} is outside the grid")
            if costs[cell[0], cell[1]] >= 253:
                return PlanResult(status, message=f"{which} cell {cell.tolist()} is not traversable")
        # whether the costmap itself connects start and goal: one labelling of the fine grid, on
        # failures only, shared by both directions and the failure message
        connected = functools.cache(lambda: _connected(costs, start, goal))
        result, fine = self._one_way(cm, start, goal, connected)
        if self.bidirectional:
            back_result, back = self._one_way(cm, goal, start, connected)
            cost = self._astar.config.path_cost
            if back is not None and (fine is None or cost(costs, back[::-1]) < cost(costs, fine)):
                result, fine = back_result, np.ascontiguousarray(back[::-1])
        if fine is not None:
            return PlanResult(
                PlanStatus.OK,
                cells=fine,
                path=cm.cell_to_world(fine),
                cost=path_length_cells(fine),
                length_m=path_length_cells(fine) * cm.resolution,
                expansions=len(result.cells),
                runtime_s=time.perf_counter() - t0,
            )
        if self.fallback:
            self._stop_if_cancelled()
            backup = self._astar.plan_cells(cm, start, goal, self._token)
            self._stop_if_cancelled()  # its answer is dropped: the cancel came before it began
            return PlanResult(
                backup.status,
                backup.cells,
                backup.path,
                backup.cost,
                backup.length_m,
                backup.expansions,
                time.perf_counter() - t0,
                FALLBACK_MESSAGE,
                fallback=True,
            )
        return PlanResult(
            result.status,
            expansions=len(result.cells),
            runtime_s=time.perf_counter() - t0,
            message=self._failure_message(result, connected),
        )

    def _failure_message(self, result: RolloutResult, connected: Callable[[], bool]) -> str:
        """Why no path: the last rollout's status, or, when no window was rolled out on, whether
        the costmap itself separates start and goal (`connected()`)."""
        if len(result.cells):
            return f"neural rollout {result.status.name} after {len(result.cells) - 1} steps"
        if not connected():
            return "start and goal are not connected on the costmap (4-connected traversable cells)"
        return f"block-max resampling closes every route in the windows of side <= {self.sizes[-1]} coarse cells"


def neural_planner(model: str | None = None, fallback: bool = False) -> NeuralPlanner:
    """The registry's `neural` (`navlearn.registry`): the shipped model (or `model`, a .pt or
    .onnx) with the planner's default rollout; `fallback`: A* when the rollout fails."""
    return NeuralPlanner.from_checkpoint(model, fallback=fallback)


def neural_fallback_planner(model: str | None = None, fallback: bool = True) -> NeuralPlanner:
    """The registry's `neural_fallback`: the neural planner with A* behind it when the rollout
    fails (its plans say so in their message)."""
    return NeuralPlanner.from_checkpoint(model, fallback=True)


def neural_paper_rollout_planner(model: str | None = None, fallback: bool = False) -> NeuralPlanner:
    """The registry's `neural_paper_rollout`: the paper's rollout (one try, no backtracking)."""
    return NeuralPlanner.from_checkpoint(model, fallback=fallback, tries=1, backtrack=0)


def neural_paper_planner(model: str | None = None, fallback: bool = False) -> NeuralPlanner:
    """The registry's `neural_paper`: the paper's network, from a paper-variant checkpoint (none
    is shipped: `navlearn train global --variant paper`)."""
    if not model:
        raise ConfigError("the neural_paper global planner needs a paper-variant model file (--global-model PATH)")
    planner = NeuralPlanner.from_checkpoint(model, fallback=fallback)
    if not isinstance(planner.model, PaperNet):
        raise ConfigError(f"the neural_paper global planner needs a paper-variant model file; {model} is a fast one")
    return planner
