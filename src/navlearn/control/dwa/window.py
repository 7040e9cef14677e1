"""The dynamic window and the fixed candidate lattice.

The window is the set of velocities reachable within one control period from the current
(v, w) under the acceleration limits, intersected with the velocity limits. The lattice spans it
with n_v x n_w evenly spaced candidates (7 x 9 = 63 by default) in a fixed order: index
i = iv * n_w + iw, iv from the slowest v, iw from the most negative (clockwise) w. So index i
always means the same relative command, which is what the learned selector's action means.
Numba functions, so the planner's fused cycle kernel calls them too.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from navlearn._jit import kernel
from navlearn.control.kinematics import RobotProfile


@kernel
def window_bounds(v, w, v_min, v_max, w_max, acc_v, acc_w, dt):
    """(v_lo, v_hi, w_lo, w_hi) reachable in one period dt [s] from (v [m/s], w [rad/s]);
    a non-finite velocity counts as 0."""
    v = v if np.isfinite(v) else 0.0
    w = w if np.isfinite(w) else 0.0
    dv = acc_v * dt
    dw = acc_w * dt
    v_lo = min(max(v_min, v - dv), v_max)
    v_hi = max(min(v_max, v + dv), v_min)
    w_lo = min(max(-w_max, w - dw), w_max)
    w_hi = max(min(w_max, w + dw), -w_max)
    return v_lo, v_hi, w_lo, w_hi


@kernel
def fill_lattice(v_lo, v_hi, w_lo, w_hi, n_v, n_w, out):
    """Write the n_v * n_w commands [v, w] spanning the window into out (K, 2), in index order."""
    for iv in range(n_v):
        v = v_lo + (v_hi - v_lo) * iv / (n_v - 1) if n_v > 1 else v_lo
        for iw in range(n_w):
            w = w_lo + (w_hi - w_lo) * iw / (n_w - 1) if n_w > 1 else w_lo
            out[iv * n_w + iw, 0] = v
            out[iv * n_w + iw, 1] = w


def dynamic_window(profile: RobotProfile, velocity: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """(v_lo, v_hi, w_lo, w_hi) reachable in one period from velocity (2,) [m/s, rad/s]."""
    p = profile
    return window_bounds(float(velocity[0]), float(velocity[1]), p.v_min, p.v_max, p.w_max, p.acc_v, p.acc_w, p.dt)


def candidate_lattice(window: tuple[float, float, float, float], n_v: int, n_w: int) -> NDArray[np.float64]:
    """Commands (n_v * n_w, 2) [v, w] spanning the window in the fixed index order."""
    out = np.empty((n_v * n_w, 2))
    fill_lattice(*window, n_v, n_w, out)
    return out
