"""What every global planner shares: the result type, its status, and the 8 grid directions.

Directions are indexed as in the paper: 0 N (+y, +row), 1 NE, 2 E (+x, +col), 3 SE, 4 S, 5 SW,
6 W, 7 NW.
"""

from __future__ import annotations

import enum
import inspect
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.errors import InputError
from navlearn.geometry import polyline_length
from navlearn.maps.costmap import Costmap

#: (d_row, d_col) of each direction index.
DIRECTIONS = np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)], np.int64)
DIRECTION_NAMES = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")
_DELTA_TO_ACTION = {(int(dr), int(dc)): k for k, (dr, dc) in enumerate(DIRECTIONS)}


class PlanStatus(enum.Enum):
    """Outcome of a planning query (Nav2's planner failure names)."""

    OK = 0
    START_OCCUPIED = 1
    GOAL_OCCUPIED = 2
    OUT_OF_BOUNDS = 3
    NO_PATH = 4
    TIMEOUT = 5
    CANCELED = 6
    """Stopped by the planner's `cancel` before it answered (Nav2's action status)."""


@dataclass(frozen=True)
class PlanResult:
    """A planner's answer. `cells` (N, 2) (row, col) and `path` (N, 2) world xy [m] run from start
    to goal and are empty unless status is OK. `cost` is in the planner's cost units (A*: cell
    steps weighted by cost and turns); `length_m` is the geometric length [m]."""

    status: PlanStatus
    cells: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    path: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2), np.float64))
    cost: float = float("inf")
    length_m: float = float("inf")
    expansions: int = 0
    runtime_s: float = 0.0
    message: str = ""
    fallback: bool = False
    """Answered by a fallback planner (the neural planner's A*), not the planner itself."""

    @property
    def ok(self) -> bool:
        """Whether a path was found."""
        return self.status is PlanStatus.OK

    def to_dict(self, include_path: bool = True) -> dict[str, object]:
        """JSON-ready summary (runtime in milliseconds)."""
        out: dict[str, object] = {
            "status": self.status.name,
            "length_m": self.length_m if self.ok else None,
            "cost": self.cost if self.ok else None,
            "expansions": self.expansions,
            "runtime_ms": 1e3 * self.runtime_s,
            "message": self.message,
        }
        if include_path:
            out["path"] = self.path.tolist()
        return out


class GlobalPlanner(Protocol):
    """A global planner: costmap + world start/goal [m] -> PlanResult."""

    def plan(self, costmap: Costmap, start_xy: ArrayLike, goal_xy: ArrayLike) -> PlanResult: ...


class CancelToken:
    """One query's cancellation, set from any thread: `cancel` sets `flag` (uint8 (1,), which the
    A* kernels read) and calls the callbacks registered `while_running` (stopping a network's pass
    in progress). A token cancelled before its query begins stops it as it begins. Pickled (to a
    worker process) as a fresh token: a cancel does not cross processes."""

    def __init__(self) -> None:
        self.flag = np.zeros(1, np.uint8)
        self._lock = threading.Lock()
        self._callbacks: list[Callable[[], None]] = []

    def __reduce__(self) -> tuple[type[CancelToken], tuple[()]]:
        return CancelToken, ()

    @property
    def cancelled(self) -> bool:
        """Whether `cancel` was called."""
        return bool(self.flag[0])

    def cancel(self) -> None:
        """Cancel the query (each registered callback is called once, in this thread; one that
        raises does not keep the others from being called, and its error is raised after them)."""
        with self._lock:
            self.flag[0] = 1
            callbacks, self._callbacks = self._callbacks, []
        errors = []
        for callback in callbacks:
            try:
                callback()
            except Exception as exc:  # each callback must run
                errors.append(exc)
        if errors:
            raise errors[0]

    @contextmanager
    def while_running(self, callback: Callable[[], None]) -> Iterator[None]:
        """Within the block, `callback` is called when the token is cancelled (at once if it
        already is)."""
        with self._lock:
            now = self.cancelled
            if not now:
                self._callbacks.append(callback)
        if now:
            callback()
        try:
            yield
        finally:
            with self._lock:
                if callback in self._callbacks:
                    self._callbacks.remove(callback)


@runtime_checkable
class Cancellable(Protocol):
    """A global planner whose query another thread can stop: `cancel` stops the running query
    (one that starts after it returned runs as usual). Where its `plan` also takes `token` (a
    `CancelToken`; A* and the neural planner), a query stops when its token is cancelled, also
    when that came before the query began (`takes_token`). A stopped query answers CANCELED soon."""

    def cancel(self) -> None: ...


def takes_token(planner: object) -> bool:
    """Whether `planner.plan` takes a `token` (planners written before `CancelToken` do not)."""
    try:
        return "token" in inspect.signature(planner.plan).parameters  # type: ignore[attr-defined]
    except (AttributeError, TypeError, ValueError):
        return False


def warm_up(planner: GlobalPlanner) -> None:
    """One untimed query on a 16 x 16 free costmap, so that timed queries after it leave out the
    process's one-time set-up (loading the numba kernels from their cache, onnxruntime's first
    run): ~230 ms of A*'s first query on the 384^2 TurtleBot3 world against ~12 ms for its
    first on that map after this, ~0.8 ms for the next."""
    tiny = Costmap(np.zeros((16, 16), np.uint8), 0.05)
    planner.plan(tiny, (0.2, 0.2), (0.6, 0.6))


class QueryCancelled(Exception):
    """Raised inside a cancellable planner's query to unwind it (never leaves `plan`)."""


def cells_to_actions(cells: ArrayLike) -> NDArray[np.int64]:
    """Action labels 0..7 of the moves along an 8-connected cell path (N, 2) -> (N-1,)."""
    rc = np.asarray(cells, dtype=np.int64)
    if rc.ndim != 2 or rc.shape[1] != 2:
        raise InputError(f"cell path must have shape (N, 2), got {rc.shape}")
    deltas = np.diff(rc, axis=0)
    actions = np.empty(len(deltas), np.int64)
    for i, (dr, dc) in enumerate(deltas.tolist()):
        try:
            actions[i] = _DELTA_TO_ACTION[(dr, dc)]
        except KeyError:
            raise InputError(f"cells {i} and {i + 1} are not 8-neighbours: step ({dr}, {dc})") from None
    return actions


def actions_to_cells(start_cell: ArrayLike, actions: ArrayLike) -> NDArray[np.int64]:
    """Inverse of `cells_to_actions`: the cell path (N+1, 2) from a start cell and N actions."""
    acts = np.asarray(actions, dtype=np.int64)
    if acts.size and (acts.min() < 0 or acts.max() > 7):
        raise InputError("actions must be direction indices 0..7")
    start = np.asarray(start_cell, dtype=np.int64).reshape(1, 2)
    return np.concatenate([start, start + np.cumsum(DIRECTIONS[acts], axis=0)])


def path_length_cells(cells: ArrayLike) -> float:
    """Euclidean length of a cell path (N, 2) [cells]."""
    return polyline_length(cells)
