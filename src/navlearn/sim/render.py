"""Figures of episodes: the known map, unmapped obstacles, the reference path and the driven
trajectories (matplotlib, Agg backend)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from navlearn.control.kinematics import robot_profile
from navlearn.maps import Costmap
from navlearn.sim.episode import EpisodeRecord
from navlearn.sim.scenarios import Scenario
from navlearn.viz import draw_costmap, new_figure, save_figure

CONTROLLER_COLOURS = {
    "learned": "tab:blue",
    "ppo": "tab:blue",
    "bc": "tab:purple",
    "teacher": "tab:gray",
    "dwa": "tab:orange",
}
"""The paper draws the learned DWA (PPO-refined) in blue and the DWA in orange."""


def save_episode_figure(out: str | Path, scenario: Scenario, records: Sequence[EpisodeRecord], title: str = "") -> Path:
    """Write a PNG of the scenario with each record's trajectory (one colour per controller)."""
    from matplotlib.patches import Circle, Rectangle

    fig, ax, out = new_figure(out, (8, 6.5))
    draw_costmap(ax, Costmap.from_grid(scenario.grid, robot_radius=robot_profile(scenario.robot).radius))
    for ob in scenario.obstacles:
        patch = (
            Circle((ob.x, ob.y), ob.radius)
            if ob.kind == "circle"
            else Rectangle((ob.x - ob.width / 2, ob.y - ob.height / 2), ob.width, ob.height)
        )
        patch.set(facecolor="tab:purple", edgecolor="k", alpha=0.8)
        ax.add_patch(patch)
    if records and len(records[0].reference_path):
        ref = records[0].reference_path
        ax.plot(ref[:, 0], ref[:, 1], "--", color="tab:red", lw=1.2, label="A* reference")
    labelled: set[str] = set()
    for rec in records:
        xy = np.vstack([rec.poses[:, :2], rec.final_pose[None, :2]]) if len(rec.poses) else rec.final_pose[None, :2]
        colour = CONTROLLER_COLOURS.get(rec.controller, "tab:green")
        label = None if rec.controller in labelled else f"{rec.controller}"
        labelled.add(rec.controller)
        ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.5, alpha=0.8, label=label)
        if rec.outcome == "collision":
            ax.plot(*xy[-1], "x", color="k", ms=10)
    ax.plot(*scenario.start[:2], "o", color="tab:green", ms=9, label="start")
    ax.plot(*scenario.goal, "*", color="tab:red", ms=14, label="goal")
    ax.set_title(title or scenario.name)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    return save_figure(fig, out)
