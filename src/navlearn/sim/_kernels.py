"""Numba kernels of the simulator: lidar ray casting, occlusion by movers and footprint collision
(private)."""

from __future__ import annotations

import numpy as np

from navlearn._jit import inline_kernel, kernel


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


AXIS_EPS = 1e-9
"""A ray's direction component below this [-] is taken as 0 in the traversal (`_cast`)."""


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
        # one cell-by-cell traversal step from the current point; a component under AXIS_EPS
        # counts as 0 (cos(pi / 2) = 6e-17: on a cell's edge, a ray going back along it crept 1e-9 per pass)
        t_x = (((ix + 1) - x) / dx if dx > 0 else (ix - x) / dx) if abs(dx) > AXIS_EPS else np.inf
        t_y = (((iy + 1) - y) / dy if dy > 0 else (iy - y) / dy) if abs(dy) > AXIS_EPS else np.inf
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
def clearances(occupied, centre_distance, points, ox, oy, c, s, res, exact_within, out):
    """Distance [m] from each world point (N, 2) [m] to the nearest occupied cell square, into out
    (N,): exact where it may be within `exact_within` [m] (found among the squares that can lie
    within the centre distance + 1.5 cells); farther, or with no occupied cell at all, the distance
    between cell centres less half a cell; 0 inside an occupied cell or outside the grid.
    centre_distance [cells]: from each cell centre to the nearest occupied one; (ox, oy) [m] the
    grid's origin and (c, s) its yaw's cosine and sine; res [m/cell]."""
    rows, cols = occupied.shape
    for n in range(points.shape[0]):
        dx = points[n, 0] - ox
        dy = points[n, 1] - oy
        x = (c * dx + s * dy) / res
        y = (-s * dx + c * dy) / res
        if not (0.0 <= x < cols and 0.0 <= y < rows):
            out[n] = 0.0
            continue
        centre = centre_distance[int(np.floor(y)), int(np.floor(x))]
        out[n] = max(centre - 0.5, 0.0) * res
        if (centre - 1.5) * res > exact_within:
            continue
        reach = centre + 1.5
        best = reach * reach
        for iy in range(max(int(np.floor(y - reach)), 0), min(int(np.floor(y + reach)) + 1, rows)):
            ey = max(iy - y, 0.0, y - (iy + 1))
            if ey * ey > best:
                continue
            for ix in range(max(int(np.floor(x - reach)), 0), min(int(np.floor(x + reach)) + 1, cols)):
                if occupied[iy, ix]:
                    ex = max(ix - x, 0.0, x - (ix + 1))
                    best = min(best, ex * ex + ey * ey)
        if best < reach * reach:  # else no occupied cell at all
            out[n] = np.sqrt(best) * res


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


@inline_kernel
def _ray_disc(px, py, dx, dy, cx, cy, r):
    """Distance along the unit ray (p, d) to a disc's boundary (0 from inside), inf if missed."""
    ox, oy = cx - px, cy - py
    along = ox * dx + oy * dy
    perp2 = ox * ox + oy * oy - along * along
    if perp2 > r * r:
        return np.inf
    t = along - np.sqrt(r * r - perp2)
    if t >= 0.0:
        return t
    return 0.0 if along + np.sqrt(r * r - perp2) >= 0.0 else np.inf


@inline_kernel
def _ray_rect(px, py, dx, dy, rect):
    """Distance along the unit ray (p, d) to a rectangle (cx, cy, heading, half length, half
    width) by the slab method (0 from inside), inf if missed."""
    c, s = np.cos(rect[2]), np.sin(rect[2])
    ox, oy = px - rect[0], py - rect[1]
    lo = (c * ox + s * oy, -s * ox + c * oy)
    ld = (c * dx + s * dy, -s * dx + c * dy)
    half = (rect[3], rect[4])
    t0, t1 = 0.0, np.inf
    for k in range(2):
        if abs(ld[k]) < 1e-12:
            if abs(lo[k]) > half[k]:
                return np.inf
            continue
        a = (-half[k] - lo[k]) / ld[k]
        b = (half[k] - lo[k]) / ld[k]
        t0 = max(t0, min(a, b))
        t1 = min(t1, max(a, b))
    return t0 if t0 <= t1 else np.inf


@kernel
def occlude(poses, angles, discs, rects, max_range, out):
    """Shorten the ranges out (N, B) [m] of robots at world poses (N, 3) to the nearest mover
    each beam meets within max_range [m]: discs (P, 3) x, y, radius and rectangles (R, 5) x, y,
    heading, half length, half width [m, rad]."""
    for n in range(poses.shape[0]):
        px, py = poses[n, 0], poses[n, 1]
        for b in range(angles.shape[0]):
            a = poses[n, 2] + angles[b]
            dx, dy = np.cos(a), np.sin(a)
            best = out[n, b]
            for k in range(discs.shape[0]):
                best = min(best, _ray_disc(px, py, dx, dy, discs[k, 0], discs[k, 1], discs[k, 2]))
            for k in range(rects.shape[0]):
                best = min(best, _ray_rect(px, py, dx, dy, rects[k]))
            out[n, b] = best if best <= max_range else out[n, b]


@kernel
def rect_distances(xy, rects):
    """Distance [m] from each point (N, 2) to each rectangle (R, 5) (0 inside): (N, R)."""
    out = np.empty((xy.shape[0], rects.shape[0]))
    for n in range(xy.shape[0]):
        for k in range(rects.shape[0]):
            c, s = np.cos(rects[k, 2]), np.sin(rects[k, 2])
            ox, oy = xy[n, 0] - rects[k, 0], xy[n, 1] - rects[k, 1]
            ex = max(abs(c * ox + s * oy) - rects[k, 3], 0.0)
            ey = max(abs(-s * ox + c * oy) - rects[k, 4], 0.0)
            out[n, k] = np.sqrt(ex * ex + ey * ey)
    return out


@kernel
def count_finite(values):
    """Number of finite values of a contiguous array (any shape)."""
    n = 0
    for x in values.ravel():
        n += np.isfinite(x)
    return n


@kernel
def add_noise(ranges, draws, noise_std, noise_per_m, range_min, range_max):
    """In place, over the finite ranges of a contiguous array in C order, the k-th taking draws[k]
    (none: no noise): r + draws[k] (std already in the draws, noise_per_m 0), else
    r + draws[k] * max(noise_std, noise_per_m * r) (standard normal draws); then clipped to
    [range_min, range_max]. The same IEEE operations as numpy's masked form."""
    flat = ranges.ravel()
    k = 0
    for i in range(flat.shape[0]):
        r = flat[i]
        if not np.isfinite(r):
            continue
        if draws.shape[0]:
            r = r + draws[k] * max(noise_std, noise_per_m * r) if noise_per_m > 0.0 else r + draws[k]
            k += 1
        flat[i] = min(max(r, range_min), range_max)
