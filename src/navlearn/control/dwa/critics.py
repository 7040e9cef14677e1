"""DWA critics. Each scores all K candidates at once and returns raw costs (K,); lower is better.

- obstacle: 1 / (clearance + 0.05), clearance [m] = the smallest distance from the footprint
  along the trajectory to a scan return, capped at the clearance cap (open space costs the same);
- goal: distance [m] from the trajectory's end to the lookahead point on the path, plus
  `heading_weight` x |heading error at the end toward that point| / pi;
- speed: v_max - v [m/s];
- path: distance [m] from the trajectory's end to the global path polyline.
Numba functions, so the planner's fused cycle kernel calls them too.
"""

from __future__ import annotations

import numpy as np

from navlearn._jit import finite_kernel

OBSTACLE_EPS = 0.05
"""Offset [m] in the obstacle cost 1 / (clearance + eps): finite at contact."""


@finite_kernel
def obstacle_cost(min_clearance):
    """Obstacle cost from each candidate's minimum clearance (K,) [m] (negative: contact)."""
    return 1.0 / (np.maximum(min_clearance, 0.0) + OBSTACLE_EPS)


@finite_kernel
def goal_cost(trajectories, target, heading_weight):
    """Distance and heading error from each trajectory's end (K, T, 3) to the target (2,)."""
    k_n, last = trajectories.shape[0], trajectories.shape[1] - 1
    out = np.empty(k_n)
    for k in range(k_n):
        dx = target[0] - trajectories[k, last, 0]
        dy = target[1] - trajectories[k, last, 1]
        err = np.arctan2(dy, dx) - trajectories[k, last, 2]
        err = abs(np.arctan2(np.sin(err), np.cos(err)))
        out[k] = np.sqrt(dx * dx + dy * dy) + heading_weight * err / np.pi
    return out


@finite_kernel
def speed_cost(commands, v_max):
    """v_max - v of each command (K, 2)."""
    return v_max - commands[:, 0]


@finite_kernel
def path_cost(trajectories, polyline):
    """Distance [m] from each trajectory's end (K, T, 3) to a polyline (S, 2) (a point if S = 1)."""
    k_n, last = trajectories.shape[0], trajectories.shape[1] - 1
    s_n = polyline.shape[0]
    out = np.empty(k_n)
    for k in range(k_n):
        px = trajectories[k, last, 0]
        py = trajectories[k, last, 1]
        best = (px - polyline[0, 0]) ** 2 + (py - polyline[0, 1]) ** 2
        for s in range(s_n - 1):
            ax = polyline[s, 0]
            ay = polyline[s, 1]
            abx = polyline[s + 1, 0] - ax
            aby = polyline[s + 1, 1] - ay
            u = min(max(((px - ax) * abx + (py - ay) * aby) / max(abx * abx + aby * aby, 1e-12), 0.0), 1.0)
            dx = px - ax - u * abx
            dy = py - ay - u * aby
            best = min(best, dx * dx + dy * dy)
        out[k] = np.sqrt(best)
    return out
