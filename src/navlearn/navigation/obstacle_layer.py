"""The map the navigator's re-planner sees (`navigator` module docstring, steps 4 and 5): the
known map's occupied cells, plus every lidar return marked at a re-plan (cleared again along the
beams with `clear_scans`, as Nav2's obstacle layer does), plus the cells kept out after stalls,
and the costmap of all that, made again only when asked after a change."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from navlearn.control.base import Scan
from navlearn.maps import OCCUPIED, Costmap, GridMap
from navlearn.maps.costmap import GrowingCostmap


class ObstacleLayer:
    """The known map `grid` with the returns seen and the stall marks on it. `costmap` is the
    grid's own; `growing` (None with `clear_scans`, where a cell may be unmarked) grows with every
    cell marked, so no change builds the costmap whole; `costmap_of` builds a grid's costmap."""

    def __init__(
        self,
        grid: GridMap,
        costmap: Costmap,
        growing: GrowingCostmap | None,
        costmap_of: Callable[[GridMap], Costmap],
        clear_scans: bool,
    ) -> None:
        self.grid = grid
        self.seen = grid.occupied.copy()
        """Cells occupied in the map or by a return marked so far."""
        self.keepout = np.zeros_like(self.seen)
        """Cells kept from the re-planner after stalls, for the current goal."""
        self._costmap: Costmap | None = costmap
        """The costmap of it all (None when it is to be made again)."""
        self._growing = growing
        self._costmap_of = costmap_of
        self.clear_scans = clear_scans

    def mark(self, scan: Scan, pose: NDArray[np.float64]) -> None:
        """Mark the scan's returns as occupied (after clearing along the beams, with `clear_scans`)."""
        if self.clear_scans:
            self._clear(scan, pose)
        cells, inside = self.grid.world_to_cell(scan.points(pose))
        rows, cols = cells[inside, 0], cells[inside, 1]
        if not self.seen[rows, cols].all():
            self.seen[rows, cols] = True
            self._costmap = None
            if self._growing is not None:
                self._growing.add(rows, cols)

    def _clear(self, scan: Scan, pose: NDArray[np.float64]) -> None:
        """Unmark the cells along each beam with a return, sampled every half cell up to one cell
        short of the return; the map's own occupied cells stay occupied."""
        r = np.asarray(scan.ranges, dtype=np.float64)
        ok = np.isfinite(r) & (r > 0)
        res = self.grid.resolution
        if not ok.any():
            return
        t = np.arange(0.0, float(r[ok].max()), res / 2)
        along = t[None, :] < (r[ok] - res)[:, None]
        a = pose[2] + np.asarray(scan.angles)[ok]
        xy = np.stack([pose[0] + np.cos(a)[:, None] * t, pose[1] + np.sin(a)[:, None] * t], axis=-1)[along]
        cells, inside = self.grid.world_to_cell(xy)
        rows, cols = cells[inside].T
        unmarked = self.seen[rows, cols] & ~self.grid.occupied[rows, cols]
        if unmarked.any():
            self.seen[rows[unmarked], cols[unmarked]] = False
            self._costmap = None  # built again when next asked

    def keep_out(self, rows: NDArray[np.int64], cols: NDArray[np.int64]) -> None:
        """Keep the re-planner off these cells (marked occupied) until `drop_keepout`."""
        self.keepout[rows, cols] = True
        self._costmap = None

    def drop_keepout(self) -> None:
        """Forget the stall marks (the costmap is made again without them)."""
        if self.keepout.any():
            self.keepout[:] = False
            self._costmap = None

    def costmap(self) -> Costmap:
        """The costmap the re-planner plans on (made when a return marks a new cell, a stall marks
        cells or its marks are dropped, or, with `clear_scans`, a beam clears a mark). The returns
        grow `growing`; the stall marks go onto a copy of it, so dropping them builds nothing whole."""
        if self._costmap is not None:
            return self._costmap
        if self._growing is None:  # clear_scans: cells may be unmarked, the whole costmap again
            grid = self.grid
            marked = self.seen | self.keepout
            known = GridMap(np.where(marked, OCCUPIED, grid.data).astype(np.int8), grid.resolution, grid.origin)
            self._costmap = self._costmap_of(known)
        elif self.keepout.any():
            grown = self._growing.copy()
            grown.add(*np.nonzero(self.keepout))
            self._costmap = grown.costmap()
        else:
            self._costmap = self._growing.costmap()
        return self._costmap
