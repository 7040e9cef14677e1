"""Numba kernels of the simulator: lidar ray casting and footprint collision (private)."""

from __future__ import annotations

import numpy as np

from navlearn._jit import kernel


@kernel
def raycast(occupied, free_distance, poses, angles, max_range, out):
    """Exact grid traversal (Amanatides & Woo) of every beam of every robot, skipping ahead
    through free space.

    occupied: bool [row, col]; free_distance: distance [cells] from each cell centre to the
    nearest occupied cell centre (a Euclidean distance transform); poses (N, 3): x, y [cells] in
    the grid frame (origin at the lower-left corner of cell (0, 0)) and heading [rad]; angles (B,)
    beam angles relative to the heading [rad]; max_range [cells]. Writes out (N, B): distance
    [cells] to the first occupied cell boundary, or inf when nothing is hit within max_range
    (leaving the grid is no hit). From a point in a cell whose centre is d from the nearest
    occupied centre, no occupied cell is nearer than d - sqrt(2) (half a diagonal on either
    side), so the ray jumps that far before traversing cell by cell again: the result is the
    traversal's, in far fewer steps in open space.
    """
    rows, cols = occupied.shape
    for n in range(poses.shape[0]):
        for b in range(angles.shape[0]):
            a = poses[n, 2] + angles[b]
            out[n, b] = _cast(
                occupied, free_distance, poses[n, 0], poses[n, 1], np.cos(a), np.sin(a), max_range, rows, cols
            )


@kernel
def _cast(occupied, free_distance, x0, y0, dx, dy, max_range, rows, cols):
    t = 0.0
    while t <= max_range:
        x = x0 + t * dx
        y = y0 + t * dy
        ix = int(np.floor(x))
        iy = int(np.floor(y))
        if ix < 0 or iy < 0 or ix >= cols or iy >= rows:
            return np.inf
        if occupied[iy, ix]:
            return t
        skip = free_distance[iy, ix] - 1.4143
        if skip > 1.0:
            t += skip
            continue
        # one cell-by-cell traversal step from the current point
        t_x = (((ix + 1) - x) / dx if dx > 0 else (ix - x) / dx) if dx != 0 else np.inf
        t_y = (((iy + 1) - y) / dy if dy > 0 else (iy - y) / dy) if dy != 0 else np.inf
        step = min(t_x, t_y)
        ix_next = ix + (0 if t_x > step else (1 if dx > 0 else -1))
        iy_next = iy + (0 if t_y > step else (1 if dy > 0 else -1))
        t += step
        if ix_next < 0 or iy_next < 0 or ix_next >= cols or iy_next >= rows:
            return np.inf
        if occupied[iy_next, ix_next]:
            return t if t <= max_range else np.inf
        t += 1e-9  # into the next cell
    return np.inf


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
