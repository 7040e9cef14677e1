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

from navlearn.config import check_range
from navlearn.errors import ConfigError, InputError
from navlearn.maps.costmap import INSCRIBED, MAX_NON_OBSTACLE, NO_INFORMATION, Costmap, costs_of
from navlearn.maps.grid import GridMap, as_points
from navlearn.planning import _kernels
from navlearn.planning.base import PlanResult, PlanStatus

HEURISTICS = ("octile", "euclidean")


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
        check_range("AStarConfig", "cost_weight", self.cost_weight, 0.0)
        check_range("AStarConfig", "turn_weight", self.turn_weight, 0.0)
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


class AStarPlanner:
    """Cost-aware A* (see the module docstring). Reuses its search buffers between queries, so
    one instance must not be shared between threads."""

    def __init__(self, config: AStarConfig | None = None) -> None:
        self.config = config or AStarConfig()
        self._lut = self.config.step_multipliers()
        self._g = np.empty(0, np.float64)
        self._parent = np.empty(0, np.uint8)
        self._touched = np.empty(0, np.int32)
        self._pos = np.empty(0, np.int32)
        self._prepared_for: object = None
        self._mult = np.empty(0, np.float64)
        self._moves = np.empty(0, np.uint8)
        self._heap = (np.empty(1 << 16, np.float64), np.empty(1 << 16, np.int32))

    def plan(self, costmap: Costmap | GridMap, start_xy: ArrayLike, goal_xy: ArrayLike) -> PlanResult:
        """Plan between world points [m]; the path runs through cell centres."""
        t0 = time.perf_counter()
        cells, inside = costmap.spec.world_to_cell(
            np.vstack([as_points(start_xy, "start"), as_points(goal_xy, "goal")])
        )
        if not inside.all():
            which = "start" if not inside[0] else "goal"
            return PlanResult(
                PlanStatus.OUT_OF_BOUNDS, runtime_s=time.perf_counter() - t0, message=f"{which} lies outside the map"
            )
        return self._search(costmap, cells[0], cells[1], t0)

    def plan_cells(self, costmap: Costmap | GridMap, start_cell: ArrayLike, goal_cell: ArrayLike) -> PlanResult:
        """Plan between (row, col) cells of a Costmap, or of a GridMap (occupied blocked, free 0)."""
        t0 = time.perf_counter()
        cells = np.array([_as_cell(start_cell, "start_cell"), _as_cell(goal_cell, "goal_cell")])
        inside = costmap.spec.contains(cells)
        if not inside.all():
            which = 0 if not inside[0] else 1
            return PlanResult(
                PlanStatus.OUT_OF_BOUNDS,
                runtime_s=time.perf_counter() - t0,
                message=f"{('start', 'goal')[which]} cell {cells[which].tolist()} is outside the {costmap.shape} grid",
            )
        return self._search(costmap, cells[0], cells[1], t0)

    def _search(
        self, costmap: Costmap | GridMap, start: NDArray[np.int64], goal: NDArray[np.int64], t0: float
    ) -> PlanResult:
        mult, moves, width = self._prepare(costmap)
        s = (int(start[0]) + 1) * width + int(start[1]) + 1
        t = (int(goal[0]) + 1) * width + int(goal[1]) + 1
        for which, cell, index, status in (
            ("start", start, s, PlanStatus.START_OCCUPIED),
            ("goal", goal, t, PlanStatus.GOAL_OCCUPIED),
        ):
            if mult[index] < 0:
                c = int(costs_of(costmap)[cell[0], cell[1]])
                return PlanResult(
                    status,
                    runtime_s=time.perf_counter() - t0,
                    message=f"{which} cell {cell.tolist()} is not traversable (cost {c})",
                )
        cfg = self.config
        turning = cfg.turn_weight > 0
        stride = 8 if turning else 1
        max_exp = -1 if cfg.max_expansions is None else cfg.max_expansions
        octile = cfg.heuristic == "octile"
        g, parent, touched = self._workspace(mult.size * stride)
        while True:
            hk, hn = self._heap
            if turning:
                code, end, cost, expansions = _kernels.search_headings(
                    mult, moves, width, s, t, octile, max_exp, float(cfg.turn_weight), g, parent, touched, hk, hn
                )
            else:
                if self._pos.size < mult.size:
                    self._pos = np.full(g.size, -1, np.int32)
                if hk.size < mult.size:
                    self._heap = (np.empty(g.size, np.float64), np.empty(g.size, np.int32))
                    hk, hn = self._heap
                code, end, cost, expansions = _kernels.search_cells(
                    mult, moves, width, s, t, octile, max_exp, g, parent, touched, self._pos, hk, hn
                )
            if code != _kernels.STATUS_HEAP_FULL:
                break
            self._heap = (np.empty(2 * hk.size, np.float64), np.empty(2 * hk.size, np.int32))
        runtime = time.perf_counter() - t0
        if code == _kernels.STATUS_TIMEOUT:
            return PlanResult(
                PlanStatus.TIMEOUT,
                expansions=expansions,
                runtime_s=runtime,
                message=f"gave up after {expansions} expansions (max_expansions)",
            )
        if code == _kernels.STATUS_NO_PATH:
            return PlanResult(
                PlanStatus.NO_PATH,
                expansions=expansions,
                runtime_s=runtime,
                message="the goal is not reachable from the start",
            )
        cells, length_cells = _kernels.trace_path(parent, end, width, turning)
        return PlanResult(
            PlanStatus.OK,
            cells=cells,
            path=costmap.spec.cell_to_world(cells),
            cost=float(cost),
            length_m=length_cells * costmap.spec.resolution,
            expansions=int(expansions),
            runtime_s=time.perf_counter() - t0,
        )

    def _prepare(self, costmap: Costmap | GridMap) -> tuple[NDArray[np.float64], NDArray[np.uint8], int]:
        """Flat step multipliers (< 0: blocked) and move masks of the grid padded with a blocked
        border, and the padded width. Cached for the last map planned on (map data is
        read-only, so the cache stays valid)."""
        if self._prepared_for is not costmap:
            costs = costs_of(costmap)
            rows, cols = costs.shape
            padded = np.full((rows + 2, cols + 2), -1.0)
            padded[1:-1, 1:-1] = self._lut[costs]
            self._mult = padded.ravel()
            self._moves = _kernels.move_masks(padded >= 0, self.config.allow_corner_cutting)
            self._prepared_for = costmap
        return self._mult, self._moves, costmap.shape[1] + 2

    def _workspace(self, n_states: int) -> tuple[NDArray[np.float64], NDArray[np.uint8], NDArray[np.int32]]:
        """Search buffers of at least `n_states` states: g (all inf between queries), parent
        directions and the list of touched states."""
        if n_states >= 2**31:
            raise InputError(f"grid too large for the A* state index ({n_states} states, limit 2**31)")
        if self._g.size < n_states:
            self._g = np.full(n_states, np.inf)
            self._parent = np.empty(n_states, np.uint8)
            self._touched = np.empty(n_states, np.int32)
        return self._g, self._parent, self._touched


def _as_cell(cell: ArrayLike, name: str) -> NDArray[np.int64]:
    arr = np.asarray(cell)
    if arr.shape != (2,) or not np.issubdtype(arr.dtype, np.integer):
        if arr.shape == (2,) and np.issubdtype(arr.dtype, np.floating) and np.all(arr == np.round(arr)):
            return arr.astype(np.int64)
        raise InputError(f"{name} must be two integers (row, col), got {cell!r}")
    return arr.astype(np.int64)
