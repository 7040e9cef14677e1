"""Suite outputs: per-run CSV and JSON, the summary table in the paper's layout (metrics as rows,
controllers as columns, mean +- std (n)), and figures like the paper's Figs. 6 and 7 (learned in
blue, DWA in orange): trajectories over the map, linear and angular velocity profiles and the
tracking error profile."""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from navlearn.atomic import atomic_path, write_text
from navlearn.evaluation.metrics import cross_track_errors
from navlearn.sim.render import CONTROLLER_COLOURS
from navlearn.sim.scenarios import Scenario
from navlearn.viz import draw_costmap, new_figure, save_figure

TABLE_ROWS = (
    ("Success rate (%)", "success_rate", 100.0),
    ("Collision rate (%)", "collision_rate", 100.0),
    ("Path length (m)", "path_length_m", 1.0),
    ("Time to goal (s)", "time_to_goal_s", 1.0),
    ("Final goal error (m)", "final_goal_error_m", 1.0),
    ("Avg. speed (m/s)", "avg_speed_mps", 1.0),
    ("Tracking RMSE (m)", "tracking_rmse_m", 1.0),
    ("RMS jerk linear (m/s^3)", "rms_jerk_linear", 1.0),
    ("RMS jerk angular (rad/s^3)", "rms_jerk_angular", 1.0),
    ("Min. clearance (m)", "min_clearance_m", 1.0),
    ("SPL", "spl_mean", 1.0),
    ("Score (BARN formula)", "score_mean", 1.0),
    ("Mean cross-track error, odom to reference (m)", "mean_cross_track_m", 1.0),
    ("Command-to-odometry RMSE, v (m/s)", "command_rmse_v", 1.0),
    ("Command-to-odometry RMSE, w (rad/s)", "command_rmse_w", 1.0),
)


def summary_table(suite: str, summary: dict[str, dict[str, object]]) -> str:
    """Markdown table: one row per metric, one column per controller, 'mean +- std (n)'."""
    names = list(summary)
    lines = [
        f"Suite `{suite}`: mean +- std (runs)",
        "",
        "| Metric | " + " | ".join(names) + " |",
        "|---" * (len(names) + 1) + "|",
    ]
    for label, key, scale in TABLE_ROWS:
        cells = []
        for name in names:
            s: dict[str, Any] = summary[name]
            mean, std = s.get(key), s["std"].get(key)
            cells.append("n/a" if mean is None else f"{scale * mean:.4g} +- {scale * std:.3g} ({s['runs']})")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_outputs(
    out: Path, suite: str, results: Sequence[dict[str, object]], summary: dict[str, dict[str, object]]
) -> list[Path]:
    """runs.csv, runs.json (metrics without trajectories), summary.json and table.md."""
    flat = [{k: v for k, v in r.items() if k != "trajectory"} for r in results]
    columns = list(dict.fromkeys(k for row in flat for k in row))
    csv_path = out / "runs.csv"
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        writer.writerows(flat)
    write_text(out / "runs.json", json.dumps(flat, indent=1))
    write_text(out / "summary.json", json.dumps({"suite": suite, "controllers": summary}, indent=2))
    write_text(out / "table.md", summary_table(suite, summary))
    return [csv_path, out / "runs.json", out / "summary.json", out / "table.md"]


def write_figures(out: Path, scenario: Scenario, results: Sequence[dict[str, Any]]) -> list[Path]:
    """For the first run of each controller on `scenario`: trajectories over the costmap, v(t),
    w(t) and the cross-track error e(t) to the reference path."""
    from navlearn.control.kinematics import robot_profile
    from navlearn.maps import Costmap

    first: dict[str, dict[str, object]] = {}
    for r in results:
        first.setdefault(str(r["controller"]), r)
    traj = {name: r["trajectory"] for name, r in first.items()}
    fig, ax, path = new_figure(out / "trajectories.png", (8, 6.5))
    draw_costmap(ax, Costmap.from_grid(scenario.grid, robot_radius=robot_profile(scenario.robot).radius))
    ref = np.asarray(next(iter(traj.values()))["reference"])  # type: ignore[index]
    if len(ref):
        ax.plot(ref[:, 0], ref[:, 1], "--", color="tab:red", lw=1.2, label="A* reference")
    for name, t in traj.items():
        poses = np.asarray(t["poses"])  # type: ignore[index]
        ax.plot(poses[:, 0], poses[:, 1], color=CONTROLLER_COLOURS.get(name, "tab:green"), lw=1.6, label=name)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{scenario.name}: trajectories")
    paths = [save_figure(fig, path)]
    for file_name, label, series in (
        ("velocity_linear.png", "v [m/s]", lambda t: np.asarray(t["velocities"])[:, 0]),
        ("velocity_angular.png", "w [rad/s]", lambda t: np.asarray(t["velocities"])[:, 1]),
        (
            "tracking_error.png",
            "cross-track error [m]",
            lambda t: cross_track_errors(np.asarray(t["poses"]), np.asarray(t["reference"])),
        ),
    ):
        fig, ax, path = new_figure(out / file_name, (7, 3.2))
        for name, t in traj.items():
            y = series(t)
            ax.plot(np.arange(len(y)) * float(t["dt"]), y, color=CONTROLLER_COLOURS.get(name, "tab:green"), label=name)  # type: ignore[index]
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        paths.append(save_figure(fig, path))
    return paths
