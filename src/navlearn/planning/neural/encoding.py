"""The neural planner's 5-channel input: a square crop of the costmap around the start-goal
region, resampled to S x S.

Channels: 0 obstacle occupancy (not traversable: Nav2 cost >= 253 or off the map), 1 normalised
cost (cost / 252, 1 where not traversable), 2 unknown mask (cost 255 or off the map), 3 current
position (one-hot), 4 goal position (one-hot).

Resampling rule. The window is a square of side S * k fine cells, k = ceil(needed / S) >= 1,
centred on the start-goal bounding box plus a margin; coarse cell (i, j) covers the k x k fine
block from (r0 + i k, c0 + j k). Every channel is the block's *maximum*: a coarse cell is free
only if all its fine cells are traversable, so thin walls (even one cell thick) always survive,
and a gap survives when it is at least 2k - 1 traversable fine cells wide (narrow doors: the
robot-inflated costmap's doors are ~10-16 cells at 0.05 m, so k <= 4 keeps them). With k = 1 the
encoding is exact. A coarse path with no corner cutting maps back (`to_fine_path`) to a fine
8-connected path through fully traversable blocks, so it is collision-free on the original
costmap and obeys its corner rule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.config import check_kinds, check_range
from navlearn.maps.costmap import INSCRIBED, MAX_NON_OBSTACLE, NO_INFORMATION, Costmap
from navlearn.planning.neural import MAX_WINDOW
from navlearn.planning.neural._kernels import block_max, join_points

N_CHANNELS = 5


@dataclass(frozen=True)
class EncodingConfig:
    """Input encoding settings."""

    size: int = 192
    """S: side of the input [coarse cells]."""
    margin_m: float = 1.0
    """Margin around the start-goal bounding box [m]."""

    def __post_init__(self) -> None:
        check_kinds("EncodingConfig", self)
        check_range("EncodingConfig", "size", self.size, 8, MAX_WINDOW)
        check_range("EncodingConfig", "margin_m", self.margin_m, 0.0)


@dataclass(frozen=True)
class Window:
    """A crop of a fine grid: coarse cell (i, j) is the fine block rows r0 + i k .. r0 + i k + k - 1,
    cols c0 + j k .. c0 + j k + k - 1 (fine indices may fall off the map)."""

    r0: int
    c0: int
    k: int
    size: int

    def to_coarse(self, cells: ArrayLike) -> NDArray[np.int64]:
        """Fine (row, col) cells (N, 2) -> coarse cells (N, 2) (floor division)."""
        rc = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        return np.stack([(rc[:, 0] - self.r0) // self.k, (rc[:, 1] - self.c0) // self.k], axis=1)

    def block_centre(self, coarse: ArrayLike) -> NDArray[np.int64]:
        """Fine cell at the centre of each coarse cell's block (N, 2)."""
        ij = np.asarray(coarse, dtype=np.int64).reshape(-1, 2)
        h = self.k // 2
        return np.stack([self.r0 + ij[:, 0] * self.k + h, self.c0 + ij[:, 1] * self.k + h], axis=1)


def make_window(
    shape: tuple[int, int], start: ArrayLike, goal: ArrayLike, resolution: float, config: EncodingConfig
) -> Window:
    """The window of the start and goal fine cells on a grid of `shape` [rows, cols]."""
    s, g = np.asarray(start, dtype=np.int64), np.asarray(goal, dtype=np.int64)
    margin = int(math.ceil(config.margin_m / resolution))
    lo, hi = np.minimum(s, g) - margin, np.maximum(s, g) + margin
    needed = int((hi - lo).max()) + 1
    k = max(1, math.ceil(needed / config.size))
    side = config.size * k
    centre = (lo + hi) // 2
    r0, c0 = (int(v) for v in centre - side // 2)
    return Window(r0, c0, k, config.size)


def map_window(shape: tuple[int, int], size: int) -> Window:
    """The window of side `size` [coarse cells] over a whole grid of `shape` [rows, cols], centred
    on it (k = ceil(longest side / size))."""
    k = max(1, math.ceil(max(shape) / size))
    side = size * k
    return Window((shape[0] - side) // 2, (shape[1] - side) // 2, k, size)


def coarse_costs(costmap: Costmap, window: Window) -> NDArray[np.uint8]:
    """The window's coarse grid (S, S): the maximum Nav2 cost of each k x k block, off-map cells
    counting as unknown (255). A coarse cell is traversable (< 253) only if its whole block is.
    This uint8 grid is all the dataset stores of a map; the A* expert plans on it directly."""
    return block_max(costmap.data, window.r0, window.c0, window.k, window.size, NO_INFORMATION)


def static_channels(coarse: NDArray[np.uint8]) -> NDArray[np.float32]:
    """Channels 0-2 (3, S, S) of a coarse grid: not traversable (>= 253), cost / 252 (1 where not
    traversable) and unknown (255). Equal to the block maxima of the fine channels, since each
    channel is monotonic in the cost."""
    blocked = coarse >= INSCRIBED
    normalised = np.where(blocked, 1.0, coarse / MAX_NON_OBSTACLE)
    return np.stack([blocked, normalised, coarse == NO_INFORMATION]).astype(np.float32)


def one_hot(cell: ArrayLike, size: int) -> NDArray[np.float32]:
    """(S, S) with 1 at a coarse cell (all zeros if it lies outside)."""
    out = np.zeros((size, size), np.float32)
    i, j = (int(v) for v in np.asarray(cell).reshape(2))
    if 0 <= i < size and 0 <= j < size:
        out[i, j] = 1.0
    return out


def encode(static: NDArray[np.float32], current: ArrayLike, goal: ArrayLike) -> NDArray[np.float32]:
    """The full input (5, S, S) from the static channels and the current and goal coarse cells."""
    size = static.shape[-1]
    return np.concatenate([static, one_hot(current, size)[None], one_hot(goal, size)[None]])


def to_fine_path(window: Window, coarse_path: ArrayLike, start: ArrayLike, goal: ArrayLike) -> NDArray[np.int64]:
    """Fine (row, col) path (M, 2) from `start` to `goal` following an 8-connected coarse path:
    start -> centre of its block -> block centre to block centre (k straight or diagonal fine
    steps each) -> goal, consecutive duplicates removed."""
    centres = window.block_centre(coarse_path)
    ends = [np.asarray(p, dtype=np.int64).reshape(1, 2) for p in (start, goal)]
    return join_points(np.concatenate([ends[0], centres, ends[1]]))
