"""Numba kernels of the social-force pedestrian model (private; the model is in `sim/movers.py`).

Forces are accelerations [m/s^2] on each pedestrian i at position x_i with velocity v_i:

- goal (Helbing & Molnar 1995, eq. 2): (v0_i e_i - v_i) / tau, e_i the unit vector to the
  current waypoint;
- other agents j (Moussaid et al. 2009, Proc. R. Soc. B 276, eq. 2-3): with e_ij the unit vector
  from i to j, d_ij the centre distance, D = lambda (v_i - v_j) + e_ij, t = D / |D|, n = t turned
  left by 90 deg, theta the angle from t to e_ij, B = gamma |D|:
  f_ij = -A exp(-d_ij / B) [exp(-(n' B theta)^2) t + sign(theta) exp(-(n B theta)^2) n];
- walls, boxes and (when pedestrians react to it) the robot's body (Helbing & Molnar 1995,
  eq. 5, the exponential potential U0 exp(-d / R)): (U0 / R) exp(-d / R) away from the nearest
  point, d the distance from the pedestrian's centre to it (the model's pedestrians are points);
- group members (Moussaid et al. 2010, PLoS ONE 5, eq. 4-5): coherence beta_c toward the
  group's centre of mass while it is farther than (n_group - 1) / 2 m, repulsion beta_r per
  member closer than d0 centre to centre, away from it.

Integration: semi-implicit Euler (v += h f, speed capped at v_cap_i, then x += h v).
"""

from __future__ import annotations

import numpy as np

from navlearn._jit import inline_kernel, kernel


@inline_kernel
def _agent_force(px, py, vx, vy, qx, qy, ux, uy, a, gamma, lam, n, n_prime):
    """Moussaid et al. 2009 interaction of an agent at q with velocity u on one at p with v."""
    dx, dy = qx - px, qy - py
    d = np.sqrt(dx * dx + dy * dy)
    if d < 1e-9:
        return 0.0, 0.0
    ex, ey = dx / d, dy / d
    ix = lam * (vx - ux) + ex
    iy = lam * (vy - uy) + ey
    norm = np.sqrt(ix * ix + iy * iy)
    if norm < 1e-9:
        return 0.0, 0.0
    tx, ty = ix / norm, iy / norm
    nx, ny = -ty, tx
    theta = np.arctan2(tx * ey - ty * ex, tx * ex + ty * ey)  # angle from t to e_ij
    b = gamma * norm
    base = -a * np.exp(-d / b)
    along = base * np.exp(-((n_prime * b * theta) ** 2))
    side = base * np.sign(theta) * np.exp(-((n * b * theta) ** 2))
    return along * tx + side * nx, along * ty + side * ny


@inline_kernel
def _rect_nearest(px, py, rect):
    """Nearest point of a rectangle (cx, cy, heading, half length, half width) to (px, py)."""
    c, s = np.cos(rect[2]), np.sin(rect[2])
    lx = c * (px - rect[0]) + s * (py - rect[1])
    ly = -s * (px - rect[0]) + c * (py - rect[1])
    lx = min(max(lx, -rect[3]), rect[3])
    ly = min(max(ly, -rect[4]), rect[4])
    return rect[0] + c * lx - s * ly, rect[1] + s * lx + c * ly


@kernel
def social_forces(pos, vel, v0, targets, groups, robot, notice, wall_xy, grid, rects, params):
    """Accelerations (P, 2) [m/s^2] of P pedestrians (module docstring).

    pos, vel (P, 2) [m, m/s]; v0 (P,) desired speeds [m/s]; targets (P, 2) current waypoints [m];
    groups (P,) group ids (-1: alone); robot (5,) x, y, vx, vy, radius of the robot; notice (P,):
    each pedestrian's distance [m] between centres under which it treats the robot as an agent
    (inf: always, negative: never); wall_xy (rows, cols, 2) world xy [m] of the nearest
    occupied cell centre to each cell (NaN: none); grid (6,) origin x, y, cos, sin of its yaw,
    resolution [m], half a cell [m] (a wall's surface lies half a cell before its centre); rects
    (R, 5) boxes; params (11,): tau, A, gamma, lambda, n, n', U0, R, beta_c, beta_r, d0.
    """
    tau, a, gamma, lam, n, n_prime, u0, r_wall, beta_c, beta_r, d0 = params[:11]
    p_count = pos.shape[0]
    rows, cols = wall_xy.shape[0], wall_xy.shape[1]
    out = np.zeros((p_count, 2))
    for i in range(p_count):
        px, py, vx, vy = pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1]
        gx, gy = targets[i, 0] - px, targets[i, 1] - py
        dist = np.sqrt(gx * gx + gy * gy)
        ex, ey = (gx / dist, gy / dist) if dist > 1e-9 else (0.0, 0.0)
        fx = (v0[i] * ex - vx) / tau
        fy = (v0[i] * ey - vy) / tau
        for j in range(p_count):
            if j != i:
                qx, qy, ux, uy = pos[j, 0], pos[j, 1], vel[j, 0], vel[j, 1]
                ax, ay = _agent_force(px, py, vx, vy, qx, qy, ux, uy, a, gamma, lam, n, n_prime)
                fx += ax
                fy += ay
        wx, wy = px - robot[0], py - robot[1]
        dw = np.sqrt(wx * wx + wy * wy)
        if dw < notice[i]:  # the robot moves like an agent and is a body like an obstacle
            ax, ay = _agent_force(px, py, vx, vy, robot[0], robot[1], robot[2], robot[3], a, gamma, lam, n, n_prime)
            if dw > 1e-9:
                push = u0 / r_wall * np.exp(-max(dw - robot[4], 0.0) / r_wall)
                ax += push * wx / dw
                ay += push * wy / dw
            fx += ax
            fy += ay
        # nearest wall: the occupied cell centre nearest the pedestrian's cell
        lx = (grid[2] * (px - grid[0]) + grid[3] * (py - grid[1])) / grid[4]
        ly = (-grid[3] * (px - grid[0]) + grid[2] * (py - grid[1])) / grid[4]
        ix, iy = int(np.floor(lx)), int(np.floor(ly))
        if 0 <= ix < cols and 0 <= iy < rows and np.isfinite(wall_xy[iy, ix, 0]):
            wx, wy = px - wall_xy[iy, ix, 0], py - wall_xy[iy, ix, 1]
            dw = np.sqrt(wx * wx + wy * wy)
            if dw > 1e-9:
                push = u0 / r_wall * np.exp(-max(dw - grid[5], 0.0) / r_wall)
                fx += push * wx / dw
                fy += push * wy / dw
        for k in range(rects.shape[0]):
            qx, qy = _rect_nearest(px, py, rects[k])
            wx, wy = px - qx, py - qy
            dw = np.sqrt(wx * wx + wy * wy)
            if dw > 1e-9:
                push = u0 / r_wall * np.exp(-dw / r_wall)
                fx += push * wx / dw
                fy += push * wy / dw
        if groups[i] >= 0:
            cx, cy, members = 0.0, 0.0, 0
            for j in range(p_count):
                if groups[j] == groups[i]:
                    cx += pos[j, 0]
                    cy += pos[j, 1]
                    members += 1
                    if j != i:
                        rx, ry = px - pos[j, 0], py - pos[j, 1]
                        dr = np.sqrt(rx * rx + ry * ry)
                        if 1e-9 < dr < d0:
                            fx += beta_r * rx / dr
                            fy += beta_r * ry / dr
            cx, cy = cx / members - px, cy / members - py
            dc = np.sqrt(cx * cx + cy * cy)
            if dc > (members - 1) / 2 and dc > 1e-9:
                fx += beta_c * cx / dc
                fy += beta_c * cy / dc
        out[i, 0] = fx
        out[i, 1] = fy
    return out


@kernel
def integrate(pos, vel, force, v_cap, h):
    """Semi-implicit Euler in place: v += h f, |v| capped at v_cap (P,) [m/s], x += h v."""
    for i in range(pos.shape[0]):
        vx = vel[i, 0] + h * force[i, 0]
        vy = vel[i, 1] + h * force[i, 1]
        speed = np.sqrt(vx * vx + vy * vy)
        if speed > v_cap[i]:
            vx *= v_cap[i] / speed
            vy *= v_cap[i] / speed
        vel[i, 0], vel[i, 1] = vx, vy
        pos[i, 0] += h * vx
        pos[i, 1] += h * vy
