"""Suite outputs: per-run CSV and JSON, the summary table in the paper's layout (metrics as rows,
controllers as columns, mean +- std (n)), and figures like the paper's Figs. 6 and 7 (learned in
blue, DWA in orange): trajectories over the map, linear and angular velocity profiles and the
tracking error profile."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from navlearn.atomic import atomic_path, write_text
from navlearn.evaluation.metrics import cross_track_errors
from navlearn.evaluation.records import METRICS, PAIRED_METRICS, WORST_OF, Metric, RunResult
from navlearn.sim.render import controller_colours, draw_boxes, draw_people, draw_scenario
from navlearn.sim.scenarios import Scenario
from navlearn.viz import new_figure, save_figure

IDEAL_ZERO = "0 by construction (ideal world)"
"""The cell of a metric that is 0 by construction in the ideal simulator (`Metric.ideal_zero`)."""


def table_metrics(*suites: str) -> list[Metric]:
    """The rows of the tables of `suites` (a metric shown in any of them), from the metric table."""
    return [m for m in METRICS if any(m.shown_in(suite) for suite in suites)]


def metric_definitions(*suites: str) -> dict[str, str]:
    """Definition of every row of the tables of `suites`, by label."""
    return {m.label: m.definition for m in table_metrics(*suites)}


def mean_std(mean: float, std: float) -> str:
    """'8.100 +- 0.037': the std to two significant digits and the mean to the same decimals; with
    no spread (or one of rounding only, under 1e-12 of the mean), the mean to 4 significant digits."""
    if not (std > 1e-12 * max(1.0, abs(mean)) and math.isfinite(std)):
        return f"{mean:.4g} +- 0"
    decimals = max(0, 1 - math.floor(math.log10(std)))
    if decimals > 5:
        return f"{mean:.4g} +- {std:.2g}"
    return f"{mean:.{decimals}f} +- {std:.{decimals}f}"


def summary_table(suite: str, summary: dict[str, dict[str, object]]) -> str:
    """Markdown table: one row per metric of the suite, one column per controller, 'mean +- std
    (n)' over the n runs it is over (all, or the successful ones), or `IDEAL_ZERO` where the
    metric is 0 by construction and every run gave 0."""
    names = list(summary)
    lines = [
        f"Suite `{suite}`: mean +- std (the population's) over n runs (n: the runs it is over, the successful ones "
        "for path length and time to goal; the Min. rows average each run's minimum; a difference row: the mean "
        "of each run's value less the first column's on the same scenario and seed, over the runs both succeeded "
        "in, with its 95 % BCa bootstrap interval)",
        "",
        "| Metric | " + " | ".join(names) + " |",
        "|---" * (len(names) + 1) + "|",
    ]
    for metric in table_metrics(suite):
        cells = []
        for name in names:
            s: dict[str, Any] = summary[name]
            mean, std = s.get(metric.key), s["std"].get(metric.key)
            runs = s.get("counts", {}).get(metric.key, s["runs"])  # the runs it is over (successes only, some)
            if mean is None:
                cells.append("n/a")
            elif metric.ideal_zero and mean == 0 and std == 0:
                cells.append(f"{IDEAL_ZERO} ({runs})")
            else:
                cells.append(f"{mean_std(metric.scale * mean, metric.scale * std)} ({runs})")
        lines.append(f"| {metric.label} | " + " | ".join(cells) + " |")
        if metric.key == "success_rate":
            lines += _success_rows(summary)
        if metric.key in PAIRED_METRICS and len(names) > 1:
            lines.append(_paired_row(summary, metric))
        if metric.key in WORST_OF:
            label = metric.label.replace(" (m)", ", worst run (m)")
            lines.append(f"| {label} | " + " | ".join(_worst(summary[n], metric.key) for n in names) + " |")
    return "\n".join(lines) + "\n"


def _worst(summary: dict[str, object], key: str) -> str:
    """The smallest value of `key` over a planner's runs (`aggregate`'s "worst"), or n/a."""
    worst = summary.get("worst")
    value = worst.get(key) if isinstance(worst, dict) else None
    return "n/a" if value is None else f"{value:.4g}"


def _paired_row(summary: dict[str, dict[str, object]], metric: Metric) -> str:
    """The row under a metric of `PAIRED_METRICS`: each planner's mean difference to the first
    column's on the runs both succeeded in, with its 95 % bootstrap interval and the pairs."""
    names = list(summary)
    cells = ["-"]
    for name in names[1:]:
        paired: dict[str, Any] = summary[name].get("paired_difference") or {}  # type: ignore[assignment]
        d = paired.get(metric.key)
        if not d or d["mean"] is None:
            cells.append("no pair")
        elif d["low"] is None:
            cells.append(f"{d['mean']:+.3g} ({d['pairs']})")
        else:
            cells.append(f"{d['mean']:+.3g} [{d['low']:+.3g}, {d['high']:+.3g}] ({d['pairs']})")
    label = metric.label.replace(" (", f", difference to {names[0]} on runs both succeeded in [95 % interval] (", 1)
    return f"| {label} | " + " | ".join(cells) + " |"


def _success_rows(summary: dict[str, dict[str, object]]) -> list[str]:
    """The rows under the success rate that say how sure it is: k / n with the 95 % Wilson
    interval, and each planner's paired runs against the first column's (exact McNemar p)."""
    from scipy.stats import binomtest

    names = list(summary)
    counts, paired = [], []
    for name in names:
        s: dict[str, Any] = summary[name]
        n = s.get("counts", {}).get("success_rate", s["runs"])
        k = round(s["success_rate"] * n) if s.get("success_rate") is not None else 0
        low, high = binomtest(k, n).proportion_ci(method="wilson") if n else (0.0, 1.0)
        counts.append(f"{k} / {n} [{100 * low:.0f}, {100 * high:.0f}]")
        if (p := s.get("paired_success")) is None:
            paired.append("-")
        else:
            where = "no pair differs" if p["p_value"] is None else f"p {p['p_value']:.2g}"
            paired.append(f"{p['only_this']} / {p['only_versus']} ({where})")
    first = names[0] if names else ""
    return [
        "| Successes, k / n [95 % interval, %] | " + " | ".join(counts) + " |",
        f"| Paired runs only it / only {first} succeeded in (exact McNemar p) | " + " | ".join(paired) + " |",
    ]


def write_outputs(
    out: Path,
    suite: str,
    results: Sequence[RunResult],
    summary: dict[str, dict[str, object]],
    conditions: dict[str, str] | None = None,
) -> list[Path]:
    """runs.csv, runs.json (metrics without trajectories), summary.json and table.md; with
    `conditions` (what the runs were made under: command, robot, realism, seeds, ...) in both of
    the latter."""
    flat = [{k: v for k, v in r.to_dict().items() if k != "trajectory"} for r in results]
    columns = list(dict.fromkeys(k for row in flat for k in row))
    csv_path = out / "runs.csv"
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        writer.writerows(flat)
    write_text(out / "runs.json", json.dumps(flat, indent=1))
    head = {"suite": suite, "conditions": conditions} if conditions else {"suite": suite}
    write_text(out / "summary.json", json.dumps(head | {"controllers": summary}, indent=2))
    facts = "".join(f"- {k}: {v}\n" for k, v in (conditions or {}).items())
    write_text(out / "table.md", (f"{facts}\n" if facts else "") + summary_table(suite, summary))
    return [csv_path, out / "runs.json", out / "summary.json", out / "table.md"]


def write_figures(out: Path, scenario: Scenario, results: Sequence[RunResult]) -> list[Path]:
    """For the first run of each planner combination on `scenario`: trajectories over the
    scenario (its costmap, unmapped obstacles, start and goal; the first run's movers' tracks),
    v(t), w(t) and the cross-track error e(t) to the reference path (of the runs that had one:
    a run that found no path has none)."""
    first: dict[str, RunResult] = {}
    for r in results:
        first.setdefault(r.planners, r)
    traj: dict[str, Any] = {name: r.trajectory for name, r in first.items()}
    fig, ax, path = new_figure(out / "trajectories.png", (8, 6.5))
    draw_scenario(ax, scenario)
    planned = [np.asarray(t["reference"]) for t in traj.values() if len(t["reference"])]
    if planned:
        ref = planned[0]
        ax.plot(ref[:, 0], ref[:, 1], "--", color="tab:red", lw=1.2, label="reference (first plan)")
    colours = controller_colours(list(traj))
    first_traj = next(iter(traj.values()))
    if "people" in first_traj:
        draw_people(ax, np.asarray(first_traj["people"]), np.asarray(first_traj["people_radii"]))
    if "boxes" in first_traj:
        draw_boxes(ax, np.asarray(first_traj["boxes"]))
    for name, t in traj.items():
        poses = np.asarray(t["poses"])
        ax.plot(poses[:, 0], poses[:, 1], color=colours[name], lw=1.6, label=name)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{scenario.name}: trajectories")
    paths = [save_figure(fig, path)]
    for file_name, label, series in (
        ("velocity_linear.png", "v [m/s]", lambda t: np.asarray(t["velocities"])[:, 0]),
        ("velocity_angular.png", "w [rad/s]", lambda t: np.asarray(t["velocities"])[:, 1]),
        (
            "tracking_error.png",
            "cross-track error [m]",
            lambda t: (
                cross_track_errors(np.asarray(t["poses"]), np.asarray(t["reference"])) if len(t["reference"]) else None
            ),
        ),
    ):
        fig, ax, path = new_figure(out / file_name, (7, 3.2))
        for name, t in traj.items():
            if (y := series(t)) is not None:
                ax.plot(np.arange(len(y)) * float(t["dt"]), y, color=colours[name], label=name)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=8)
        paths.append(save_figure(fig, path))
    return paths
