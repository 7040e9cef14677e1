"""The 8 symmetries of the square (rotations by 90 degrees and reflections) on S x S inputs, with
the action labels remapped: a transform moves cell (r, c) and every move (dr, dc) the same way,
so the expert's next move in the transformed input is the transformed move."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from navlearn.planning.base import DIRECTIONS

_DELTA_TO_ACTION = {(int(dr), int(dc)): k for k, (dr, dc) in enumerate(DIRECTIONS)}


def transform_array(x: NDArray[np.generic], t: int) -> NDArray[np.generic]:
    """Apply symmetry t (0..7) to the last two axes [row, col]: t % 4 quarter turns (np.rot90),
    then a transpose when t >= 4."""
    y = np.rot90(x, k=t % 4, axes=(-2, -1))
    if t >= 4:
        y = np.swapaxes(y, -2, -1)
    return np.ascontiguousarray(y)


INVERSE = (0, 3, 2, 1, 4, 5, 6, 7)
"""INVERSE[t]: the symmetry undoing t (quarter turns reverse; reflections are their own)."""


def transform_cells(cells: NDArray[np.int64], size: int, t: int) -> NDArray[np.int64]:
    """Where symmetry t puts cells (N, 2) of an S x S grid (the same map as `transform_array`)."""
    r, c = cells[:, 0].copy(), cells[:, 1].copy()
    for _ in range(t % 4):  # np.rot90 (counter-clockwise): (r, c) -> (S - 1 - c, r)
        r, c = size - 1 - c, r
    if t >= 4:
        r, c = c, r
    return np.stack([r, c], axis=1)


def remap_actions(actions: NDArray[np.int64], t: int) -> NDArray[np.int64]:
    """The action labels after symmetry t: each move's (dr, dc) transformed like a cell offset."""
    deltas = DIRECTIONS[np.asarray(actions, dtype=np.int64)]
    moved = transform_cells(deltas, 1, t) - transform_cells(np.zeros_like(deltas), 1, t)
    return np.array([_DELTA_TO_ACTION[(int(a), int(b))] for a, b in moved], np.int64)


ACTION_MAPS = np.stack([remap_actions(np.arange(8), t) for t in range(8)])
"""ACTION_MAPS[t, a]: action a after symmetry t."""


def remap_move_masks(masks: np.ndarray, t: int) -> np.ndarray:
    """Optimal-move bit masks (uint8) after symmetry t: bit k moves to bit ACTION_MAPS[t, k]."""
    out = np.zeros_like(masks)
    for k in range(8):
        out |= (((masks >> k) & 1) << ACTION_MAPS[t, k]).astype(masks.dtype)
    return out
