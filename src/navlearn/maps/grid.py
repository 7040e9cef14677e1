"""Grid geometry and occupancy grids.

Conventions (used across the package):
- World frame: x right, y up, metres; angles in radians wrapped to (-pi, pi].
- Grids are numpy arrays indexed ``[row, col]`` = ``[iy, ix]``; row 0 is the map's bottom edge
  (the origin side), exactly as ROS ``nav_msgs/OccupancyGrid`` data.
- ``origin`` = (x, y, yaw): the world pose of the lower-left corner of cell (0, 0); yaw rotates the
  grid counter-clockwise about that corner (map_server's convention; most maps have yaw 0).
- ``world_to_cell`` floors and reports out-of-bounds points explicitly; ``cell_to_world`` returns
  cell centres.
- Occupancy values are ROS OccupancyGrid values: 0 free, 100 occupied, -1 unknown (1..99 only
  appear in map_server's "scale" mode).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn._jit import kernel
from navlearn.errors import InputError

FREE = 0
OCCUPIED = 100
UNKNOWN = -1
FAR_CELL = 2.0**62
"""World points beyond this many cells map to it (int64-safe): still outside every grid."""


def as_points(xy: ArrayLike, name: str = "point") -> NDArray[np.float64]:
    """Return `xy` as a float (N, 2) array (a single (2,) point becomes (1, 2)); reject NaN."""
    arr = np.asarray(xy, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"{name} must have shape (2,) or (N, 2), got {np.shape(xy)}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def as_point(xy: ArrayLike, name: str = "point") -> NDArray[np.float64]:
    """`as_points` of exactly one point (x, y) [m], as a (1, 2) array (a start, a goal)."""
    arr = as_points(xy, name)
    if arr.shape != (1, 2):
        raise InputError(f"{name} must be one point (x, y), got shape {np.shape(xy)}")
    return arr


MIN_RESOLUTION = 1e-4
"""Finest cell side a grid may have [m] (0.1 mm; robot maps use 0.01-0.1 m): below it a metre
spans more cells than any window or kernel can count (1e-300 overflowed)."""

MAX_RESOLUTION = 100.0
"""Coarsest cell side a grid may have [m]: above it a cell is no map of a robot's world (a
resolution of 1e300 planned and printed a 300-digit length)."""

MAX_ORIGIN_M = 1e8
"""Largest |x| or |y| of a grid's origin [m]: UTM coordinates (northings up to 1e7 m) fit, with
float64 still resolving 1e-8 m there."""


@dataclass(frozen=True)
class GridSpec:
    """Geometry of a 2D grid: shape (rows, cols), resolution [m/cell], origin (x [m], y [m], yaw [rad])."""

    rows: int
    cols: int
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.rows <= 0 or self.cols <= 0:
            raise InputError(f"grid shape must be positive, got ({self.rows}, {self.cols})")
        if not (np.isfinite(self.resolution) and MIN_RESOLUTION <= self.resolution <= MAX_RESOLUTION):
            raise InputError(
                f"grid resolution must be a number in [{MIN_RESOLUTION}, {MAX_RESOLUTION}] [m], got {self.resolution}"
            )
        if len(self.origin) != 3 or not all(np.isfinite(self.origin)):
            raise InputError(f"grid origin must be three finite numbers (x, y, yaw), got {self.origin}")
        if max(abs(self.origin[0]), abs(self.origin[1])) > MAX_ORIGIN_M:
            raise InputError(f"grid origin's x and y must be within +-{MAX_ORIGIN_M:g} m, got {self.origin}")
        object.__setattr__(self, "origin", tuple(float(v) for v in self.origin))

    @classmethod
    def for_array(cls, data: np.ndarray, resolution: float, origin: Sequence[float]) -> GridSpec:
        """The geometry of a 2D array [row, col] with the given resolution [m] and origin."""
        if len(origin) != 3:
            raise InputError(f"grid origin must be (x, y, yaw), got {tuple(origin)}")
        return cls(
            data.shape[0], data.shape[1], float(resolution), (float(origin[0]), float(origin[1]), float(origin[2]))
        )

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return (self.rows, self.cols)

    @property
    def size_m(self) -> tuple[float, float]:
        """(width [m], height [m])."""
        return (self.cols * self.resolution, self.rows * self.resolution)

    def world_to_cell(self, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """World points (N, 2) [m] -> (cells (N, 2) as (row, col), inside (N,)). Cells of points
        outside the grid are still returned (floored) but `inside` is False for them."""
        ox, oy, yaw = self.origin
        return _world_to_cell(
            as_points(xy), ox, oy, yaw != 0.0, np.cos(yaw), np.sin(yaw), self.resolution, self.rows, self.cols
        )

    def cell_to_world(self, cells: ArrayLike) -> NDArray[np.float64]:
        """Cells (N, 2) as (row, col) -> world xy (N, 2) [m] of the cell centres."""
        rc = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
        ox, oy, yaw = self.origin
        local = (rc[:, ::-1] + 0.5) * self.resolution  # (x, y) along the grid axes
        if yaw == 0.0:
            return local + (ox, oy)
        c, s = np.cos(yaw), np.sin(yaw)
        return local @ np.array([[c, s], [-s, c]]) + (ox, oy)

    def contains(self, cells: ArrayLike) -> NDArray[np.bool_]:
        """Whether each (row, col) cell (N, 2) lies inside the grid."""
        rc = np.asarray(cells).reshape(-1, 2)
        return (rc[:, 0] >= 0) & (rc[:, 0] < self.rows) & (rc[:, 1] >= 0) & (rc[:, 1] < self.cols)


@kernel
def _world_to_cell(xy, ox, oy, rotated, c, s, resolution, rows, cols):
    """`GridSpec.world_to_cell` of finite world points (N, 2) [m]: each point in the grid frame
    (less the origin, rotated by -yaw when `rotated`), in cells, floored; a coordinate beyond
    FAR_CELL cells (or NaN: inf - inf far away) becomes +-FAR_CELL."""
    n = xy.shape[0]
    cells = np.empty((n, 2), np.int64)
    inside = np.empty(n, np.bool_)
    for i in range(n):
        dx, dy = xy[i, 0] - ox, xy[i, 1] - oy
        if rotated:
            dx, dy = c * dx + s * dy, -s * dx + c * dy
        for axis, value in ((1, dx / resolution), (0, dy / resolution)):
            if np.isnan(value) or value > FAR_CELL:
                value = FAR_CELL
            elif value < -FAR_CELL:
                value = -FAR_CELL
            cells[i, axis] = np.int64(np.floor(value))
        inside[i] = 0 <= cells[i, 0] < rows and 0 <= cells[i, 1] < cols
    return cells, inside


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid: `data` int8 [row, col] in ROS OccupancyGrid values, plus its geometry.

    `resolution` [m/cell] and `origin` (x [m], y [m], yaw [rad]) follow map_server. `name` is a
    label for messages and plots (usually the file it came from).
    """

    data: NDArray[np.int8]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = ""
    spec: GridSpec = field(init=False, repr=False)

    def __post_init__(self) -> None:
        data = np.asarray(self.data)
        if data.ndim != 2:
            raise InputError(f"map data must be 2D [row, col], got shape {data.shape}")
        if data.dtype != np.int8:
            if data.size and (data.min() < -1 or data.max() > 100):
                raise InputError("map data must hold OccupancyGrid values in -1..100")
            data = data.astype(np.int8)
        data = np.ascontiguousarray(data)
        data.flags.writeable = False
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "spec", GridSpec.for_array(data, self.resolution, self.origin))
        object.__setattr__(self, "origin", self.spec.origin)
        object.__setattr__(self, "resolution", self.spec.resolution)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.spec.shape

    @property
    def occupied(self) -> NDArray[np.bool_]:
        """Cells with value 100 (occupied)."""
        return self.data >= OCCUPIED

    @property
    def unknown(self) -> NDArray[np.bool_]:
        """Cells with value -1 (unknown)."""
        return self.data < 0

    @property
    def free(self) -> NDArray[np.bool_]:
        """Cells that are neither occupied nor unknown."""
        return (self.data >= 0) & (self.data < OCCUPIED)

    def world_to_cell(self, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """See `GridSpec.world_to_cell`."""
        return self.spec.world_to_cell(xy)

    def cell_to_world(self, cells: ArrayLike) -> NDArray[np.float64]:
        """See `GridSpec.cell_to_world`."""
        return self.spec.cell_to_world(cells)

    @classmethod
    def from_occupancy(
        cls,
        occupied: ArrayLike,
        resolution: float,
        origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
        unknown: ArrayLike | None = None,
        name: str = "",
    ) -> GridMap:
        """Build a map from boolean masks [row, col] (row 0 at the bottom)."""
        occ = np.asarray(occupied, dtype=bool)
        data = np.where(occ, OCCUPIED, FREE).astype(np.int8)
        if unknown is not None:
            data[np.asarray(unknown, dtype=bool) & ~occ] = UNKNOWN
        return cls(data, resolution, origin, name)


def free_distance(occupied: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Distance [cells] from each cell's centre to the nearest occupied cell's centre (0 on
    occupied cells; inf everywhere when none is occupied)."""
    from scipy.ndimage import distance_transform_edt

    if not occupied.any():
        return np.full(occupied.shape, np.inf)
    return np.asarray(distance_transform_edt(~occupied), dtype=np.float64)
