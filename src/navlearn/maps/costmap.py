"""Costmaps with Nav2's cost values and Nav2's inflation layer.

Values (uint8): 0 free, 1..252 graded, 253 inscribed (the robot centre here means a collision),
254 lethal (an obstacle cell), 255 unknown.

`Costmap.from_grid` reproduces Nav2's static layer followed by its inflation layer:
- static layer (``StaticLayer::interpretValue``): unknown (-1) -> 255 when `track_unknown`, else 0;
  value >= `lethal_threshold` -> 254; other values -> 0 in trinary mode, else
  ``round(254 * value / lethal_threshold)`` capped below 254;
- inflation (``InflationLayer``): with d the Euclidean distance [m] between the centres of a cell
  and of its nearest lethal cell, cost = 254 at d = 0, 253 for d <= inscribed radius (the robot
  radius, for a circular robot), ``252 * exp(-cost_scaling_factor * (d - inscribed))`` (floored)
  for d <= inflation_radius, and nothing beyond. Each cell keeps the maximum of its static and
  inflated cost; an unknown cell is overwritten only by a cost >= 253 (Nav2's default,
  ``inflate_unknown: false``).

The distance comes from scipy's exact Euclidean distance transform, not from loops over cells
(`GrowingCostmap` adds cells without one).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import distance_transform_edt

from navlearn.config import check_range
from navlearn.errors import InputError
from navlearn.maps import _kernels
from navlearn.maps.grid import GridMap, GridSpec

FREE_SPACE = 0
MAX_NON_OBSTACLE = 252
INSCRIBED = 253
LETHAL = 254
NO_INFORMATION = 255
MAX_SCALING = 1e6
"""Largest cost_scaling_factor [1/m]: beyond it every inflated cost is 0 anyway; keeps the decay finite."""


@dataclass(frozen=True)
class CostmapConfig:
    """Nav2 inflation settings of a costmap; the inscribed radius is the robot's (its profile)."""

    inflation_radius: float = 0.55
    """Nav2 inflation_radius: distance from an obstacle within which costs are inflated [m]."""
    cost_scaling: float = 3.0
    """Nav2 cost_scaling_factor: exponential decay rate of the inflated cost [1/m]."""

    def __post_init__(self) -> None:
        check_range("CostmapConfig", "inflation_radius", self.inflation_radius, 0.0)
        check_range("CostmapConfig", "cost_scaling", self.cost_scaling, 0.0)


@dataclass(frozen=True, eq=False)
class Costmap:
    """A uint8 costmap [row, col] of Nav2 values on the geometry of the map it came from."""

    data: NDArray[np.uint8]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = ""
    spec: GridSpec = field(init=False, repr=False)

    def __post_init__(self) -> None:
        data = np.asarray(self.data)
        if data.ndim != 2 or data.dtype != np.uint8:
            raise InputError(f"costmap data must be a 2D uint8 array, got {data.dtype} {data.shape}")
        data = np.ascontiguousarray(data)
        data.flags.writeable = False
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "spec", GridSpec.for_array(data, self.resolution, self.origin))
        object.__setattr__(self, "origin", self.spec.origin)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.spec.shape

    def world_to_cell(self, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """See `GridSpec.world_to_cell`."""
        return self.spec.world_to_cell(xy)

    def cell_to_world(self, cells: ArrayLike) -> NDArray[np.float64]:
        """See `GridSpec.cell_to_world`."""
        return self.spec.cell_to_world(cells)

    @classmethod
    def from_grid(
        cls,
        grid: GridMap,
        robot_radius: float = 0.105,
        inflation_radius: float = 0.55,
        cost_scaling_factor: float = 3.0,
        *,
        track_unknown: bool = True,
        trinary: bool = True,
        lethal_threshold: int = 100,
    ) -> Costmap:
        """Static layer + inflation of a map. Radii in metres, `cost_scaling_factor` in 1/m.

        Defaults are Nav2's (inflation_radius 0.55 m, cost_scaling_factor 3.0) with the
        TurtleBot3 Burger's radius 0.105 m.
        """
        check_range("Costmap", "robot_radius", robot_radius, 0.0)
        check_range("Costmap", "inflation_radius", inflation_radius, 0.0)
        check_range("Costmap", "cost_scaling_factor", cost_scaling_factor, 0.0, MAX_SCALING)
        check_range("Costmap", "lethal_threshold", lethal_threshold, 1, 100)
        static = static_costs(grid.data, track_unknown, trinary, lethal_threshold)
        costs = inflate(static, grid.resolution, robot_radius, inflation_radius, cost_scaling_factor)
        return cls(costs, grid.resolution, grid.origin, grid.name)


def static_costs(
    occupancy: NDArray[np.int8], track_unknown: bool, trinary: bool, lethal_threshold: int
) -> NDArray[np.uint8]:
    """OccupancyGrid values -> Nav2 static-layer costs (see the module docstring)."""
    occ = occupancy.astype(np.int16)
    if trinary:
        costs = np.zeros(occ.shape, np.uint8)
    else:
        scaled = np.rint(LETHAL * np.clip(occ, 0, None) / lethal_threshold)
        costs = np.minimum(scaled, LETHAL - 1).astype(np.uint8)
    costs[occ >= lethal_threshold] = LETHAL
    costs[occ < 0] = NO_INFORMATION if track_unknown else FREE_SPACE
    return costs


def inflate(
    static: NDArray[np.uint8],
    resolution: float,
    inscribed_radius: float,
    inflation_radius: float,
    cost_scaling_factor: float,
) -> NDArray[np.uint8]:
    """Nav2 inflation of a static cost array around its lethal (254) cells."""
    layer = inflation_layer(static == LETHAL, resolution, inscribed_radius, inflation_radius, cost_scaling_factor)
    return combine(static, layer)


def inflation_layer(
    lethal: NDArray[np.bool_],
    resolution: float,
    inscribed_radius: float,
    inflation_radius: float,
    cost_scaling_factor: float,
) -> NDArray[np.uint8]:
    """The inflation layer alone (uint8, 0 beyond the inflation radius) around lethal cells."""
    if not lethal.any():
        return np.zeros(lethal.shape, np.uint8)
    dist = distance_transform_edt(~lethal) * resolution
    # cells inside the inscribed radius get INSCRIBED below; clamping their exponent keeps exp finite
    decay = (INSCRIBED - 1) * np.exp(-cost_scaling_factor * np.maximum(dist - inscribed_radius, 0.0))
    inflated = np.where(dist <= inflation_radius, np.floor(decay), 0.0)
    inflated = np.where(dist <= inscribed_radius, INSCRIBED, inflated)
    return np.where(lethal, LETHAL, inflated).astype(np.uint8)


def combine(static: NDArray[np.uint8], layer: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """Each cell's larger cost of the static and the inflation layer; an unknown cell only
    overwritten by a cost >= inscribed."""
    out = np.maximum(static, layer)
    unknown = static == NO_INFORMATION
    out[unknown] = np.where(layer[unknown] >= INSCRIBED, layer[unknown], NO_INFORMATION)
    return out


class GrowingCostmap:
    """The costmap of a map that only gains lethal cells (a re-planner's map plus the lidar
    returns seen), updated near the added cells only. An added obstacle can only shorten each
    cell's distance to its nearest lethal cell and the inflated cost only falls with the
    distance, so the inflation layer after `add` is the larger of the old layer and each added
    cell's own, which is the inflation layer of a single lethal cell (`stamp`) moved onto it:
    exactly `Costmap.from_grid` of the grown map, without a distance transform."""

    def __init__(self, grid: GridMap, robot_radius: float, inflation_radius: float, cost_scaling_factor: float) -> None:
        self.resolution, self.origin = grid.resolution, grid.origin
        radii = (robot_radius, inflation_radius, cost_scaling_factor)
        self.static = static_costs(grid.data, track_unknown=True, trinary=True, lethal_threshold=100)
        self.layer = inflation_layer(self.static == LETHAL, grid.resolution, *radii)
        reach = max(robot_radius, inflation_radius)  # inscribed cells reach the robot radius even past the inflation
        half = int(np.ceil(reach / grid.resolution)) + 1  # cells a lethal cell's layer can reach, and one
        half = min(half, max(grid.shape))  # no farther than across the map (a 1000 m inflation: 1.5 GiB)
        single = np.zeros((2 * half + 1, 2 * half + 1), bool)
        single[half, half] = True
        self.stamp = inflation_layer(single, grid.resolution, *radii)
        """The inflation layer (2 h + 1, 2 h + 1) of one lethal cell at its centre."""

    def copy(self) -> GrowingCostmap:
        """Another one of the same costmap, grown apart from this one from now on."""
        other = copy.copy(self)
        other.static, other.layer = self.static.copy(), self.layer.copy()
        return other

    def add(self, rows: NDArray[np.int64], cols: NDArray[np.int64]) -> None:
        """Make the cells (rows, cols) lethal (occupied)."""
        fresh = self.static[rows, cols] != LETHAL
        rows, cols = rows[fresh], cols[fresh]
        self.static[rows, cols] = LETHAL
        _kernels.stamp_max(self.layer, rows, cols, self.stamp)

    def costmap(self, name: str = "") -> Costmap:
        """The costmap now."""
        return Costmap(combine(self.static, self.layer), self.resolution, self.origin, name)


def costs_of(grid_or_costmap: Costmap | GridMap) -> NDArray[np.uint8]:
    """Nav2 costs of a Costmap, or of a GridMap read as a trinary static layer (occupied 254,
    unknown 255, free 0): what the planners search on."""
    if isinstance(grid_or_costmap, Costmap):
        return grid_or_costmap.data
    if isinstance(grid_or_costmap, GridMap):
        return static_costs(grid_or_costmap.data, track_unknown=True, trinary=True, lethal_threshold=100)
    raise InputError(f"expected a Costmap or GridMap, got {type(grid_or_costmap).__name__}")
