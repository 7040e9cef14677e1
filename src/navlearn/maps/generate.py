"""Seeded procedural indoor maps: rooms, corridors, doors and furniture-like clutter.

A binary space partition splits the floor into rooms; each split is a wall of realistic thickness
with one or two doors, or a corridor between two walls. Rooms then receive furniture: tables,
shelves against walls, and round chairs or pillars. Door approaches stay clear, and free pockets
cut off from the largest free region are filled, so any two free cells are connected.

Two families match the paper's environments:
- ``open``: few large rooms, sparse furniture;
- ``obstacle_rich``: smaller rooms and dense clutter, including the middle of rooms.
Four more (`layouts`) look like the real maps robots build: ``warehouse``, ``office``, ``hall``
and ``house``. With `slam` > 0 a map gets SLAM-like artefacts (`slam`): unknown exterior and
unexplored blobs, ragged and broken walls, lidar streaks, speckle; for the new families, free
pockets are then left as they are (real maps have them) instead of being filled.
Training maps come from here; external benchmark maps are never used for training.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage

from navlearn.config import check_kinds, check_range
from navlearn.errors import ConfigError
from navlearn.maps import layouts
from navlearn.maps.grid import GridMap
from navlearn.maps.io import check_map_size
from navlearn.maps.slam import slam_artefacts

FAMILIES = ("open", "obstacle_rich")
"""The paper's two families (the `quick` and `paper` datasets alternate them)."""
ALL_FAMILIES = FAMILIES + layouts.EXTRA_FAMILIES


@dataclass(frozen=True)
class MapGenConfig:
    """Procedural map settings; use `MapGenConfig.for_family` for the two presets."""

    family: str = "open"
    """One of `ALL_FAMILIES`; for "open" and "obstacle_rich" (also "house") the numbers below set
    the look, the other layouts draw their own sizes."""
    width_m: float = 12.0
    """Map width (x) [m]."""
    height_m: float = 9.6
    """Map height (y) [m]."""
    resolution: float = 0.05
    """Cell size [m]."""
    wall_thickness_m: float = 0.15
    """Wall thickness [m]."""
    door_width_m: float = 0.9
    """Door opening [m]."""
    min_room_m: float = 3.5
    """Rooms are not split below this side length [m]."""
    corridor_width_m: float = 1.4
    """Corridor width between its two walls [m]."""
    corridor_probability: float = 0.3
    """Chance that a split becomes a corridor instead of a single wall [-]."""
    clutter_fraction: float = 0.04
    """Target fraction of each room's floor covered by furniture [-]."""
    central_clutter: bool = False
    """Also place furniture in the middle of rooms, not only near walls."""
    slam: float = 0.0
    """Strength of the SLAM-like artefacts, 0 (clean) .. 1 (`slam.slam_artefacts`)."""

    def __post_init__(self) -> None:
        check_kinds("MapGenConfig", self)
        if self.family not in ALL_FAMILIES:
            raise ConfigError(f"MapGenConfig.family must be one of {ALL_FAMILIES}, got {self.family!r}")
        check_range("MapGenConfig", "resolution", self.resolution, 0.0, 1.0, low_open=True)
        check_range("MapGenConfig", "wall_thickness_m", self.wall_thickness_m, self.resolution)
        check_range("MapGenConfig", "door_width_m", self.door_width_m, 2 * self.resolution)
        check_range("MapGenConfig", "min_room_m", self.min_room_m, 2 * self.door_width_m)
        check_range("MapGenConfig", "width_m", self.width_m, self.min_room_m, 10_000.0)
        check_range("MapGenConfig", "height_m", self.height_m, self.min_room_m, 10_000.0)
        check_range("MapGenConfig", "corridor_width_m", self.corridor_width_m, self.door_width_m)
        check_range("MapGenConfig", "corridor_probability", self.corridor_probability, 0.0, 1.0)
        check_range("MapGenConfig", "clutter_fraction", self.clutter_fraction, 0.0, 0.4)
        check_range("MapGenConfig", "slam", self.slam, 0.0, 1.0)
        rows, cols = (int(np.ceil(m / self.resolution)) for m in (self.height_m, self.width_m))
        check_map_size(rows, cols, f"MapGenConfig ({self.width_m} x {self.height_m} m at {self.resolution} m)")

    @classmethod
    def for_family(cls, family: str, **overrides: object) -> MapGenConfig:
        """The preset of a family, with any field overridden."""
        if family == "open":
            base = cls(family="open")
        elif family == "obstacle_rich":
            base = cls(
                family="obstacle_rich",
                min_room_m=2.6,
                corridor_probability=0.4,
                clutter_fraction=0.14,
                central_clutter=True,
            )
        elif family == "house":
            base = cls(
                family="house",
                door_width_m=0.8,
                min_room_m=2.4,
                corridor_width_m=1.1,
                corridor_probability=0.15,
                clutter_fraction=0.08,
                central_clutter=True,
            )
        elif family in ALL_FAMILIES:
            base = cls(family=family)
        else:
            raise ConfigError(f"unknown map family {family!r}; choose one of {ALL_FAMILIES}")
        return replace(base, **overrides)  # type: ignore[arg-type]


def generate_map(config: MapGenConfig | str = "open", seed: int | np.random.Generator = 0) -> GridMap:
    """Generate one map; the same config and seed give the same map."""
    cfg = MapGenConfig.for_family(config) if isinstance(config, str) else config
    rng = np.random.default_rng(seed)
    name = f"{cfg.family}_{seed}" if isinstance(seed, (int, np.integer)) else cfg.family
    rows, cols = max(1, round(cfg.height_m / cfg.resolution)), max(1, round(cfg.width_m / cfg.resolution))
    if cfg.family in FAMILIES:
        occ, unknown = _Builder(cfg, rng).build(), np.zeros((rows, cols), bool)
    elif cfg.family == "house":
        occ = _Builder(cfg, rng).build()
        layouts.diagonal_walls(occ, rng, cfg.resolution, int(rng.integers(0, 5)))
        unknown = np.zeros_like(occ)
    else:
        draw = {"warehouse": layouts.warehouse, "office": layouts.office, "hall": layouts.hall}[cfg.family]
        occ, unknown = draw(rows, cols, cfg.resolution, rng)
    if cfg.slam > 0:
        data = slam_artefacts(occ, unknown, cfg.resolution, rng, cfg.slam)
        return GridMap(data, cfg.resolution, (0.0, 0.0, 0.0), name=name)
    if cfg.family not in FAMILIES:
        occ = _fill_unreachable(occ | unknown) & ~unknown
    return GridMap.from_occupancy(occ, cfg.resolution, (0.0, 0.0, 0.0), unknown=unknown, name=name)


class _Builder:
    """Draws one map on a boolean occupancy array [row, col] (True = occupied)."""

    def __init__(self, cfg: MapGenConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.rng = rng
        self.cells = lambda metres: max(1, round(metres / cfg.resolution))
        self.rows = self.cells(cfg.height_m)
        self.cols = self.cells(cfg.width_m)
        self.wall = self.cells(cfg.wall_thickness_m)
        self.door = self.cells(cfg.door_width_m)
        self.occ = np.zeros((self.rows, self.cols), bool)
        self.keep_clear = np.zeros_like(self.occ)
        self.doors: list[tuple[slice, slice]] = []
        self.rooms: list[tuple[int, int, int, int]] = []

    def build(self) -> np.ndarray:
        w = self.wall
        self.occ[:w, :] = self.occ[-w:, :] = self.occ[:, :w] = self.occ[:, -w:] = True
        self._split(w, w, self.rows - w, self.cols - w)
        for rows, cols in self.doors:
            self.occ[rows, cols] = False
        for room in self.rooms:
            self._furnish(*room)
        return self._fill_unreachable()

    # ---------------------------------------------------------------- rooms and walls

    def _split(self, r0: int, c0: int, r1: int, c1: int) -> None:
        """Partition the free rectangle [r0, r1) x [c0, c1) into rooms."""
        min_room = self.cells(self.cfg.min_room_m)
        height, width = r1 - r0, c1 - c0
        can_rows, can_cols = height >= 2 * min_room + self.wall, width >= 2 * min_room + self.wall
        if not (can_rows or can_cols):
            self.rooms.append((r0, c0, r1, c1))
            return
        along_rows = can_rows and (not can_cols or height > width or (height == width and self.rng.random() < 0.5))
        length = height if along_rows else width
        corridor = self.cells(self.cfg.corridor_width_m)
        if length >= 2 * min_room + 2 * self.wall + corridor and self.rng.random() < self.cfg.corridor_probability:
            at = int(self.rng.integers(min_room, length - min_room - corridor - 2 * self.wall + 1))
            first, second = at, at + self.wall + corridor
            self._wall(r0, c0, r1, c1, along_rows, first)
            self._wall(r0, c0, r1, c1, along_rows, second)
            lo, hi = first + self.wall, second
            self._recurse_halves(r0, c0, r1, c1, along_rows, first, second + self.wall)
            band = (slice(r0 + lo, r0 + hi), slice(c0, c1)) if along_rows else (slice(r0, r1), slice(c0 + lo, c0 + hi))
            self.keep_clear[band] = True
            return
        at = int(self.rng.integers(min_room, length - min_room - self.wall + 1))
        self._wall(r0, c0, r1, c1, along_rows, at)
        self._recurse_halves(r0, c0, r1, c1, along_rows, at, at + self.wall)

    def _recurse_halves(
        self, r0: int, c0: int, r1: int, c1: int, along_rows: bool, end_first: int, start_second: int
    ) -> None:
        if along_rows:
            self._split(r0, c0, r0 + end_first, c1)
            self._split(r0 + start_second, c0, r1, c1)
        else:
            self._split(r0, c0, r1, c0 + end_first)
            self._split(r0, c0 + start_second, r1, c1)

    def _wall(self, r0: int, c0: int, r1: int, c1: int, along_rows: bool, at: int) -> None:
        """A wall across the rectangle at offset `at`, with one door (two on long walls)."""
        span = (c1 - c0) if along_rows else (r1 - r0)
        if along_rows:
            self.occ[r0 + at : r0 + at + self.wall, c0:c1] = True
        else:
            self.occ[r0:r1, c0 + at : c0 + at + self.wall] = True
        margin = self.wall + 2
        n_doors = 2 if span > 6 * self.door and self.rng.random() < 0.5 else 1
        slots = np.array_split(np.arange(margin, span - margin - self.door), n_doors)
        approach = self.door // 2 + self.wall
        for slot in slots:
            if slot.size == 0:
                continue
            pos = int(self.rng.choice(slot))
            if along_rows:
                rows, cols = slice(r0 + at, r0 + at + self.wall), slice(c0 + pos, c0 + pos + self.door)
                clear = (slice(max(r0, r0 + at - approach), r0 + at + self.wall + approach), cols)
            else:
                rows, cols = slice(r0 + pos, r0 + pos + self.door), slice(c0 + at, c0 + at + self.wall)
                clear = (rows, slice(max(c0, c0 + at - approach), c0 + at + self.wall + approach))
            self.doors.append((rows, cols))
            self.keep_clear[clear] = True

    # ---------------------------------------------------------------- furniture

    def _furnish(self, r0: int, c0: int, r1: int, c1: int) -> None:
        """Place furniture in the room until `clutter_fraction` of its floor is covered."""
        area = (r1 - r0) * (c1 - c0)
        target = self.cfg.clutter_fraction * area
        covered = 0
        for _ in range(200):
            if covered >= target:
                break
            piece = self._piece(r0, c0, r1, c1)
            if piece is None:
                continue
            mask_rows, mask_cols, shape = piece
            region = self.occ[mask_rows, mask_cols]
            if self.keep_clear[mask_rows, mask_cols][shape].any():
                continue
            newly = shape & ~region
            region |= shape
            covered += int(newly.sum())

    def _piece(self, r0: int, c0: int, r1: int, c1: int) -> tuple[slice, slice, np.ndarray] | None:
        """One random furniture footprint: (row slice, col slice, boolean shape) inside the room."""
        rng, m = self.rng, self.cells
        kind = rng.choice(["table", "shelf", "round"], p=[0.4, 0.3, 0.3])
        if kind == "round":
            radius = m(rng.uniform(0.15, 0.3))
            h = w = 2 * radius + 1
            yy, xx = np.mgrid[-radius : radius + 1, -radius : radius + 1]
            shape = yy**2 + xx**2 <= radius**2
        elif kind == "table":
            h, w = m(rng.uniform(0.4, 1.0)), m(rng.uniform(0.6, 1.6))
            if rng.random() < 0.5:
                h, w = w, h
            shape = np.ones((h, w), bool)
        else:
            h, w = m(rng.uniform(0.3, 0.5)), m(rng.uniform(0.8, 2.0))
            if rng.random() < 0.5:
                h, w = w, h
            shape = np.ones((h, w), bool)
        if h >= r1 - r0 or w >= c1 - c0:
            return None
        near_wall = kind == "shelf" or not self.cfg.central_clutter
        if near_wall:
            side = rng.integers(4)
            gap = m(rng.uniform(0.0, 0.3)) if kind != "shelf" else 0
            if side == 0:
                r, c = r0 + gap, int(rng.integers(c0, c1 - w + 1))
            elif side == 1:
                r, c = r1 - h - gap, int(rng.integers(c0, c1 - w + 1))
            elif side == 2:
                r, c = int(rng.integers(r0, r1 - h + 1)), c0 + gap
            else:
                r, c = int(rng.integers(r0, r1 - h + 1)), c1 - w - gap
        else:
            r, c = int(rng.integers(r0, r1 - h + 1)), int(rng.integers(c0, c1 - w + 1))
        r, c = int(np.clip(r, r0, r1 - h)), int(np.clip(c, c0, c1 - w))
        return slice(r, r + h), slice(c, c + w), shape

    def _fill_unreachable(self) -> np.ndarray:
        self.occ = _fill_unreachable(self.occ)
        return self.occ


def _fill_unreachable(occ: np.ndarray) -> np.ndarray:
    """Fill every free pocket outside the largest 4-connected free region."""
    labels, n = ndimage.label(~occ)
    if n > 1:
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        occ = occ | (labels != int(np.argmax(sizes)))
    return occ
