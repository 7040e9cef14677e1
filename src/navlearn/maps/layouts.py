"""Layouts of the map families beyond the paper's two: warehouse aisles, office corridors, open
halls and houses (boolean occupancy [row, col], True = occupied, outer walls closed).

- ``warehouse``: parallel racks (0.8-1.6 m deep, solid or hollow) with aisles of 1.2-3 m, cross
  aisles, pallets in the open floor; hollow racks' interiors are returned as unknown, as a SLAM
  map shows them.
- ``office``: one or two long corridors (1.4-2.6 m) with rooms on both sides, one door each,
  desks and chairs in the rooms.
- ``hall``: a large open room with a grid of pillars, scattered clutter of many shapes and a few
  free-standing partition walls.
- ``house``: the BSP builder of `generate` with small rooms and narrower doors, plus diagonal
  walls cutting room corners.

All sizes are drawn from the rng in metres and converted at the map's resolution, so one layout
code serves 0.02-0.1 m cells.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

EXTRA_FAMILIES = ("warehouse", "office", "hall", "house")

Mask = NDArray[np.bool_]


def cells_of(metres: float, resolution: float) -> int:
    """A length [m] in whole cells of `resolution` [m], at least one."""
    return max(1, round(metres / resolution))


def outer_walls(rows: int, cols: int, wall: int) -> Mask:
    """An empty floor closed by walls `wall` cells thick."""
    occ = np.zeros((rows, cols), bool)
    occ[:wall, :] = occ[-wall:, :] = occ[:, :wall] = occ[:, -wall:] = True
    return occ


def draw_segment(occ: Mask, p: NDArray[np.float64], q: NDArray[np.float64], thickness: int) -> None:
    """Mark a straight wall from cell p to cell q (float [row, col]) `thickness` cells thick."""
    n = int(np.ceil(np.abs(q - p).max())) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = np.rint(p + t * (q - p)).astype(np.int64)
    half = thickness // 2
    for dr in range(-half, thickness - half):
        for dc in range(-half, thickness - half):
            r, c = pts[:, 0] + dr, pts[:, 1] + dc
            ok = (r >= 0) & (r < occ.shape[0]) & (c >= 0) & (c < occ.shape[1])
            occ[r[ok], c[ok]] = True


def random_shape(rng: np.random.Generator, resolution: float) -> Mask:
    """One clutter footprint: box, disc, L, ring segment or a random convex-ish blob (0.2-1.4 m)."""
    m = lambda v: cells_of(v, resolution)  # noqa: E731
    kind = rng.integers(5)
    if kind == 0:
        return np.ones((m(rng.uniform(0.2, 1.2)), m(rng.uniform(0.2, 1.4))), bool)
    if kind == 1:
        r = m(rng.uniform(0.1, 0.4))
        yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
        return yy**2 + xx**2 <= r**2
    if kind == 2:
        a, b, t = m(rng.uniform(0.5, 1.4)), m(rng.uniform(0.5, 1.4)), m(rng.uniform(0.1, 0.4))
        shape = np.zeros((a, b), bool)
        shape[:, :t] = True
        shape[-t:, :] = True
        return shape
    if kind == 3:
        r = m(rng.uniform(0.3, 0.7))
        yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
        d = np.hypot(yy, xx)
        return (d <= r) & (d >= 0.6 * r) & (yy >= 0)
    r = m(rng.uniform(0.2, 0.7))
    angles = np.sort(rng.uniform(0, 2 * np.pi, 7))
    radii = r * rng.uniform(0.5, 1.0, 7)
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    theta = np.arctan2(yy, xx) % (2 * np.pi)
    limit = np.interp(theta, angles, radii, period=2 * np.pi)
    return np.hypot(yy, xx) <= limit


def scatter(occ: Mask, rng: np.random.Generator, resolution: float, count: int, keep_clear: Mask | None = None) -> None:
    """Place `count` random shapes anywhere on the floor (not over `keep_clear`)."""
    rows, cols = occ.shape
    for _ in range(count):
        shape = random_shape(rng, resolution)
        h, w = shape.shape
        if h >= rows - 2 or w >= cols - 2:
            continue
        r, c = int(rng.integers(0, rows - h)), int(rng.integers(0, cols - w))
        if keep_clear is not None and keep_clear[r : r + h, c : c + w][shape].any():
            continue
        occ[r : r + h, c : c + w] |= shape


def warehouse(rows: int, cols: int, resolution: float, rng: np.random.Generator) -> tuple[Mask, Mask]:
    """Racks in rows with aisles and cross aisles; (occupied, unknown)."""
    m = lambda v: cells_of(v, resolution)  # noqa: E731
    wall = m(rng.uniform(0.1, 0.3))
    occ, unknown = outer_walls(rows, cols, wall), np.zeros((rows, cols), bool)
    transpose = rng.random() < 0.5
    if transpose:
        occ, unknown = occ.T.copy(), unknown.T.copy()
    n_rows, n_cols = occ.shape
    depth, aisle = m(rng.uniform(0.8, 1.6)), m(rng.uniform(1.2, 3.0))
    start = m(rng.uniform(0.8, 2.5))
    end_margin = m(rng.uniform(0.8, 2.5))
    cross = sorted(rng.uniform(0.2, 0.8, int(rng.integers(0, 3))))
    cross_w = m(rng.uniform(1.2, 3.0))
    hollow = rng.random() < 0.6
    r = start
    while r + depth < n_rows - end_margin:
        c0, c1 = start, n_cols - end_margin
        cuts = [c0] + [int(c0 + f * (c1 - c0)) for f in cross] + [c1]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            a2, b2 = (a + cross_w // 2 if a != c0 else a), (b - cross_w // 2 if b != c1 else b)
            if b2 - a2 < m(1.0):
                continue
            occ[r : r + depth, a2:b2] = True
            edge = max(1, m(0.05))
            if hollow and depth > 2 * edge + 1:
                unknown[r + edge : r + depth - edge, a2 + edge : b2 - edge] = True
                occ[r + edge : r + depth - edge, a2 + edge : b2 - edge] = False
        r += depth + aisle + (int(rng.integers(-m(0.3), m(0.3) + 1)) if m(0.3) > 0 else 0)
    free_floor = ~occ
    free_floor[:, start : n_cols - end_margin] &= False
    scatter(occ, rng, resolution, int(rng.integers(2, 12)), keep_clear=~free_floor)
    if transpose:
        occ, unknown = occ.T.copy(), unknown.T.copy()
    return occ, unknown


def office(rows: int, cols: int, resolution: float, rng: np.random.Generator) -> tuple[Mask, Mask]:
    """Corridors with rooms on both sides, one door per room; (occupied, no unknown)."""
    m = lambda v: cells_of(v, resolution)  # noqa: E731
    wall = m(rng.uniform(0.08, 0.25))
    occ = outer_walls(rows, cols, wall)
    transpose = rows > cols
    if transpose:
        occ = occ.T.copy()
    n_rows, n_cols = occ.shape
    corridor, door = m(rng.uniform(1.4, 2.6)), m(rng.uniform(0.8, 1.2))
    n_corr = 2 if n_rows > m(16.0) and rng.random() < 0.6 else 1
    centres = [int(n_rows * (i + 1) / (n_corr + 1)) for i in range(n_corr)]
    keep = np.zeros_like(occ)
    walls_at: list[int] = []
    for cr in centres:
        lo, hi = cr - corridor // 2, cr - corridor // 2 + corridor
        walls_at += [lo - wall, hi]
        keep[lo:hi, :] = True
    bands = [wall] + sorted(walls_at) + [n_rows - wall]
    for w_at in walls_at:
        occ[w_at : w_at + wall, wall:-wall] = True
    for a, b in zip(bands[::2], bands[1::2], strict=True):  # room bands between corridor walls
        lo, hi = (a if a == wall else a + wall), b
        if hi - lo < m(1.5):
            continue
        c = wall
        while c < n_cols - wall - m(2.0):
            width = m(rng.uniform(2.5, 5.5))
            c_end = min(c + width, n_cols - wall)
            if c_end < n_cols - wall:
                occ[lo:hi, c_end : c_end + wall] = True
            for edge in (lo - wall, hi):  # doors onto the corridor wall(s) bounding the band
                if edge in walls_at and c_end - c > door + 2 * wall:
                    pos = int(rng.integers(c + wall, c_end - door - wall + 1))
                    occ[edge : edge + wall, pos : pos + door] = False
                    keep[max(0, edge - door) : edge + wall + door, pos : pos + door] = True
            n_items = int(rng.integers(0, 4))
            room = np.zeros_like(occ)
            room[lo:hi, c:c_end] = True
            for _ in range(n_items):
                shape = random_shape(rng, resolution)
                h, w = shape.shape
                if h >= hi - lo - 2 or w >= c_end - c - 2:
                    continue
                r0, c0 = int(rng.integers(lo + 1, hi - h)), int(rng.integers(c + 1, c_end - w))
                if not keep[r0 : r0 + h, c0 : c0 + w][shape].any():
                    occ[r0 : r0 + h, c0 : c0 + w] |= shape
            c = c_end + wall
    if transpose:
        occ = occ.T.copy()
    return occ, np.zeros_like(occ)


def hall(rows: int, cols: int, resolution: float, rng: np.random.Generator) -> tuple[Mask, Mask]:
    """An open hall: pillar grid, partitions, clutter of many shapes; (occupied, no unknown)."""
    m = lambda v: cells_of(v, resolution)  # noqa: E731
    occ = outer_walls(rows, cols, m(rng.uniform(0.1, 0.3)))
    if rng.random() < 0.7:
        spacing, side = m(rng.uniform(3.0, 8.0)), m(rng.uniform(0.2, 0.6))
        off_r, off_c = int(rng.integers(side, spacing)), int(rng.integers(side, spacing))
        for r in range(off_r, rows - side, spacing):
            for c in range(off_c, cols - side, spacing):
                occ[r : r + side, c : c + side] = True
    for _ in range(int(rng.integers(0, 5))):
        p = rng.uniform([0, 0], [rows, cols])
        angle, length = rng.uniform(0, np.pi), m(rng.uniform(1.0, 6.0))
        q = p + length * np.array([np.sin(angle), np.cos(angle)])
        draw_segment(occ, p, q, max(1, m(rng.uniform(0.03, 0.15))))
    area_m2 = rows * cols * resolution**2
    scatter(occ, rng, resolution, int(area_m2 * rng.uniform(0.01, 0.06)))
    return occ, np.zeros_like(occ)


def diagonal_walls(occ: Mask, rng: np.random.Generator, resolution: float, count: int) -> None:
    """Thin walls at random angles (0.02-0.15 m thick, 1-5 m long), e.g. across room corners."""
    rows, cols = occ.shape
    for _ in range(count):
        p = rng.uniform([0, 0], [rows, cols])
        angle = rng.choice([np.pi / 4, 3 * np.pi / 4, rng.uniform(0, np.pi)])
        length = cells_of(rng.uniform(1.0, 5.0), resolution)
        q = p + length * np.array([np.sin(angle), np.cos(angle)])
        draw_segment(occ, p, q, max(1, cells_of(rng.uniform(0.02, 0.15), resolution)))
