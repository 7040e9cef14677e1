"""The paper's cost-aware A* expert on a 2D costmap.

8-connected search, f = g + h. Entering a neighbour of Nav2 cost c costs
``step * (1 + cost_weight * c / 252) + turn_weight * turns``, with step 1 or sqrt(2) cells and
turns the heading change in 45-degree units (0..4) from the previous move (the first move turns
for free). Lethal (254), inscribed (253) and, unless `allow_unknown`, unknown (255) cells are
excluded. With a turning penalty the search runs over (cell, incoming direction) states, so the
returned path is optimal for the stated cost, not a heuristic smoothing.

The heuristic is the octile distance by default (admissible and consistent for these step costs,
tighter than the paper's Euclidean one, same optimal cost, fewer expansions); ``heuristic:
"euclidean"`` gives the paper's. Costs are in cell units; `PlanResult.length_m` is in metres.

Written by hand (numba) because no library offers the exact turning penalty, and the plain
search with reused buffers runs faster than pyastar2d (see BENCHMARKS.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.config import check_kinds, check_range
from navlearn.errors import ConfigError, InputError
from navlearn.maps.costmap import INSCRIBED, LETHAL, MAX_NON_OBSTACLE, NO_INFORMATION, Costmap, costs_of
from navlearn.maps.grid import GridMap, as_point
from navlearn.planning import _kernels
from navlearn.planning.base import CancelToken, PlanResult, PlanStatus

HEURISTICS = ("octile", "euclidean")
MAX_WEIGHT = 1e6
"""Largest cost and turn weight: path costs stay far from float64 overflow on any map."""


@dataclass(frozen=True)
class AStarConfig:
    """Cost-aware A* settings."""

    cost_weight: float = 3.0
    """Extra step cost per unit of normalised cell cost c/252 (0 = ignore costs) [-]."""
    turn_weight: float = 0.5
    """Cost of each 45-degree heading change [cells of travel]."""
    allow_corner_cutting: bool = False
    """Allow a diagonal move past one blocked orthogonal neighbour (never past two)."""
    allow_unknown: bool = False
    """Plan through unknown (255) cells, at cost `unknown_cost`."""
    unknown_cost: int = 252
    """Nav2 cost value given to unknown cells when they are allowed [0..252]."""
    heuristic: str = "octile"
    """"octile" (default) or "euclidean" (the paper's); both admissible, same optimal cost."""
    max_expansions: int | None = None
    """Give up with TIMEOUT after this many expansions (None: no limit)."""

    def __post_init__(self) -> None:
        check_kinds("AStarConfig", self)
        check_range("AStarConfig", "cost_weight", self.cost_weight, 0.0, MAX_WEIGHT)
        check_range("AStarConfig", "turn_weight", self.turn_weight, 0.0, MAX_WEIGHT)
        check_range("AStarConfig", "unknown_cost", self.unknown_cost, 0, MAX_NON_OBSTACLE)
        if self.heuristic not in HEURISTICS:
            raise ConfigError(f"AStarConfig.heuristic must be one of {HEURISTICS}, got {self.heuristic!r}")
        if self.max_expansions is not None:
            check_range("AStarConfig", "max_expansions", self.max_expansions, 1)

    def step_multipliers(self) -> NDArray[np.float64]:
        """Lookup table over the 256 cost values: step multiplier, or -1 for a blocked cell."""
        lut = 1.0 + self.cost_weight * np.arange(256, dtype=np.float64) / MAX_NON_OBSTACLE
        lut[INSCRIBED:] = -1.0
        if self.allow_unknown:
            lut[NO_INFORMATION] = 1.0 + self.cost_weight * self.unknown_cost / MAX_NON_OBSTACLE
        return lut

    def path_cost(self, costs: NDArray[np.uint8], cells: ArrayLike) -> float:
        """The cost this search minimises (module docstring) of a given path of (row, col) cells
        on Nav2 costs `costs` [cell units]; +inf for a path it could not return: a step that is not
        to one of the 8 neighbours, a cell it excludes, or a diagonal step past excluded cells
        (both sides; one with `allow_corner_cutting`)."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        if len(cells) < 2:
            return 0.0
        steps = np.diff(cells, axis=0)
        lut = self.step_multipliers()
        multiplier = lut[costs[cells[1:, 0], cells[1:, 1]]]
        diagonal = (steps != 0).all(axis=1)
        if (np.abs(steps).max(axis=1) != 1).any() or (multiplier < 0).any():
            return float("inf")
        a, b = cells[:-1][diagonal], cells[1:][diagonal]
        sides = (lut[costs[a[:, 0], b[:, 1]]] >= 0).astype(int) + (lut[costs[b[:, 0], a[:, 1]]] >= 0)
        if (sides < (1 if self.allow_corner_cutting else 2)).any():
            return float("inf")
        heading = np.round(np.arctan2(steps[:, 0], steps[:, 1]) / (np.pi / 4)).astype(np.int64) % 8
        turns = np.abs(np.diff(heading))
        turning = self.turn_weight * float(np.minimum(turns, 8 - turns).sum())
        return float((np.where(diagonal, np.sqrt(2.0), 1.0) * multiplier).sum()) + turning


class AStarPlanner:
    """Cost-aware A* (see the module docstring). Reuses its search buffers between queries, so
    one instance must not be shared between threads (`cancel` may come from another). The padded
    cost codes and move masks of a costmap are prepared on its first query and kept for the last
    costmap planned on (by identity: costmap data is read-only), so repeated queries on one map
    pay only a few microseconds of Python each (BENCHMARKS.md; one planner per map when
    alternating between maps)."""

    def __init__(self, config: AStarConfig | None = None) -> None:
        self.config = config or AStarConfig()
        self._lut = self.config.step_multipliers()
        self._step_costs = np.stack([self._lut, np.sqrt(2.0) * self._lut])  # [diagonal, cost value]
        self._g = np.empty(0, np.float64)
        self._parent = np.empty(0, np.uint8)
        self._touched = np.empty(0, np.int32)
        self._pos = np.empty(0, np.int32)
        self._prepared_for: object = None
        self._codes = np.empty(0, np.uint8)
        self._moves = np.empty(0, np.uint8)
        self._heap = (np.full(1 << 16, np.inf), np.empty(1 << 16, np.int32))
        self._token = CancelToken()
        """The running (or last) query's: `cancel` cancels it, the search kernels read its flag."""

    def cancel(self) -> None:
        """Stop the query running in another thread (`Cancellable`): it answers CANCELED within
        `_kernels.STOP_EVERY` (1024) expansions. A query begun after this returned is not affected."""
        self._token.cancel()

    def plan(
        self, costmap: Costmap | GridMap, start_xy: ArrayLike, goal_xy: ArrayLike, token: CancelToken | None = None
    ) -> PlanResult:
        """Plan between world points [m]; the path runs through cell centres. CANCELED within
        1024 expansions of `token` (or `cancel`) stopping it."""
        t0 = time.perf_counter()
        self._token = token or CancelToken()
        cells, inside = costmap.spec.world_to_cell(np.vstack([as_point(start_xy, "start"), as_point(goal_xy, "goal")]))
        if not inside.all():
            which = "start" if not inside[0] else "goal"
            return PlanResult(
                PlanStatus.OUT_OF_BOUNDS, runtime_s=time.perf_counter() - t0, message=f"{which} lies outside the map"
            )
        rc = cells.tolist()
        return self._search(costmap, (rc[0][0], rc[0][1]), (rc[1][0], rc[1][1]), t0)

    def plan_cells(
        self,
        costmap: Costmap | GridMap,
        start_cell: ArrayLike,
        goal_cell: ArrayLike,
        token: CancelToken | None = None,
    ) -> PlanResult:
        """Plan between (row, col) cells of a Costmap, or of a GridMap (occupied blocked, free
        0); `token` as for `plan`."""
        t0 = time.perf_counter()
        self._token = token or CancelToken()
        start = _as_cell(start_cell, "start_cell")
        goal = _as_cell(goal_cell, "goal_cell")
        rows, cols = costmap.shape
        for which, (r, c) in (("start", start), ("goal", goal)):
            if not (0 <= r < rows and 0 <= c < cols):
                return PlanResult(
                    PlanStatus.OUT_OF_BOUNDS,
                    runtime_s=time.perf_counter() - t0,
                    message=f"{which} cell {[r, c]} is outside the {costmap.shape} grid",
                )
        return self._search(costmap, start, goal, t0)

    def _search(
        self, costmap: Costmap | GridMap, start: tuple[int, int], goal: tuple[int, int], t0: float
    ) -> PlanResult:
        codes, moves, width = self._prepare(costmap)
        s = (start[0] + 1) * width + start[1] + 1
        t = (goal[0] + 1) * width + goal[1] + 1
        for which, cell, index, status in (
            ("start", start, s, PlanStatus.START_OCCUPIED),
            ("goal", goal, t, PlanStatus.GOAL_OCCUPIED),
        ):
            if self._lut[codes[index]] < 0:
                c = int(costs_of(costmap)[cell])
                return PlanResult(
                    status,
                    runtime_s=time.perf_counter() - t0,
                    message=f"{which} cell {list(cell)} is not traversable (cost {c})",
                )
        cfg = self.config
        turning = cfg.turn_weight > 0
        max_exp = -1 if cfg.max_expansions is None else cfg.max_expansions
        octile = cfg.heuristic == "octile"
        g, parent, touched, pos = self._workspace(codes.size * 8 if turning else codes.size)
        while True:
            hk, hn = self._heap
            if turning:
                code, end, cost, expansions = _kernels.search_headings(
                    codes, self._step_costs, moves, width, s, t, octile, max_exp, float(cfg.turn_weight), g, parent,
                    touched, hk, hn, self._token.flag,
                )  # fmt: skip
            else:
                code, end, cost, expansions = _kernels.search_cells(
                    codes, self._step_costs, moves, width, s, t, octile, max_exp, g, parent, touched, pos, hk, hn,
                    self._token.flag,
                )  # fmt: skip
            if code != _kernels.STATUS_HEAP_FULL:
                break
            self._heap = (np.full(2 * hk.size, np.inf), np.empty(2 * hk.size, np.int32))  # slots past the heap: +inf
        if code == _kernels.STATUS_CANCELED:
            runtime = time.perf_counter() - t0
            return PlanResult(PlanStatus.CANCELED, expansions=expansions, runtime_s=runtime, message="query cancelled")
        if code == _kernels.STATUS_TIMEOUT:
            return PlanResult(
                PlanStatus.TIMEOUT,
                expansions=expansions,
                runtime_s=time.perf_counter() - t0,
                message=f"gave up after {expansions} expansions (max_expansions)",
            )
        if code == _kernels.STATUS_NO_PATH:
            return PlanResult(
                PlanStatus.NO_PATH,
                expansions=expansions,
                runtime_s=time.perf_counter() - t0,
                message="the goal is not reachable from the start",
            )
        spec = costmap.spec
        ox, oy, yaw = spec.origin
        cells, path, length_cells = _kernels.trace_path(parent, end, width, turning, spec.resolution, ox, oy)
        return PlanResult(
            PlanStatus.OK,
            cells=cells,
            path=path if yaw == 0.0 else spec.cell_to_world(cells),
            cost=cost,
            length_m=length_cells * spec.resolution,
            expansions=expansions,
            runtime_s=time.perf_counter() - t0,
        )

    def _prepare(self, costmap: Costmap | GridMap) -> tuple[NDArray[np.uint8], NDArray[np.uint8], int]:
        """Flat Nav2 costs and move masks of the grid padded with a blocked (lethal) border, and
        the padded width. Cached for the last map planned on (map data is read-only, so the
        cache stays valid)."""
        if self._prepared_for is not costmap:
            costs = costs_of(costmap)
            rows, cols = costs.shape
            padded = np.full((rows + 2, cols + 2), LETHAL, np.uint8)
            padded[1:-1, 1:-1] = costs
            self._codes = padded.ravel()
            self._moves = _kernels.move_masks(self._lut[padded] >= 0, self.config.allow_corner_cutting)
            self._prepared_for = costmap
        return self._codes, self._moves, costmap.shape[1] + 2

    def _workspace(
        self, n_states: int
    ) -> tuple[NDArray[np.float64], NDArray[np.uint8], NDArray[np.int32], NDArray[np.int32]]:
        """Search buffers of at least `n_states` states: g (all inf between queries), parent
        directions, the list of touched states and heap slots (all -1 between queries; the
        plain search only)."""
        if n_states >= 2**31:
            raise InputError(f"grid too large for the A* state index ({n_states} states, limit 2**31)")
        if self._g.size < n_states:
            self._g = np.full(n_states, np.inf)
            self._parent = np.empty(n_states, np.uint8)
            self._touched = np.empty(n_states, np.int32)
        if self.config.turn_weight == 0 and self._pos.size < n_states:
            self._pos = np.full(n_states, -1, np.int32)
        return self._g, self._parent, self._touched, self._pos


def _as_cell(cell: ArrayLike, name: str) -> tuple[int, int]:
    """(row, col) as Python ints from a pair of integers (or of integral floats)."""
    if type(cell) is tuple and len(cell) == 2 and type(cell[0]) is int and type(cell[1]) is int:
        return cell  # the common case, without numpy
    arr = np.asarray(cell)
    if arr.shape == (2,) and np.issubdtype(arr.dtype, np.integer):
        return (int(arr[0]), int(arr[1]))
    if arr.shape == (2,) and np.issubdtype(arr.dtype, np.floating) and np.all(arr == np.round(arr)):
        return (int(arr[0]), int(arr[1]))
    raise InputError(f"{name} must be two integers (row, col), got {cell!r}")


def astar_planner(model: str | None = None, fallback: bool = False) -> AStarPlanner:
    """The registry's `astar` (`navlearn.registry`): the cost-aware A* with its defaults. It takes
    no model file and needs no fallback."""
    if model:
        raise ConfigError(f"the astar global planner takes no model file, got {model!r}")
    return AStarPlanner()
