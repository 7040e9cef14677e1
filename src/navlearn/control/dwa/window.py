"""The dynamic window and the fixed candidate lattice.

The window is the set of velocities reachable within one control period from the current
(v, w) under the acceleration limits, intersected with the velocity limits. The lattice spans it
with n_v x n_w evenly spaced candidates (7 x 9 = 63 by default) in a fixed order: index
i = iv * n_w + iw, iv from the slowest v, iw from the most negative (clockwise) w. So index i
always means the same relative command, which is what the learned selector's action means.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from navlearn.control.kinematics import RobotProfile


def dynamic_window(profile: RobotProfile, velocity: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """(v_lo, v_hi, w_lo, w_hi) reachable in one period from velocity (2,) [m/s, rad/s]."""
    v, w = float(velocity[0]), float(velocity[1])
    v = v if np.isfinite(v) else 0.0
    w = w if np.isfinite(w) else 0.0
    dv, dw = profile.acc_v * profile.dt, profile.acc_w * profile.dt
    v_lo = min(max(profile.v_min, v - dv), profile.v_max)
    v_hi = max(min(profile.v_max, v + dv), profile.v_min)
    w_lo = min(max(-profile.w_max, w - dw), profile.w_max)
    w_hi = max(min(profile.w_max, w + dw), -profile.w_max)
    return v_lo, v_hi, w_lo, w_hi


def candidate_lattice(window: tuple[float, float, float, float], n_v: int, n_w: int) -> NDArray[np.float64]:
    """Commands (n_v * n_w, 2) [v, w] spanning the window in the fixed index order."""
    v_lo, v_hi, w_lo, w_hi = window
    v = np.linspace(v_lo, v_hi, n_v)
    w = np.linspace(w_lo, w_hi, n_w)
    vv, ww = np.meshgrid(v, w, indexing="ij")
    return np.stack([vv.ravel(), ww.ravel()], axis=1)
