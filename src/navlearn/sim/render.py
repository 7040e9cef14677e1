"""Figures and animations of episodes: the known map, unmapped obstacles, the reference path, the
driven trajectories and the people's tracks (matplotlib, Agg backend; animations written as GIF
with Pillow)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from navlearn.atomic import atomic_path
from navlearn.control.base import Scan
from navlearn.control.kinematics import robot_profile
from navlearn.errors import InputError
from navlearn.maps import Costmap
from navlearn.sim.episode import EpisodeRecord
from navlearn.sim.scenarios import Scenario
from navlearn.viz import draw_costmap, new_figure, save_figure, world_bounds

if TYPE_CHECKING:
    from matplotlib.axes import Axes

CONTROLLER_COLOURS = {
    "learned": "tab:blue",
    "ppo": "tab:blue",
    "bc": "tab:purple",
    "teacher": "tab:gray",
    "dwa": "tab:orange",
    "neural+ppo": "tab:cyan",
    "neural+bc": "tab:pink",
    "neural+dwa": "tab:brown",
    "neural_fallback+ppo": "tab:cyan",
    "neural_fallback+bc": "tab:pink",
    "neural_fallback+dwa": "tab:brown",
    "dwa_dynamic": "tab:green",
}
"""The paper draws the learned DWA (PPO-refined) in blue and the DWA in orange; behind the neural
global planner they are drawn in cyan (PPO), pink (BC) and brown (DWA); the DWA that sees motion
in green."""
OTHER_COLOURS = ("tab:red", "tab:olive", "black", "tab:gray", "gold", "navy", "lime", "teal")
"""Colours of the planners the table does not name, in turn within one figure."""


def controller_colours(names: Sequence[str]) -> dict[str, str]:
    """A colour per planner name: the table's, else the next of OTHER_COLOURS not already used."""
    colours = {n: CONTROLLER_COLOURS[n] for n in names if n in CONTROLLER_COLOURS}
    spare = iter(c for c in OTHER_COLOURS if c not in colours.values())
    for name in dict.fromkeys(names):
        if name not in colours:
            colours[name] = next(spare, "tab:green")
    return colours


def draw_scenario(ax: Axes, scenario: Scenario) -> None:
    """The scenario's costmap (known map), its unmapped obstacles (purple), start and goal."""
    from matplotlib.patches import Circle, Rectangle

    draw_costmap(ax, Costmap.from_grid(scenario.grid, robot_radius=robot_profile(scenario.robot).radius))
    for ob in scenario.obstacles:
        patch = (
            Circle((ob.x, ob.y), ob.radius)
            if ob.kind == "circle"
            else Rectangle((ob.x - ob.width / 2, ob.y - ob.height / 2), ob.width, ob.height)
        )
        patch.set(facecolor="tab:purple", edgecolor="k", alpha=0.8)
        ax.add_patch(patch)
    ax.plot(*scenario.start[:2], "o", color="tab:green", ms=9, label="start")
    ax.plot(*scenario.goal, "*", color="tab:red", ms=14, label="goal")


def draw_people(ax: Axes, tracks: np.ndarray, radii: np.ndarray | None = None) -> None:
    """People's tracks (T, P, 2) [m] as thin grey lines, each ending in a disc of its radius
    (default 0.25 m) where the person was last."""
    from matplotlib.patches import Circle

    radii = np.full(tracks.shape[1], 0.25) if radii is None else radii
    for k in range(tracks.shape[1]):
        ax.plot(
            tracks[:, k, 0], tracks[:, k, 1], "-", color="0.45", lw=0.8, alpha=0.7, label="people" if k == 0 else None
        )
        ax.add_patch(
            Circle(tuple(tracks[-1, k, :2]), float(radii[k]), facecolor="0.6", edgecolor="k", lw=0.6, alpha=0.8)
        )


def box_corners(boxes: np.ndarray) -> np.ndarray:
    """Corners (R, 4, 2) [m] of boxes (R, 5): x, y, heading, half length, half width [m, rad]."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 5)
    unit = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    local = unit[None] * boxes[:, None, 3:5]  # (R, 4, 2) in each box's frame
    c, s = np.cos(boxes[:, 2])[:, None], np.sin(boxes[:, 2])[:, None]
    x = boxes[:, None, 0] + c * local[..., 0] - s * local[..., 1]
    y = boxes[:, None, 1] + s * local[..., 0] + c * local[..., 1]
    return np.stack([x, y], axis=-1)


BOX_STYLE = {"facecolor": "tan", "edgecolor": "k", "lw": 0.6, "alpha": 0.9}
"""How carts and doors are drawn."""


def draw_boxes(ax: Axes, tracks: np.ndarray) -> None:
    """Carts and doors (T, R, 5) [m, rad] (`box_corners`' rows over time): each centre's track as a
    thin brown line where it moved, and the box where it was last."""
    from matplotlib.patches import Polygon

    tracks = np.asarray(tracks, dtype=np.float64)
    for r in range(tracks.shape[1]):
        centre = tracks[:, r, :2]
        if np.ptp(centre, axis=0).max() > 1e-6:
            ax.plot(centre[:, 0], centre[:, 1], "-", color="tab:brown", lw=0.8, alpha=0.7)
        label = "carts and doors" if r == 0 else None
        ax.add_patch(Polygon(box_corners(tracks[-1, r])[0], closed=True, label=label, **BOX_STYLE))


def save_episode_figure(out: str | Path, scenario: Scenario, records: Sequence[EpisodeRecord], title: str = "") -> Path:
    """Write a PNG of the scenario with each record's trajectory (one colour per controller) and
    the first record's people's, carts' and doors' tracks."""
    fig, ax, out = new_figure(out, (8, 6.5))
    draw_scenario(ax, scenario)
    if records and len(records[0].reference_path):
        ref = records[0].reference_path
        ax.plot(ref[:, 0], ref[:, 1], "--", color="tab:red", lw=1.2, label="reference (first plan)")
    if records and records[0].people.size:
        draw_people(ax, records[0].people[:, :, :2], records[0].people[-1, :, 2])
    if records and records[0].boxes.size:
        draw_boxes(ax, records[0].boxes)
    labelled: set[str] = set()
    colours = controller_colours([rec.controller for rec in records])
    for rec in records:
        xy = np.vstack([rec.poses[:, :2], rec.final_pose[None, :2]]) if len(rec.poses) else rec.final_pose[None, :2]
        colour = colours[rec.controller]
        label = None if rec.controller in labelled else f"{rec.controller}"
        labelled.add(rec.controller)
        ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.5, alpha=0.8, label=label)
        if rec.outcome == "collision":
            ax.plot(*xy[-1], "x", color="k", ms=10)
    ax.set_title(title or scenario.name)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    return save_figure(fig, out)


def animation_frames(cycles: int, max_frames: int) -> np.ndarray:
    """Indices of the cycles drawn: all of them up to `max_frames`, else `max_frames` evenly
    spaced ones, the first and the last included."""
    if cycles < 1 or max_frames < 2:
        raise InputError(f"an animation needs >= 1 cycle and max_frames >= 2, got {cycles} and {max_frames}")
    return np.unique(np.linspace(0, cycles - 1, min(cycles, max_frames)).round().astype(np.int64))


def _episode_bounds(scenario: Scenario, record: EpisodeRecord, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower-left, upper-right) [m] of the start, goal, plans and poses, padded by `margin`
    and clipped to the map."""
    xy = np.vstack(
        [np.asarray(scenario.start[:2])[None], np.asarray(scenario.goal)[None], record.poses[:, :2]]
        + [path for _, path in record.plans]
    )
    map_lo, map_hi = world_bounds(scenario.grid)  # the map turned by its yaw
    return np.maximum(xy.min(axis=0) - margin, map_lo), np.minimum(xy.max(axis=0) + margin, map_hi)


def save_episode_animation(
    out: str | Path,
    scenario: Scenario,
    record: EpisodeRecord,
    fps: int = 10,
    max_frames: int = 120,
    width: float = 6.0,
    dpi: int = 80,
    margin: float = 0.8,
    title: str = "",
) -> Path:
    """Write an animated GIF of one episode recorded with `keep_scans`: the scenario, the plan
    being followed (dashed red, updated at each re-plan), the trail driven so far, the robot's
    footprint and heading, the people (grey discs), the carts and doors (tan boxes) and the lidar
    returns of that cycle (blue dots). At most `max_frames`
    frames (cycles evenly spaced), played at `fps` frames per second; the view is the part of the
    map the episode uses (start, goal, plans, trail) plus `margin` [m], `width` inches wide."""
    from matplotlib.patches import Circle, Polygon

    scans, lidar = record.scans, record.lidar
    if scans is None or lidar is None:
        raise InputError("the animation draws the lidar: run the episode with keep_scans=True")
    frames = animation_frames(len(record.poses), max_frames)
    profile = robot_profile(scenario.robot)
    colour = controller_colours([record.controller])[record.controller]
    angles = lidar.angles
    lo, hi = _episode_bounds(scenario, record, margin)
    fig, ax, out = new_figure(out, (width, width * (hi[1] - lo[1]) / (hi[0] - lo[0]) + 1.1))
    fig.set_dpi(dpi)
    draw_scenario(ax, scenario)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    (plan_line,) = ax.plot([], [], "--", color="tab:red", lw=1.0, label="plan")
    (trail,) = ax.plot([], [], "-", color=colour, lw=1.6, label=f"{record.controller} trail")
    hits = ax.scatter([], [], s=4, color="tab:cyan", label="lidar", zorder=4)
    body = Circle((0.0, 0.0), profile.radius, facecolor=colour, edgecolor="k", zorder=5)
    ax.add_patch(body)
    (heading,) = ax.plot([], [], "-", color="k", lw=1.5, zorder=6)
    people = [
        Circle((0.0, 0.0), float(r), facecolor="0.6", edgecolor="k", zorder=5)
        for r in (record.people[0, :, 2] if record.people.size else ())
    ]
    for disc in people:
        ax.add_patch(disc)
    boxes = [Polygon(np.zeros((4, 2)), closed=True, zorder=5, **BOX_STYLE) for _ in range(record.boxes.shape[1])]
    for box in boxes:
        ax.add_patch(box)
    clock = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=7, bbox={"fc": "w", "alpha": 0.8})
    ax.set_title(title or f"{scenario.name}: {record.controller}, seed {record.seed}", fontsize=9)
    fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=5, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    plan_starts = [i for i, _ in record.plans]

    def draw(i: int) -> None:
        pose = record.poses[i]
        k = int(np.searchsorted(plan_starts, i, side="right")) - 1
        plan = record.plans[k][1] if k >= 0 else record.reference_path
        plan_line.set_data(plan[:, 0], plan[:, 1])
        trail.set_data(record.poses[: i + 1, 0], record.poses[: i + 1, 1])
        hits.set_offsets(Scan(scans[i], angles, lidar.range_max).points(pose))
        body.center = (float(pose[0]), float(pose[1]))
        tip = pose[:2] + 1.6 * profile.radius * np.array([np.cos(pose[2]), np.sin(pose[2])])
        heading.set_data([pose[0], tip[0]], [pose[1], tip[1]])
        clock.set_text(f"t = {record.times[i]:5.1f} s   v = {record.velocities[i, 0]:.2f} m/s")
        for disc, xy in zip(people, record.people[i, :, :2] if people else (), strict=True):
            disc.center = (float(xy[0]), float(xy[1]))
        for box, corners in zip(boxes, box_corners(record.boxes[i]) if boxes else (), strict=True):
            box.set_xy(corners)

    from PIL import Image

    artists = (plan_line, trail, hits, body, heading, clock, *people, *boxes)
    for artist in artists:
        artist.set_animated(True)
    canvas = fig.canvas
    canvas.draw()  # the static scene once; each frame redraws only the moving artists over it
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]
    images = []
    try:
        for i in frames:
            draw(int(i))
            canvas.restore_region(background)  # type: ignore[attr-defined]
            for artist in artists:
                ax.draw_artist(artist)
            images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy()))  # type: ignore[attr-defined]
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
    palette = images[0].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    frames_p = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    with atomic_path(out, suffix=".gif") as tmp:
        frames_p[0].save(
            tmp, save_all=True, append_images=frames_p[1:], duration=round(1000 / fps), loop=0, optimize=False
        )
    return out


def state_image(
    scenario: Scenario,
    pose: np.ndarray,
    plan: np.ndarray | None,
    trail: np.ndarray,
    hits: np.ndarray,
    discs: np.ndarray,
    boxes: np.ndarray,
    width: float = 5.0,
    dpi: int = 80,
) -> np.ndarray:
    """An RGB image (H, W, 3) uint8 of one moment of an episode, as a frame of
    `save_episode_animation` draws it over the whole map: the scenario, the plan (dashed red), the
    trail (N, 2) [m] driven so far, the robot's footprint and heading at `pose` (x, y, theta), the
    lidar returns `hits` (M, 2) [m], the people `discs` (P, 3: x, y, radius) and the carts and
    doors `boxes` (R, 5). A figure of its own (no pyplot state): 0.03 s for the obstacle map on
    one core once matplotlib is loaded."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon

    profile = robot_profile(scenario.robot)
    lo, hi = world_bounds(scenario.grid)
    fig = Figure(figsize=(width, width * (hi[1] - lo[1]) / (hi[0] - lo[0])), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    draw_scenario(ax, scenario)
    if plan is not None and len(plan):
        ax.plot(plan[:, 0], plan[:, 1], "--", color="tab:red", lw=1.0)
    ax.plot(trail[:, 0], trail[:, 1], "-", color="tab:blue", lw=1.6)
    if len(hits):
        ax.scatter(hits[:, 0], hits[:, 1], s=4, color="tab:cyan", zorder=4)
    ax.add_patch(
        Circle((float(pose[0]), float(pose[1])), profile.radius, facecolor="tab:blue", edgecolor="k", zorder=5)
    )
    tip = pose[:2] + 1.6 * profile.radius * np.array([np.cos(pose[2]), np.sin(pose[2])])
    ax.plot([pose[0], tip[0]], [pose[1], tip[1]], "-", color="k", lw=1.5, zorder=6)
    for x, y, r in discs:
        ax.add_patch(Circle((float(x), float(y)), float(r), facecolor="0.6", edgecolor="k", zorder=5))
    for corners in box_corners(boxes) if len(boxes) else ():
        ax.add_patch(Polygon(corners, closed=True, zorder=5, **BOX_STYLE))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_axis_off()
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()
