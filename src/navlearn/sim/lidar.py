"""A 2D lidar ray-cast on the true occupancy grid (numba grid traversal that skips through free
space using a distance transform, batched over robots).

Beam i points at heading + angle_min + i * 2 pi / beams (a full turn, as the TurtleBot3's LDS).
Ranges follow ROS REP 117: inf where nothing is hit within range_max; a hit closer than range_min
reads range_min. Gaussian noise (std `noise_std`) is added to hits, from the caller's Generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt

from navlearn.config import check_range
from navlearn.maps.grid import GridSpec
from navlearn.sim import _kernels


@dataclass(frozen=True)
class LidarConfig:
    """2D lidar settings (TurtleBot3 LDS-01 defaults)."""

    beams: int = 360
    """Number of beams over a full turn [-]."""
    range_min: float = 0.12
    """Minimum range [m]."""
    range_max: float = 3.5
    """Maximum range [m]."""
    noise_std: float = 0.01
    """Standard deviation of Gaussian range noise [m]."""
    angle_min: float = 0.0
    """Angle of beam 0 relative to the heading [rad]."""

    def __post_init__(self) -> None:
        check_range("LidarConfig", "beams", self.beams, 1, 10_000)
        check_range("LidarConfig", "range_min", self.range_min, 0.0)
        check_range("LidarConfig", "range_max", self.range_max, self.range_min, low_open=True)
        check_range("LidarConfig", "noise_std", self.noise_std, 0.0)
        check_range("LidarConfig", "angle_min", self.angle_min)

    @property
    def angles(self) -> NDArray[np.float64]:
        """Beam angles relative to the heading (beams,) [rad]."""
        return np.asarray(self.angle_min + np.arange(self.beams) * (2.0 * np.pi / self.beams), dtype=np.float64)


class Lidar:
    """Ray-casts scans on a boolean occupancy grid [row, col] with the given geometry."""

    def __init__(self, config: LidarConfig, occupied: NDArray[np.bool_], spec: GridSpec) -> None:
        self.config = config
        self.occupied = np.ascontiguousarray(occupied, dtype=np.bool_)
        self.free_distance = (
            distance_transform_edt(~self.occupied) if self.occupied.any() else np.full(occupied.shape, np.inf)
        )
        self.spec = spec
        self.angles = config.angles  # beam angles relative to the heading (beams,) [rad]

    def scan(self, poses: NDArray[np.float64], rng: np.random.Generator | None = None) -> NDArray[np.float64]:
        """Ranges (N, beams) [m] for robot poses (N, 3) in the world frame."""
        poses = np.atleast_2d(np.asarray(poses, dtype=np.float64))
        res = self.spec.resolution
        ox, oy, yaw = self.spec.origin
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy = poses[:, 0] - ox, poses[:, 1] - oy
        local = np.stack([(c * dx + s * dy) / res, (-s * dx + c * dy) / res, poses[:, 2] - yaw], axis=1)
        out = np.empty((len(poses), self.config.beams))
        _kernels.raycast(self.occupied, self.free_distance, local, self.angles, self.config.range_max / res, out)
        out *= res
        hit = np.isfinite(out)
        if rng is not None and self.config.noise_std > 0:
            out[hit] += rng.normal(0.0, self.config.noise_std, size=int(hit.sum()))
        out[hit] = np.clip(out[hit], self.config.range_min, self.config.range_max)
        return out
