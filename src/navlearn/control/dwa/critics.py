"""DWA critics. Each scores all K candidates at once and returns raw costs (K,); lower is better.

- obstacle: 1 / (clearance + 0.05), clearance [m] = the smallest distance from the footprint
  along the trajectory to a scan return, capped at `cap` (so open space costs the same);
- goal: distance [m] from the trajectory's end to the lookahead point on the path, plus
  `heading_weight` x |heading error at the end toward that point| / pi;
- speed: v_max - v [m/s];
- path: distance [m] from the trajectory's end to the global path polyline.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from navlearn.control.dwa import _kernels

OBSTACLE_EPS = 0.05
"""Offset [m] in the obstacle cost 1 / (clearance + eps): finite at contact."""


def obstacle_cost(min_clearance: NDArray[np.float64]) -> NDArray[np.float64]:
    """Obstacle cost from each candidate's minimum clearance (K,) [m] (negative: contact)."""
    return 1.0 / (np.maximum(min_clearance, 0.0) + OBSTACLE_EPS)


def goal_cost(
    trajectories: NDArray[np.float64], target: NDArray[np.float64], heading_weight: float
) -> NDArray[np.float64]:
    """Distance and heading error from each trajectory's end (K, T, 3) to the target (2,)."""
    end = trajectories[:, -1, :]
    d = target - end[:, :2]
    dist = np.hypot(d[:, 0], d[:, 1])
    err = np.abs(np.pi - np.mod(np.pi - (np.arctan2(d[:, 1], d[:, 0]) - end[:, 2]), 2 * np.pi))
    return dist + heading_weight * err / np.pi


def speed_cost(commands: NDArray[np.float64], v_max: float) -> NDArray[np.float64]:
    """v_max - v of each command (K, 2)."""
    return v_max - commands[:, 0]


def path_cost(trajectories: NDArray[np.float64], path_window: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from each trajectory's end to the nearby part of the global path."""
    return _kernels.point_to_polyline(np.ascontiguousarray(trajectories[:, -1, :2]), np.ascontiguousarray(path_window))
