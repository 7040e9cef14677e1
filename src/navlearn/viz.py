"""Figures of maps, costmaps and paths (matplotlib, Agg backend; nothing opens a window).

Images are drawn in world coordinates [m] with row 0 at the bottom (``origin="lower"``), turned
about the map's origin by its yaw, so world paths and poses lie where they are on the map.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from navlearn.atomic import atomic_path
from navlearn.maps.costmap import INSCRIBED, LETHAL, NO_INFORMATION, Costmap
from navlearn.maps.grid import GridMap

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from navlearn.planning.base import PlanResult

PATH_COLOURS = ("tab:red", "tab:blue", "tab:orange", "tab:green", "tab:purple")


def _extent(spec_owner: GridMap | Costmap) -> tuple[float, float, float, float]:
    """(left, right, bottom, top) [m] of a grid, for imshow."""
    ox, oy, _ = spec_owner.origin
    width, height = spec_owner.spec.size_m
    return (ox, ox + width, oy, oy + height)


def world_bounds(spec_owner: GridMap | Costmap) -> tuple[np.ndarray, np.ndarray]:
    """(lower-left, upper-right) [m] of the world box holding a grid turned by its yaw: its outer
    corners (half a cell beyond the corner cells' centres) through the grid's own `cell_to_world`."""
    rows, cols = spec_owner.spec.shape
    edges = [(-0.5, -0.5), (-0.5, cols - 0.5), (rows - 0.5, -0.5), (rows - 0.5, cols - 0.5)]
    corners = spec_owner.spec.cell_to_world(edges)
    return corners.min(axis=0), corners.max(axis=0)


def new_figure(out: str | Path, size: tuple[float, float]) -> tuple[Figure, Axes, Path]:
    """A figure with one axes on the Agg backend, and `out` as a Path with its folder made."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=size, dpi=110)
    return fig, ax, out


def save_figure(fig: Figure, out: Path) -> Path:
    """Lay out, write the PNG atomically (temporary file, then rename) and close the figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    try:
        with atomic_path(out, suffix=".png") as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
    return out


def draw_costmap(ax: Axes, costmap: Costmap) -> None:
    """Draw a costmap: obstacles black, unknown grey, inscribed dark red, inflation as a heat map."""
    c = costmap.data.astype(np.float64)
    rgb = np.ones(c.shape + (3,))
    graded = (c > 0) & (c < INSCRIBED)
    heat = c[graded] / INSCRIBED
    rgb[graded] = np.stack([np.ones_like(heat), 1 - 0.8 * heat, 1 - heat], axis=1)
    rgb[c == INSCRIBED] = (0.55, 0.1, 0.1)
    rgb[c == LETHAL] = (0.0, 0.0, 0.0)
    rgb[c == NO_INFORMATION] = (0.6, 0.6, 0.6)
    image = ax.imshow(rgb, origin="lower", extent=_extent(costmap), interpolation="nearest")
    ox, oy, yaw = costmap.origin
    if yaw:
        from matplotlib.transforms import Affine2D

        image.set_transform(Affine2D().rotate_around(ox, oy, yaw) + ax.transData)
        lo, hi = world_bounds(costmap)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")


def draw_path(ax: Axes, path: ArrayLike, label: str, colour: str) -> None:
    """Draw a world path (N, 2) [m]."""
    xy = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(xy):
        ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.8, label=label)


def save_plan_figure(
    out: str | Path,
    costmap: Costmap,
    results: Mapping[str, PlanResult] | None = None,
    start_xy: ArrayLike | None = None,
    goal_xy: ArrayLike | None = None,
    title: str = "",
    zoom_to_known: bool = True,
) -> Path:
    """Write a PNG of the costmap with each plan, the start (green dot) and goal (red star).
    With `zoom_to_known` the view is cropped to the map's known (non-unknown) part."""
    fig, ax, out = new_figure(out, (7, 7))
    draw_costmap(ax, costmap)
    for (name, result), colour in zip((results or {}).items(), PATH_COLOURS, strict=False):
        label = f"{name}: {result.length_m:.2f} m" if result.ok else f"{name}: {result.status.name}"
        draw_path(ax, result.path, label, colour)
    if start_xy is not None:
        ax.plot(*np.asarray(start_xy, float), "o", color="tab:green", ms=9, label="start")
    if goal_xy is not None:
        ax.plot(*np.asarray(goal_xy, float), "*", color="tab:red", ms=14, label="goal")
    if zoom_to_known:
        known = np.argwhere(costmap.data != NO_INFORMATION)
        if len(known):
            (r0, c0), (r1, c1) = known.min(0), known.max(0)
            corners = costmap.cell_to_world([(r0, c0), (r0, c1), (r1, c0), (r1, c1)])  # turned by the map's yaw
            lo, hi = corners.min(0), corners.max(0)
            pad = 0.5
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_title(title or costmap.name)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    return save_figure(fig, out)
