"""Numba kernel of the DWA obstacle critic (private)."""

from __future__ import annotations

import numpy as np

from navlearn._jit import kernel


@kernel
def trajectory_clearance(points, obstacles, cap):
    """Distance [m] from each trajectory point (K, T, 2 or more) to the nearest obstacle point
    (M, 2), capped at `cap` (obstacles farther than that do not matter). -> (K, T)."""
    k_n, t_n = points.shape[0], points.shape[1]
    out = np.empty((k_n, t_n))
    cap2 = cap * cap
    for k in range(k_n):
        for t in range(t_n):
            px = points[k, t, 0]
            py = points[k, t, 1]
            best = cap2
            for m in range(obstacles.shape[0]):
                dx = obstacles[m, 0] - px
                dy = obstacles[m, 1] - py
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best = d2
            out[k, t] = np.sqrt(best)
    return out
