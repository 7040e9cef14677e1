"""A simulated world: the known map (what the global planner gets) and the true grid (the map
plus unmapped obstacles that only the lidar sees). A collision is the robot's circular footprint
overlapping an occupied cell of the true grid, or leaving the grid."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.config import check_range
from navlearn.errors import ConfigError
from navlearn.geometry import to_robot_frame
from navlearn.maps.grid import GridMap, as_points
from navlearn.sim import _kernels
from navlearn.sim.lidar import Lidar, LidarConfig

OBSTACLE_KINDS = ("circle", "box")
EXACT_CLEARANCE_M = 1.0
"""`World.clearance` is exact for points this close [m] to an occupied cell (the range of the
safety reward and of the clearance metric); farther, less than a cell off (the search is bounded)."""


@dataclass(frozen=True)
class Obstacle:
    """An unmapped obstacle: a circle of `radius` [m] or an axis-aligned box `width` x `height` [m],
    centred at (x, y) [m]."""

    kind: str
    x: float
    y: float
    radius: float = 0.0
    width: float = 0.0
    height: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in OBSTACLE_KINDS:
            raise ConfigError(f"Obstacle.kind must be one of {OBSTACLE_KINDS}, got {self.kind!r}")
        check_range("Obstacle", "x", self.x)
        check_range("Obstacle", "y", self.y)
        if self.kind == "circle":
            check_range("Obstacle", "radius", self.radius, 0.0, low_open=True)
        else:
            check_range("Obstacle", "width", self.width, 0.0, low_open=True)
            check_range("Obstacle", "height", self.height, 0.0, low_open=True)

    def covers(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each world point (N, 2) lies inside the obstacle."""
        d = xy - (self.x, self.y)
        if self.kind == "circle":
            return np.hypot(d[:, 0], d[:, 1]) <= self.radius
        return (np.abs(d[:, 0]) <= self.width / 2) & (np.abs(d[:, 1]) <= self.height / 2)


def true_occupancy(known: GridMap, obstacles: Sequence[Obstacle] = ()) -> NDArray[np.bool_]:
    """The true grid's occupied cells: the known map's and those whose centres the unmapped
    `obstacles` cover."""
    occupied = known.occupied.copy()
    if obstacles:
        rows, cols = np.indices(known.shape)
        centres = known.cell_to_world(np.stack([rows.ravel(), cols.ravel()], axis=1))
        for ob in obstacles:
            occupied |= ob.covers(centres).reshape(known.shape)
    return occupied


class World:
    """Known map, true occupancy, lidar and collision checks of one environment."""

    def __init__(self, known: GridMap, obstacles: Sequence[Obstacle] = (), lidar: LidarConfig | None = None) -> None:
        self.known = known
        self.obstacles = tuple(obstacles)
        self.spec = known.spec
        self.true_occupied = true_occupancy(known, self.obstacles)
        self.lidar = Lidar(lidar or LidarConfig(), self.true_occupied, known.spec)
        # from each cell centre to the nearest occupied cell centre [cells] (the lidar's distance
        # transform; no obstacle at all: the grid's diagonal)
        free = self.lidar.free_distance
        self._centre_distance = np.where(np.isfinite(free), free, float(np.hypot(*known.shape)))

    def _grid_frame(self, xy: ArrayLike) -> NDArray[np.float64]:
        """World points (N, 2) [m] -> grid-frame points [cells]."""
        pts = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        return to_robot_frame(pts, np.asarray(self.spec.origin)) / self.spec.resolution  # the grid's frame

    def collides(self, xy: ArrayLike, radius: float) -> NDArray[np.bool_]:
        """Whether a circle of `radius` [m] at each world point (N, 2) overlaps the true grid's
        occupied cells or leaves the grid."""
        return _kernels.footprint_hits(self.true_occupied, self._grid_frame(xy), radius / self.spec.resolution)

    def clearance(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Distance [m] from each world point (N, 2) to the nearest occupied cell square of the
        true grid (`_kernels.clearances`): exact within EXACT_CLEARANCE_M of one; farther, the
        distance between cell centres less half a cell (less than a cell off); 0 inside an
        occupied cell or outside the grid."""
        pts = as_points(xy)
        ox, oy, yaw = self.spec.origin
        out = np.empty(len(pts))
        _kernels.clearances(
            self.true_occupied, self._centre_distance, pts, ox, oy, np.cos(yaw), np.sin(yaw),
            self.spec.resolution, EXACT_CLEARANCE_M, out,
        )  # fmt: skip
        return out
