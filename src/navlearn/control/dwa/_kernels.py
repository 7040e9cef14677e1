"""Numba kernels of the DWA cycle (private). Inputs are finite: the planner replaces a
non-finite pose or velocity by 0 and drops non-finite scan returns before the math, so fastmath
is safe here. `cycle_geometry` computes in one call what every critic reads (window, lattice,
rollouts, clearance, validity); the fused cycle kernel (`navlearn.control.dwa.fused`) adds the
critics and the normalisation to it, without the numpy call overhead of a cycle built from
separate calls (BENCHMARKS.md)."""

from __future__ import annotations

import numpy as np

from navlearn._jit import finite_kernel
from navlearn.control.dwa.window import fill_lattice, window_bounds


@finite_kernel
def min_clearance(points, centre, obstacles, cap):
    """Smallest distance [m] from any point of each trajectory (K, T, 2 or more) to an obstacle
    point (M, 2), capped at `cap`. -> (K,).

    Obstacles are visited in order of their distance d from `centre` (the robot): a trajectory
    whose points all lie within rho of the centre cannot get closer than d - rho to them, so the
    scan of a trajectory stops once d - rho exceeds its best distance so far; an obstacle farther
    from the trajectory's bounding box than that best distance (with a relative margin of 1e-6 on
    the squares, against rounding) is skipped. Exact: only obstacles that cannot lower the minimum
    are left out; in clutter it visits a fraction of the (obstacle, point) pairs.
    """
    k_n, t_n = points.shape[0], points.shape[1]
    m_n = obstacles.shape[0]
    dist = np.empty(m_n)
    for m in range(m_n):
        dist[m] = np.sqrt((obstacles[m, 0] - centre[0]) ** 2 + (obstacles[m, 1] - centre[1]) ** 2)
    order = np.argsort(dist)
    ox = np.empty(m_n)
    oy = np.empty(m_n)
    od = np.empty(m_n)
    for i in range(m_n):
        ox[i] = obstacles[order[i], 0]
        oy[i] = obstacles[order[i], 1]
        od[i] = dist[order[i]]
    out = np.empty(k_n)
    for k in range(k_n):
        rho = 0.0
        x_lo, x_hi, y_lo, y_hi = points[k, 0, 0], points[k, 0, 0], points[k, 0, 1], points[k, 0, 1]  # finite
        for t in range(t_n):
            px, py = points[k, t, 0], points[k, t, 1]
            rho = max(rho, np.sqrt((px - centre[0]) ** 2 + (py - centre[1]) ** 2))
            x_lo, x_hi, y_lo, y_hi = min(x_lo, px), max(x_hi, px), min(y_lo, py), max(y_hi, py)
        best2 = cap * cap
        for m in range(m_n):
            gap = od[m] - rho
            if gap > 0.0 and gap * gap >= best2:
                break
            bx = max(x_lo - ox[m], ox[m] - x_hi, 0.0)
            by = max(y_lo - oy[m], oy[m] - y_hi, 0.0)
            if bx * bx + by * by > best2 * (1.0 + 1e-6):
                continue
            for t in range(t_n):
                dx = ox[m] - points[k, t, 0]
                dy = oy[m] - points[k, t, 1]
                best2 = min(best2, dx * dx + dy * dy)
        out[k] = np.sqrt(best2)
    return out


@finite_kernel
def rollout_arcs(x0, y0, th0, commands, times):
    """Constant-command rollouts on exact arcs from (x0, y0, th0): commands (K, 2) [v, w],
    times (T,) [s] -> poses (K, T, 3). Same formulas as `navlearn.geometry.integrate_arcs`.
    The sines of the headings depend on w alone, so a row takes them from the first row of the
    same w (a lattice has n_w distinct w: n_w x T sines instead of K x T)."""
    k_n, t_n = commands.shape[0], times.shape[0]
    out = np.empty((k_n, t_n, 3))
    sines = np.empty((k_n, t_n))
    cosines = np.empty((k_n, t_n))
    s0 = np.sin(th0)
    c0 = np.cos(th0)
    for k in range(k_n):
        v = commands[k, 0]
        w = commands[k, 1]
        first = k
        for j in range(k):
            if commands[j, 1] == w:
                first = j
                break
        if first == k:
            for t in range(t_n):
                sines[k, t] = np.sin(th0 + w * times[t])
                cosines[k, t] = np.cos(th0 + w * times[t])
        for t in range(t_n):
            tt = times[t]
            th = th0 + w * tt
            if abs(w) < 1e-9:
                out[k, t, 0] = x0 + v * tt * c0
                out[k, t, 1] = y0 + v * tt * s0
            else:
                out[k, t, 0] = x0 + v / w * (sines[first, t] - s0)
                out[k, t, 1] = y0 - v / w * (cosines[first, t] - c0)
            out[k, t, 2] = th
    return out


@finite_kernel
def scan_points(pose, ranges, angles, reach):
    """World xy (M, 2) of the finite, positive returns within `reach` [m] of the pose (3,)."""
    out = np.empty((ranges.shape[0], 2))
    m = 0
    for b in range(ranges.shape[0]):
        r = ranges[b]
        if np.isfinite(r) and 0.0 < r <= reach:
            a = pose[2] + angles[b]
            out[m, 0] = pose[0] + r * np.cos(a)
            out[m, 1] = pose[1] + r * np.sin(a)
            m += 1
    return out[:m]


@finite_kernel
def cycle_geometry(pose, velocity, ranges, angles, limits, times, n_v, n_w, cap, margin):
    """The critics' inputs of one DWA cycle. limits = [v_min, v_max, w_max, acc_v, acc_w, dt,
    radius]. Returns (commands (K, 2), trajectories (K, T, 3), min_clearance (K,) [m],
    valid (K,))."""
    v_min, v_max, w_max, acc_v, acc_w, dt, radius = limits
    v_lo, v_hi, w_lo, w_hi = window_bounds(velocity[0], velocity[1], v_min, v_max, w_max, acc_v, acc_w, dt)
    commands = np.empty((n_v * n_w, 2))
    fill_lattice(v_lo, v_hi, w_lo, w_hi, n_v, n_w, commands)
    traj = rollout_arcs(pose[0], pose[1], pose[2], commands, times)
    obstacles = scan_points(pose, ranges, angles, v_max * times[-1] + cap)
    centre = pose[:2].copy()
    min_clear = min_clearance(traj, centre, obstacles, cap) - radius
    here = min_clearance(centre.reshape(1, 1, 2), centre, obstacles, cap)[0] - radius
    # Within the margin already (a pushed robot, a moving obstacle), moves that do not get
    # closer stay valid, so the robot can leave rather than spin in recovery.
    threshold = min(margin, here - 1e-3)
    k_n = commands.shape[0]
    valid = np.empty(k_n, np.bool_)
    for k in range(k_n):
        stop = commands[k, 0] * commands[k, 0] / (2.0 * acc_v)
        valid[k] = min_clear[k] > threshold and min_clear[k] > 0.0 and stop <= max(min_clear[k], 0.0)
    return commands, traj, min_clear, valid


@finite_kernel
def track_path(path, arc, closest, lookahead, window_length, x, y):
    """Advance the tracked path index: the closest path point (N, 2) to (x, y) from lookahead [m]
    before the last one to 2 window lengths after it. Returns (closest index, lookahead target
    index, end index of the path window); `arc` (N,) is the cumulative arc length [m]."""
    n = path.shape[0]
    s0 = arc[closest]
    best = -1
    best_d = np.inf
    for i in range(n):
        if arc[i] < s0 - lookahead:
            continue
        if arc[i] > s0 + 2.0 * window_length and best >= 0:
            break
        d = (path[i, 0] - x) ** 2 + (path[i, 1] - y) ** 2
        if d < best_d:
            best_d = d
            best = i
    s = arc[best]
    target = best
    while target < n - 1 and arc[target] < s + lookahead:
        target += 1
    end = best
    while end < n - 1 and arc[end + 1] <= s + window_length:
        end += 1
    return best, target, max(end + 1, best + 2)
