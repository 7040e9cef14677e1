"""SLAM-like artefacts on a clean layout, so generated maps look like the maps robots build.

`slam_artefacts(occupied, unknown, resolution, rng, strength)` returns ROS occupancy values
(0 free, 100 occupied, -1 unknown) after, each scaled by `strength` in [0, 1]:

- an unknown border outside the outer walls (0.2-3 m a side: the map's unexplored exterior);
- glass: stretches of the outer wall the lidar saw through (free gaps), and lidar streaks: thin
  free rays from inside through doors and glass into unknown space, ending on a hit;
- unexplored regions: smooth blobs of unknown inside the building;
- ragged walls: obstacle edges grown or eaten by one cell at random, and broken walls (short
  runs of a wall lost to unknown);
- speckle: isolated occupied cells in free space (sensor noise, people, chair legs).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from navlearn.maps.grid import FREE, OCCUPIED, UNKNOWN
from navlearn.maps.layouts import cells_of

Mask = NDArray[np.bool_]


def slam_artefacts(
    occupied: Mask, unknown: Mask, resolution: float, rng: np.random.Generator, strength: float = 1.0
) -> NDArray[np.int8]:
    """ROS occupancy values of the layout (occupied, unknown [row, col]) with artefacts (module docstring)."""
    m = lambda v: cells_of(v, resolution)  # noqa: E731
    pads = [int(rng.uniform(0.0, 1.0) < strength) * m(rng.uniform(0.2, 3.0)) for _ in range(4)]
    pad = ((pads[0], pads[1]), (pads[2], pads[3]))
    occ = np.pad(occupied, pad)
    unk = np.pad(unknown, pad, constant_values=True)  # the border is unexplored
    interior = np.pad(np.ones_like(occupied), pad)
    free = ~occ & ~unk
    _ragged(occ, free, rng, 0.15 * strength)
    if strength > 0:
        _unexplored(unk, free, occ, interior, rng, resolution, strength)
        _broken(occ, unk, rng, resolution, int(rng.integers(0, 1 + round(12 * strength))))
        _streaks(occ, unk, free, rng, resolution, int(rng.integers(0, 1 + round(40 * strength))))
    free = ~occ & ~unk
    speckle = free & (rng.random(free.shape) < 4e-4 * strength)
    occ |= speckle
    data = np.full(occ.shape, FREE, np.int8)
    data[unk] = UNKNOWN
    data[occ] = OCCUPIED
    return data


def _ragged(occ: Mask, free: Mask, rng: np.random.Generator, p: float) -> None:
    """Grow obstacle edges into free space and eat edges of thick obstacles, each cell with chance p."""
    if p <= 0:
        return
    edge_out = ndimage.binary_dilation(occ) & free
    eroded = ndimage.binary_erosion(occ, iterations=2)
    edge_in = occ & ~ndimage.binary_erosion(occ) & ndimage.binary_dilation(eroded)  # edges of thick walls
    grow = edge_out & (rng.random(occ.shape) < p)
    eat = edge_in & (rng.random(occ.shape) < p)
    occ |= grow
    occ &= ~eat
    free &= ~grow
    free |= eat


def _unexplored(
    unk: Mask, free: Mask, occ: Mask, interior: Mask, rng: np.random.Generator, resolution: float, strength: float
) -> None:
    """Smooth unknown blobs inside the building (about 0-25 % of it)."""
    n = int(rng.integers(0, 1 + round(3 * strength)))
    if n == 0:
        return
    rows, cols = occ.shape
    sigma = cells_of(rng.uniform(1.0, 4.0), resolution)
    small = max(1, sigma // 4)
    noise = rng.standard_normal((max(2, rows // small), max(2, cols // small)))
    noise = ndimage.gaussian_filter(noise, 4.0, mode="wrap")
    field = ndimage.zoom(noise, (rows / noise.shape[0], cols / noise.shape[1]), order=1)[:rows, :cols]
    field = np.pad(field, ((0, rows - field.shape[0]), (0, cols - field.shape[1])), mode="edge")
    level = np.quantile(field, 1.0 - rng.uniform(0.03, 0.25) * strength)
    blob = (field > level) & interior
    unk |= blob
    occ &= ~blob
    free &= ~blob


def _broken(occ: Mask, unk: Mask, rng: np.random.Generator, resolution: float, count: int) -> None:
    """Short runs (0.1-0.6 m) of obstacle cells turned unknown at random edge cells."""
    cells = np.argwhere(occ & ~ndimage.binary_erosion(occ))
    if len(cells) == 0:
        return
    for r, c in cells[rng.integers(len(cells), size=count)]:
        half = cells_of(rng.uniform(0.05, 0.3), resolution)
        sl = (slice(max(0, r - half), r + half + 1), slice(max(0, c - half), c + half + 1))
        hit = occ[sl]
        unk[sl] |= hit
        occ[sl] = False


def _streaks(occ: Mask, unk: Mask, free: Mask, rng: np.random.Generator, resolution: float, count: int) -> None:
    """Free rays from free cells through doors, glass or unknown into unknown space, ending on a
    hit (an occupied cell) with chance 1/2; a ray that meets a wall there may pass it (glass)."""
    starts = np.argwhere(free)
    if len(starts) == 0 or count == 0:
        return
    rows, cols = occ.shape
    max_len = cells_of(8.0, resolution)
    for r, c in starts[rng.integers(len(starts), size=count)]:
        angle = rng.uniform(0, 2 * np.pi)
        n = int(rng.integers(max_len // 4, max_len + 1))
        t = np.arange(1, n)
        rr = np.rint(r + t * np.sin(angle)).astype(np.int64)
        cc = np.rint(c + t * np.cos(angle)).astype(np.int64)
        inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        rr, cc = rr[inside], cc[inside]
        if len(rr) == 0:
            continue
        glass = rng.random() < 0.3
        walls = np.flatnonzero(occ[rr, cc])
        stop = len(rr)
        if len(walls) and not glass:
            stop = int(walls[0])
        elif len(walls) > 1:
            stop = int(walls[1])
        ray_r, ray_c = rr[:stop], cc[:stop]
        crossed = unk[ray_r, ray_c] | (glass & occ[ray_r, ray_c])
        if not crossed.any():
            continue
        unk[ray_r, ray_c] = False
        occ[ray_r, ray_c] = False
        if rng.random() < 0.5 and stop < len(rr):
            occ[rr[stop], cc[stop]] = True
