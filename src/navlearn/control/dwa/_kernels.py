"""Numba kernels of the DWA critics (private). Inputs are finite: the planner drops non-finite
scan returns and poses before calling them, so fastmath is safe here."""

from __future__ import annotations

import numpy as np

from navlearn._jit import finite_kernel


@finite_kernel
def trajectory_clearance(points, obstacles, cap):
    """Distance [m] from each trajectory point (K, T, 2 or more) to the nearest obstacle point
    (M, 2), capped at `cap` (obstacles farther than that do not matter). -> (K, T)."""
    k_n, t_n = points.shape[0], points.shape[1]
    out = np.empty((k_n, t_n))
    ox = np.ascontiguousarray(obstacles[:, 0])
    oy = np.ascontiguousarray(obstacles[:, 1])
    cap2 = cap * cap
    for k in range(k_n):
        for t in range(t_n):
            px = points[k, t, 0]
            py = points[k, t, 1]
            best = cap2
            for m in range(ox.shape[0]):
                dx = ox[m] - px
                dy = oy[m] - py
                best = min(best, dx * dx + dy * dy)
            out[k, t] = np.sqrt(best)
    return out


@finite_kernel
def point_to_polyline(points, polyline):
    """Distance [m] from each point (K, 2) to a polyline (S, 2) (a single point if S == 1)."""
    out = np.empty(points.shape[0])
    s_n = polyline.shape[0]
    for k in range(points.shape[0]):
        px = points[k, 0]
        py = points[k, 1]
        best = np.inf if s_n > 1 else (px - polyline[0, 0]) ** 2 + (py - polyline[0, 1]) ** 2
        for s in range(s_n - 1):
            ax = polyline[s, 0]
            ay = polyline[s, 1]
            abx = polyline[s + 1, 0] - ax
            aby = polyline[s + 1, 1] - ay
            u = ((px - ax) * abx + (py - ay) * aby) / max(abx * abx + aby * aby, 1e-12)
            u = min(max(u, 0.0), 1.0)
            dx = px - ax - u * abx
            dy = py - ay - u * aby
            best = min(best, dx * dx + dy * dy)
        out[k] = np.sqrt(best)
    return out


@finite_kernel
def rollout_arcs(x0, y0, th0, commands, times):
    """Constant-command rollouts on exact arcs from (x0, y0, th0): commands (K, 2) [v, w],
    times (T,) [s] -> poses (K, T, 3). Same formulas as `navlearn.geometry.integrate_arcs`."""
    k_n, t_n = commands.shape[0], times.shape[0]
    out = np.empty((k_n, t_n, 3))
    s0 = np.sin(th0)
    c0 = np.cos(th0)
    for k in range(k_n):
        v = commands[k, 0]
        w = commands[k, 1]
        for t in range(t_n):
            tt = times[t]
            th = th0 + w * tt
            if abs(w) < 1e-9:
                out[k, t, 0] = x0 + v * tt * c0
                out[k, t, 1] = y0 + v * tt * s0
            else:
                out[k, t, 0] = x0 + v / w * (np.sin(th) - s0)
                out[k, t, 1] = y0 - v / w * (np.cos(th) - c0)
            out[k, t, 2] = th
    return out
