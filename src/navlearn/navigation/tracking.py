"""Tracking moving obstacles from lidar scans: clusters of returns off the known map, followed by
constant-velocity Kalman filters.

Each update:
1. the scan's returns (world frame, from the pose estimate) within `map_margin` of an occupied
   cell of the known map are dropped (walls are not movers);
2. the rest are cut into clusters of consecutive beams no more than `cluster_gap` apart (the
   beams taken in turn from one without a return, so that no cluster is cut at the scan's seam); a
   cluster of at least `min_points` returns and at most `max_extent` across is a detection, at
   its centroid pushed back along the line of sight by its half extent (a disc shows the sensor
   only its near side);
3. detections are assigned to tracks by minimum total distance within `gate` (Hungarian);
   a track's filter (state x, y, vx, vy; white-acceleration process noise of `accel_std`,
   position noise of `position_std`) predicts to `now` and is corrected by its detection;
   unassigned detections start tracks; a track unseen for `max_age` is dropped.
Tracks seen `min_hits` times are confirmed and reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from navlearn._jit import kernel
from navlearn.config import check_kinds, check_range
from navlearn.control.base import Scan
from navlearn.maps import GridMap
from navlearn.maps.grid import free_distance


@dataclass(frozen=True)
class TrackerConfig:
    """Settings of the lidar tracker (module docstring)."""

    map_margin: float = 0.15
    """Returns this close to the known map's obstacles are static [m]."""
    cluster_gap: float = 0.2
    """Largest distance between consecutive returns of one cluster [m]."""
    min_points: int = 2
    """Fewest returns of a detection [-]."""
    max_extent: float = 1.2
    """Widest detection (a person, a cart) [m]."""
    gate: float = 0.8
    """Largest distance from a track's prediction to its detection [m]."""
    accel_std: float = 2.0
    """Process noise: standard deviation of the movers' acceleration [m/s^2]."""
    position_std: float = 0.05
    """Measurement noise of a detection's position [m]."""
    max_age: float = 0.6
    """A track unseen this long is dropped [s]."""
    min_hits: int = 3
    """Detections before a track is reported [-]."""

    def __post_init__(self) -> None:
        check_kinds("TrackerConfig", self)
        for name in ("map_margin", "cluster_gap", "max_extent", "gate", "accel_std", "position_std", "max_age"):
            check_range("TrackerConfig", name, getattr(self, name), 0.0, low_open=True)
        check_range("TrackerConfig", "min_points", self.min_points, 1, 1000)
        check_range("TrackerConfig", "min_hits", self.min_hits, 1, 1000)


@dataclass(frozen=True)
class Track:
    """A moving obstacle: id, position (2,) [m], velocity (2,) [m/s] and radius [m]."""

    id: int
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    radius: float


def _constant(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a.flags.writeable = False
    return a


_I2, _I4 = _constant(np.eye(2)), _constant(np.eye(4))
_H = _constant(np.eye(2, 4))
"""The identities and the measurement matrix (positions of the state x, y, vx, vy)."""


class _Filter:
    """Constant-velocity Kalman filter of one track."""

    def __init__(self, track_id: int, xy: NDArray[np.float64], radius: float, now: float, std: float) -> None:
        self.id, self.radius, self.time, self.seen, self.hits = track_id, radius, now, now, 1
        self.x = np.array([xy[0], xy[1], 0.0, 0.0])
        self.p = np.diag([std**2, std**2, 1.0, 1.0])  # speed unknown: 1 m/s std

    def predict(self, now: float, accel_std: float) -> None:
        dt = now - self.time
        if dt <= 0:
            return
        f = _I4.copy()
        f[0, 2] = f[1, 3] = dt
        g = np.array([[dt**2 / 2, 0], [0, dt**2 / 2], [dt, 0], [0, dt]])
        self.x = f @ self.x
        self.p = f @ self.p @ f.T + accel_std**2 * g @ g.T
        self.time = now

    def correct(self, xy: NDArray[np.float64], radius: float, std: float, now: float) -> None:
        s = _H @ self.p @ _H.T + std**2 * _I2
        k = self.p @ _H.T @ np.linalg.inv(s)
        self.x = self.x + k @ (xy - _H @ self.x)
        self.p = (_I4 - k @ _H) @ self.p
        self.radius = 0.8 * self.radius + 0.2 * radius
        self.seen, self.hits = now, self.hits + 1


@kernel
def clusters(
    order: NDArray[np.int64], ok: NDArray[np.bool_], xy: NDArray[np.float64], gap: float, min_points: int
) -> NDArray[np.int64]:
    """(C, 2) [first, end) ranges of `order` (beam indices in turn) that are clusters of at least
    `min_points` consecutive returns (`ok`), each within `gap` [m] of the one before it (xy (N, 2))."""
    out = np.empty((len(order) + 1, 2), np.int64)
    n, first, last = 0, -1, -1
    for i in range(len(order) + 1):
        b = order[i] if i < len(order) else -1
        valid = b >= 0 and ok[b]
        if valid and first >= 0 and np.hypot(xy[b, 0] - xy[last, 0], xy[b, 1] - xy[last, 1]) <= gap:
            last = b
            continue
        if first >= 0 and i - first >= min_points:
            out[n, 0], out[n, 1] = first, i
            n += 1
        first, last = (i, b) if valid else (-1, -1)
    return out[:n]


class LidarTracker:
    """Tracks movers in the scans of a robot on a known map (module docstring)."""

    def __init__(self, known: GridMap, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self.known = known
        self._clearance = free_distance(known.occupied) * known.resolution  # [m]
        self._filters: list[_Filter] = []
        self._next_id = 0

    def detections(self, pose: NDArray[np.float64], scan: Scan) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(centres (D, 2) [m], radii (D,) [m]) of the clusters of returns off the known map."""
        cfg = self.config
        r = np.asarray(scan.ranges, dtype=np.float64)
        ok = np.isfinite(r) & (r > 0)
        a = pose[2] + np.asarray(scan.angles)
        r = np.where(ok, r, 0.0)  # dropouts (inf, NaN) at the robot: no warning, never a detection
        xy = np.stack([pose[0] + r * np.cos(a), pose[1] + r * np.sin(a)], axis=1)
        cells, inside = self.known.spec.world_to_cell(xy)
        clear = np.zeros(len(r))
        clear[inside] = self._clearance[cells[inside, 0], cells[inside, 1]]
        ok &= inside & (clear > cfg.map_margin)
        gaps = np.flatnonzero(~ok)
        order = np.roll(np.arange(len(r)), -int(gaps[0])) if len(gaps) else np.arange(len(r))  # no cluster on the seam
        centres, radii = [], []
        for first, end in clusters(order, ok, xy, cfg.cluster_gap, cfg.min_points).tolist():
            pts = xy[order[first:end]]
            extent = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
            if extent <= cfg.max_extent:
                centroid = pts.mean(axis=0)
                sight = centroid - pose[:2]
                centres.append(centroid + sight / max(float(np.hypot(*sight)), 1e-9) * extent / 2)
                radii.append(extent / 2)
        return np.array(centres).reshape(-1, 2), np.array(radii)

    def update(self, pose: NDArray[np.float64], scan: Scan, now: float) -> list[Track]:
        """Take one scan seen from `pose` (3,) at `now` [s]; the confirmed tracks."""
        cfg = self.config
        centres, radii = self.detections(np.asarray(pose, dtype=np.float64), scan)
        for f in self._filters:
            f.predict(now, cfg.accel_std)
        used: set[int] = set()
        if self._filters and len(centres):
            predicted = np.array([f.x[:2] for f in self._filters])
            cost = np.hypot(*(predicted[:, None] - centres[None]).transpose(2, 0, 1))
            for i, j in zip(*linear_sum_assignment(cost), strict=True):
                if cost[i, j] <= cfg.gate:
                    self._filters[i].correct(centres[j], float(radii[j]), cfg.position_std, now)
                    used.add(int(j))
        for j in range(len(centres)):
            if j not in used:
                self._filters.append(_Filter(self._next_id, centres[j], float(radii[j]), now, cfg.position_std))
                self._next_id += 1
        self._filters = [f for f in self._filters if now - f.seen < cfg.max_age]
        return self.tracks()

    def tracks(self) -> list[Track]:
        """The confirmed tracks now."""
        return [
            Track(f.id, f.x[:2].copy(), f.x[2:].copy(), f.radius)
            for f in self._filters
            if f.hits >= self.config.min_hits
        ]


def track_rows(tracks: list[Track]) -> NDArray[np.float64]:
    """Tracks as rows (M, 5) [x, y, vx, vy, radius] (m, m/s), what the local planners take."""
    rows = [[*t.position, *t.velocity, t.radius] for t in tracks]
    return np.array(rows, dtype=np.float64).reshape(-1, 5)
