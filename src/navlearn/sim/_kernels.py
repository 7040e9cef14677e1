"""Numba kernels of the simulator: lidar ray casting and footprint collision (private)."""

from __future__ import annotations

import numpy as np

from navlearn._jit import kernel


@kernel
def raycast(occupied, poses, angles, max_range, out):
    """Exact grid traversal (Amanatides & Woo) of every beam of every robot.

    occupied: bool [row, col]; poses (N, 3): x, y [cells] in the grid frame (origin at the
    lower-left corner of cell (0, 0)) and heading [rad]; angles (B,) beam angles relative to the
    heading [rad]; max_range [cells]. Writes out (N, B): distance [cells] to the first occupied
    cell boundary, or inf when nothing is hit within max_range (leaving the grid is no hit).
    """
    rows, cols = occupied.shape
    for n in range(poses.shape[0]):
        x0 = poses[n, 0]
        y0 = poses[n, 1]
        for b in range(angles.shape[0]):
            a = poses[n, 2] + angles[b]
            dx = np.cos(a)
            dy = np.sin(a)
            ix = int(np.floor(x0))
            iy = int(np.floor(y0))
            step_x = 1 if dx > 0 else -1
            step_y = 1 if dy > 0 else -1
            t_delta_x = abs(1.0 / dx) if dx != 0 else np.inf
            t_delta_y = abs(1.0 / dy) if dy != 0 else np.inf
            t_max_x = ((ix + (dx > 0)) - x0) / dx if dx != 0 else np.inf
            t_max_y = ((iy + (dy > 0)) - y0) / dy if dy != 0 else np.inf
            t = 0.0
            hit = np.inf
            while t <= max_range:
                if ix < 0 or iy < 0 or ix >= cols or iy >= rows:
                    break
                if occupied[iy, ix]:
                    hit = t
                    break
                if t_max_x < t_max_y:
                    t = t_max_x
                    t_max_x += t_delta_x
                    ix += step_x
                else:
                    t = t_max_y
                    t_max_y += t_delta_y
                    iy += step_y
            out[n, b] = hit if hit <= max_range else np.inf


@kernel
def footprint_hits(occupied, centres, radius):
    """For each circle centre (N, 2) [cells, grid frame] of radius [cells], whether it overlaps an
    occupied cell square (exact point-to-square distance) or leaves the grid."""
    rows, cols = occupied.shape
    out = np.zeros(centres.shape[0], np.bool_)
    r2 = radius * radius
    for n in range(centres.shape[0]):
        x = centres[n, 0]
        y = centres[n, 1]
        if x - radius < 0 or y - radius < 0 or x + radius > cols or y + radius > rows:
            out[n] = True
            continue
        for iy in range(int(np.floor(y - radius)), int(np.floor(y + radius)) + 1):
            if out[n]:
                break
            for ix in range(int(np.floor(x - radius)), int(np.floor(x + radius)) + 1):
                if iy < 0 or ix < 0 or iy >= rows or ix >= cols or not occupied[iy, ix]:
                    continue
                ex = max(ix - x, 0.0, x - (ix + 1))
                ey = max(iy - y, 0.0, y - (iy + 1))
                if ex * ex + ey * ey < r2:
                    out[n] = True
                    break
    return out
