"""A 2D lidar ray-cast on the true occupancy grid (numba grid traversal that skips through free
space using a distance transform, batched over robots), occluded by movers (discs and boxes).

Beam i points at heading + angle_min + i * 2 pi / beams over a full turn (fov = 2 pi, as the
TurtleBot3's LDS), else at heading + angle_min + i * fov / (beams - 1) (ROS LaserScan over a
partial field of view). Ranges follow ROS REP 117: inf where nothing is hit within range_max; a hit
closer than range_min reads range_min (so a range_min beyond the robot's radius shows the obstacles
nearer than it farther than they are: take the driver's published range_min). Gaussian noise (std
max(noise_std, noise_per_m * range)) is added to hits, and then each beam reads inf with
probability `dropout` (no echo) or NaN with probability `invalid` (an invalid measurement), from
the caller's Generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from navlearn.config import check_kinds, check_range
from navlearn.geometry import to_robot_frame
from navlearn.maps.grid import GridSpec, free_distance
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
    fov: float = 2.0 * np.pi
    """Field of view [rad]: 2 pi is a full turn."""
    noise_per_m: float = 0.0
    """Range noise's standard deviation per metre of range [m/m], where it exceeds noise_std."""
    dropout: float = 0.0
    """Probability that a beam reads inf (no echo) [-]."""
    invalid: float = 0.0
    """Probability that a beam reads NaN (an invalid measurement) [-]."""

    def __post_init__(self) -> None:
        check_kinds("LidarConfig", self)
        check_range("LidarConfig", "beams", self.beams, 1, 10_000)
        check_range("LidarConfig", "range_min", self.range_min, 0.0)
        check_range("LidarConfig", "range_max", self.range_max, self.range_min, low_open=True)
        check_range("LidarConfig", "noise_std", self.noise_std, 0.0)
        check_range("LidarConfig", "angle_min", self.angle_min)
        check_range("LidarConfig", "fov", self.fov, 0.0, 2.0 * np.pi, low_open=True)
        check_range("LidarConfig", "noise_per_m", self.noise_per_m, 0.0, 1.0)
        check_range("LidarConfig", "dropout", self.dropout, 0.0, 1.0)
        check_range("LidarConfig", "invalid", self.invalid, 0.0, 1.0 - self.dropout)

    @property
    def angles(self) -> NDArray[np.float64]:
        """Beam angles relative to the heading (beams,) [rad]."""
        step = 2.0 * np.pi / self.beams if np.isclose(self.fov, 2.0 * np.pi) else self.fov / max(self.beams - 1, 1)
        return np.asarray(self.angle_min + np.arange(self.beams) * step, dtype=np.float64)


class Lidar:
    """Ray-casts scans on a boolean occupancy grid [row, col] with the given geometry."""

    def __init__(self, config: LidarConfig, occupied: NDArray[np.bool_], spec: GridSpec) -> None:
        self.config = config
        self.occupied = np.ascontiguousarray(occupied, dtype=np.bool_)
        self.free_distance = free_distance(self.occupied)
        self.spec = spec
        self.angles = config.angles  # beam angles relative to the heading (beams,) [rad]

    def scan(
        self,
        poses: NDArray[np.float64],
        rng: np.random.Generator | None = None,
        discs: NDArray[np.float64] | None = None,
        boxes: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """Ranges (N, beams) [m] for robot poses (N, 3) in the world frame, occluded by discs
        (P, 3: x, y, radius) and boxes (R, 5: x, y, heading, half length, half width) [m, rad]:
        `cast`, then `corrupt` with `rng` (one stream for all N)."""
        return self.corrupt(self.cast(poses, discs, boxes), rng)

    def cast(
        self,
        poses: NDArray[np.float64],
        discs: NDArray[np.float64] | None = None,
        boxes: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """Exact ranges (N, beams) [m] (inf: no hit within range_max) for poses (N, 3), occluded by
        discs and boxes as in `scan`; no noise, no clipping to range_min."""
        poses = np.atleast_2d(np.asarray(poses, dtype=np.float64))
        res = self.spec.resolution
        origin = np.asarray(self.spec.origin)
        local = np.column_stack([to_robot_frame(poses[:, :2], origin) / res, poses[:, 2] - origin[2]])
        out = np.empty((len(poses), self.config.beams))
        _kernels.raycast(self.occupied, self.free_distance, local, self.angles, self.config.range_max / res, out)
        out *= res
        if (discs is not None and len(discs)) or (boxes is not None and len(boxes)):
            none = np.zeros((0, 5))
            d = none[:, :3] if discs is None else np.ascontiguousarray(discs, dtype=np.float64)
            b = none if boxes is None else np.ascontiguousarray(boxes, dtype=np.float64)
            _kernels.occlude(poses, self.angles, d, b, self.config.range_max, out)
        return out

    def corrupt(self, out: NDArray[np.float64], rng: np.random.Generator | None = None) -> NDArray[np.float64]:
        """Exact ranges (N, beams) [m] of `cast` -> measured ones, in place: noise, dropouts and
        invalid readings drawn from `rng` (none without one), hits clipped to [range_min, range_max]."""
        cfg = self.config
        out = np.ascontiguousarray(out, dtype=np.float64)
        draws = np.zeros(0)
        if rng is not None and (cfg.noise_std > 0 or cfg.noise_per_m > 0):
            hits = _kernels.count_finite(out)
            draws = rng.normal(0.0, 1.0 if cfg.noise_per_m > 0 else cfg.noise_std, size=hits)
        _kernels.add_noise(out, draws, cfg.noise_std, cfg.noise_per_m, cfg.range_min, cfg.range_max)
        if rng is not None and cfg.dropout + cfg.invalid > 0:
            u = rng.random(out.shape)
            out[u < cfg.dropout] = np.inf
            out[(u >= cfg.dropout) & (u < cfg.dropout + cfg.invalid)] = np.nan
        return out
