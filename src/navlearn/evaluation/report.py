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


METRIC_DEFINITIONS = {
    "Success rate (%)": "share of runs that stop within the local planner's goal tolerance (0.15 m) before the "
    "scenario's time limit without a collision (BARN: within 1 m of the goal)",
    "Collision rate (%)": "share of runs in which the robot's circular footprint overlaps an occupied cell of the "
    "true grid (the known map plus the unmapped obstacles) or leaves the grid",
    "Path length (m)": "driven length sum_k |p[k+1] - p[k]| of the poses p every control period, over successful runs",
    "Time to goal (s)": "N dt: control cycles N until the goal was reached times the period dt = 0.1 s, over "
    "successful runs",
    "Final goal error (m)": "distance |p[N] - goal| from the last pose to the goal",
    "Avg. speed (m/s)": "path length / (N dt)",
    "Tracking RMSE (m)": "sqrt(mean_k e[k]^2), e[k] the distance from pose k to the reference path (the first A* plan)",
    "RMS jerk linear (m/s^3)": "sqrt(mean_k j[k]^2), j[k] = (v[k+1] - 2 v[k] + v[k-1]) / dt^2 of the executed "
    "linear speed v",
    "RMS jerk angular (rad/s^3)": "the same for the executed angular speed w",
    "Min. clearance (m)": "smallest distance over the run from the footprint to an occupied cell of the true grid",
    "SPL": "success weighted by path length, S l / max(p, l): l the shortest A* path on the known map (no cost or turn "
    "penalty), p the driven length, S 1 on success else 0",
    "Score (BARN formula)": "S OT / clip(T, 2 OT, 8 OT), OT = reference path length / 2 m/s, T the time to goal",
    "Mean cross-track error, odom to reference (m)": "mean_k e[k] of the same distances e[k] as the tracking RMSE",
    "Command-to-odometry RMSE, v (m/s)": "sqrt(mean_k (v_cmd[k] - v[k+1])^2): each command against the speed "
    "executed over its period",
    "Command-to-odometry RMSE, w (rad/s)": "the same for the angular speed w",
}
"""Definition of every row of `TABLE_ROWS` (cells are mean +- std (runs) over the runs), by label."""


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
