"""Slow references for the simulator and DWA kernels."""

from __future__ import annotations

import math

import numpy as np


def reference_ray(
    occupied: np.ndarray, x: float, y: float, angle: float, max_range: float, step: float = 1e-3
) -> float:
    """March along a ray in tiny steps (grid frame, cells) until an occupied cell; inf if none."""
    dx, dy = math.cos(angle), math.sin(angle)
    t = 0.0
    while t <= max_range:
        ix, iy = math.floor(x + t * dx), math.floor(y + t * dy)
        if not (0 <= iy < occupied.shape[0] and 0 <= ix < occupied.shape[1]):
            return math.inf
        if occupied[iy, ix]:
            return t
        t += step
    return math.inf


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
