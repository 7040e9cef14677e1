"""Small geometric helpers shared across the package (angles, arcs, frames, distances to polylines)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn._jit import kernel
from navlearn.errors import InputError


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Angles [rad] wrapped to (-pi, pi]."""
    a = np.asarray(angle, dtype=np.float64)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def arc_lengths(points: ArrayLike) -> NDArray[np.float64]:
    """Distance [m] along a polyline (N, 2) to each of its points, 0 at the first."""
    xy = np.asarray(points, dtype=np.float64)
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])


def polyline_length(points: ArrayLike) -> float:
    """Length [m] of a polyline (N, 2): sum_k |p[k+1] - p[k]|, 0 for fewer than two points."""
    xy = np.asarray(points, dtype=np.float64)
    return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0


def route_point(route: NDArray[np.float64], u: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(the route's point at the fraction u of its length, the unit normal there: the tangent
    through its neighbours turned left)."""
    arc = arc_lengths(route)
    i = min(int(np.searchsorted(arc, u * arc[-1])), len(route) - 1)
    tangent = route[min(i + 1, len(route) - 1)] - route[max(i - 1, 0)]
    return route[i], np.array([-tangent[1], tangent[0]]) / max(float(np.hypot(*tangent)), 1e-9)


def integrate_arcs(poses: NDArray[np.float64], v: ArrayLike, w: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Exact pose after moving at constant (v [m/s], w [rad/s]) for t [s] from poses (..., 3);
    v, w and t broadcast against poses[..., 0]."""
    x, y, th = poses[..., 0], poses[..., 1], poses[..., 2]
    v, w, t = np.asarray(v, float), np.asarray(w, float), np.asarray(t, float)
    dth = w * t
    small = np.abs(w) < 1e-9
    w_safe = np.where(small, 1.0, w)
    # sin/cos of the arc; the straight-line limit where w ~ 0
    dx = np.where(small, v * t * np.cos(th), v / w_safe * (np.sin(th + dth) - np.sin(th)))
    dy = np.where(small, v * t * np.sin(th), -v / w_safe * (np.cos(th + dth) - np.cos(th)))
    return np.stack(np.broadcast_arrays(x + dx, y + dy, th + dth), axis=-1)


def to_robot_frame(points: NDArray[np.float64], pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """World points (N, 2) -> the frame of a robot at pose (3,) (x forward, y left), or of a
    grid whose origin is `pose` (x along its columns) [m]."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = points - pose[:2]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def cross_track_errors(poses: ArrayLike, reference: ArrayLike) -> NDArray[np.float64]:
    """Distance [m] from each pose to the reference polyline (M, 2) (to its point if M == 1)."""
    xy = np.asarray(poses, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] < 2:
        raise InputError(f"poses must have shape (N, 2) or (N, 3), got {xy.shape}")
    xy = xy[:, :2]
    ref = np.asarray(reference, dtype=np.float64)
    if ref.ndim != 2 or ref.shape[1] != 2 or len(ref) == 0:
        raise InputError(f"reference path must have shape (M, 2), M >= 1, got {ref.shape}")
    if len(ref) == 1:
        return np.hypot(*(xy - ref[0]).T)
    return _polyline_distances(np.ascontiguousarray(xy), np.ascontiguousarray(ref))


@kernel
def _polyline_distances(xy, ref):
    """Distance [m] from each point (N, 2) to the polyline (M >= 2, 2): the least over its
    segments a -> a + ab of |p - (a + u ab)|, u = clip((p - a) . ab / max(|ab|^2, 1e-12), 0, 1)."""
    out = np.empty(xy.shape[0])
    for i in range(xy.shape[0]):
        best = np.inf
        for j in range(ref.shape[0] - 1):
            ax, ay = ref[j, 0], ref[j, 1]
            abx, aby = ref[j + 1, 0] - ax, ref[j + 1, 1] - ay
            u = ((xy[i, 0] - ax) * abx + (xy[i, 1] - ay) * aby) / max(abx * abx + aby * aby, 1e-12)
            u = min(max(u, 0.0), 1.0)
            dx, dy = xy[i, 0] - (ax + u * abx), xy[i, 1] - (ay + u * aby)
            best = min(best, np.sqrt(dx * dx + dy * dy))
        out[i] = best
    return out
