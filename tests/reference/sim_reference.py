"""Slow references for the simulator and DWA kernels."""

from __future__ import annotations

import math

import numpy as np


def _slab(x: float, y: float, dx: float, dy: float, x0: float, x1: float, y0: float, y1: float) -> tuple[float, float]:
    """Entry and exit distances of the ray into the box [x0, x1] x [y0, y1] (slab method)."""
    t_lo, t_hi = -math.inf, math.inf
    for p, d, lo, hi in ((x, dx, x0, x1), (y, dy, y0, y1)):
        if abs(d) < 1e-15:
            if not lo <= p <= hi:
                return math.inf, -math.inf
            continue
        a, b = (lo - p) / d, (hi - p) / d
        t_lo, t_hi = max(t_lo, min(a, b)), min(t_hi, max(a, b))
    return t_lo, t_hi


def reference_ray(occupied: np.ndarray, x: float, y: float, angle: float, max_range: float) -> float:
    """Exact distance (grid frame, cells) to the first occupied cell square along the ray, by
    intersecting the ray with every occupied cell; inf if none within max_range or if the ray
    leaves the grid first."""
    dx, dy = math.cos(angle), math.sin(angle)
    best = math.inf
    for iy, ix in np.argwhere(occupied):
        t_in, t_out = _slab(x, y, dx, dy, ix, ix + 1, iy, iy + 1)
        if t_in <= t_out and t_out >= 0:
            best = min(best, max(t_in, 0.0))
    _, t_leave = _slab(x, y, dx, dy, 0, occupied.shape[1], 0, occupied.shape[0])
    return best if best <= min(max_range, t_leave) else math.inf


def reference_footprint_hit(occupied: np.ndarray, x: float, y: float, r: float) -> bool:
    """Sample the disc densely: does any sample fall in an occupied cell or off the grid?"""
    for rho in np.linspace(0, r * (1 - 1e-9), 30):
        for a in np.linspace(0, 2 * np.pi, 120, endpoint=False):
            px, py = x + rho * math.cos(a), y + rho * math.sin(a)
            ix, iy = math.floor(px), math.floor(py)
            if not (0 <= iy < occupied.shape[0] and 0 <= ix < occupied.shape[1]) or occupied[iy, ix]:
                return True
    return False


def reference_clearance(points: np.ndarray, obstacles: np.ndarray, cap: float) -> np.ndarray:
    """Brute-force distance from each (K, T, 2+) point to the nearest obstacle, capped."""
    flat = points[..., :2].reshape(-1, 2)
    if len(obstacles) == 0:
        return np.full(points.shape[:2], cap)
    d = np.sqrt(((flat[:, None, :] - obstacles[None]) ** 2).sum(axis=2)).min(axis=1)
    return np.minimum(d, cap).reshape(points.shape[:2])
