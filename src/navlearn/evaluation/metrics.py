"""The paper's metrics, as pure functions of an episode's arrays.

Conventions: an episode has N control cycles of period dt [s]; `poses` (N + 1, 3) are the states
at t = 0, dt, ..., N dt (the last one after the final command); `velocities` (N + 1, 2) the
executed (odometry) [v, w] at those times; `commands` (N, 2) the commanded [v, w] of each cycle.
`EpisodeRecord.trajectory()` gives these from a record. Every function states its formula.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.errors import InputError
from navlearn.geometry import cross_track_errors, polyline_length
from navlearn.sim.episode import PERSONAL_SPACE, EpisodeRecord

BARN_REFERENCE_SPEED = 2.0
"""BARN's optimal-time speed [m/s]: OT = reference path length / 2 m/s."""


def _xy(poses: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise InputError(f"poses must have shape (N, 2) or (N, 3), got {arr.shape}")
    return arr[:, :2]


def path_length(poses: ArrayLike) -> float:
    """Driven length [m]: sum_k |p[k+1] - p[k]|."""
    return polyline_length(_xy(poses))


def final_goal_error(poses: ArrayLike, goal: ArrayLike) -> float:
    """Distance [m] from the last pose to the goal: |p[N] - goal|."""
    xy = _xy(poses)
    return float(np.hypot(*(xy[-1] - np.asarray(goal, dtype=np.float64))))


def average_speed(poses: ArrayLike, dt: float) -> float:
    """Path length / time [m/s]: path_length / (N dt) for N + 1 poses (0 for N = 0)."""
    n = len(_xy(poses)) - 1
    return path_length(poses) / (n * dt) if n > 0 else 0.0


def mean_abs_speed(velocities: ArrayLike) -> float:
    """Mean |v| [m/s] over the executed linear speeds."""
    v = np.asarray(velocities, dtype=np.float64)[:, 0]
    return float(np.abs(v).mean()) if len(v) else 0.0


def rms_jerk(signal: ArrayLike, dt: float) -> float:
    """RMS of the second difference of a velocity signal: j[k] = (s[k+1] - 2 s[k] + s[k-1]) / dt^2
    for k = 1..N-1, then sqrt(mean(j^2)) [m/s^3 for v, rad/s^3 for w]; 0 with fewer than 3
    samples."""
    s = np.asarray(signal, dtype=np.float64)
    if len(s) < 3:
        return 0.0
    j = (s[2:] - 2.0 * s[1:-1] + s[:-2]) / dt**2
    return float(np.sqrt(np.mean(j**2)))


def tracking_rmse(poses: ArrayLike, reference: ArrayLike) -> float:
    """sqrt(mean(e^2)) of the cross-track errors e [m] to the reference path."""
    e = cross_track_errors(poses, reference)
    return float(np.sqrt(np.mean(e**2)))


def plan_tracking_rmse(plan_errors: ArrayLike) -> float | None:
    """sqrt(mean(e^2)) [m] of the distances e from the true pose to the plan in force, over the
    cycles that had one (`EpisodeRecord.plan_errors`, NaN without); None if none had."""
    e = np.asarray(plan_errors, dtype=np.float64)
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e**2))) if len(e) else None


def mean_cross_track_error(poses: ArrayLike, reference: ArrayLike) -> float:
    """mean(e) of the cross-track errors e [m] (odometry to reference)."""
    return float(cross_track_errors(poses, reference).mean())


def command_tracking_rmse(commands: ArrayLike, velocities: ArrayLike) -> tuple[float, float]:
    """RMSE between each command and the velocity executed over its period:
    (sqrt(mean((v_cmd[k] - v[k+1])^2)) [m/s], the same for w [rad/s])."""
    cmd = np.asarray(commands, dtype=np.float64)
    vel = np.asarray(velocities, dtype=np.float64)
    if len(cmd) == 0:
        return 0.0, 0.0
    if len(vel) != len(cmd) + 1:
        raise InputError(f"need N + 1 velocities for N commands, got {len(vel)} and {len(cmd)}")
    diff = cmd - vel[1:]
    return float(np.sqrt(np.mean(diff[:, 0] ** 2))), float(np.sqrt(np.mean(diff[:, 1] ** 2)))


def time_to_leave(poses: ArrayLike, radius: float, dt: float) -> float | None:
    """First time k dt [s] at which |p[k] - p[0]| >= radius, or None if never."""
    xy = _xy(poses)
    hits = np.flatnonzero(np.hypot(*(xy - xy[0]).T) >= radius)
    return float(hits[0] * dt) if len(hits) else None


def spl(success: bool, shortest_length: float, driven_length: float) -> float | None:
    """Success weighted by path length (Anderson et al. 2018): S * l / max(p, l), with l the
    shortest path length and p the driven length [m]; None without a shortest path (l = 0: the
    start or goal lies in the inflated costmap), success or not: such a run has no reference."""
    if shortest_length <= 0:
        return None
    return float(shortest_length / max(driven_length, shortest_length)) if success else 0.0


def personal_space_intrusion(distances: ArrayLike, dt: float, threshold: float = PERSONAL_SPACE) -> float:
    """Time [s] within `threshold` of a person: dt * #{k : d[k] < threshold}, d[k] the
    surface-to-surface distance [m] from the footprint to the nearest person at cycle k."""
    return float(dt * np.count_nonzero(np.asarray(distances, dtype=np.float64) < threshold))


def barn_score(success: bool, time_s: float, reference_length: float) -> float:
    """BARN's score: S * OT / clip(T, 2 OT, 8 OT), OT = reference length / 2 m/s; at most 0.5."""
    if not success:
        return 0.0
    optimal = reference_length / BARN_REFERENCE_SPEED
    return float(optimal / np.clip(time_s, 2.0 * optimal, 8.0 * optimal)) if optimal > 0 else 0.0


def episode_summary(record: EpisodeRecord) -> dict[str, Any]:
    """One episode's outcome and metrics: outcome, time_s (N dt), path_length_m, goal_error_m,
    reference_length_m (the first global plan), min_clearance_m, tracking RMSE (to the first plan and
    to the plan in force), success on the true pose, RMS jerks, speeds,
    command tracking, recovery cycles, re-plans, stalls, and with people the personal-space intrusion and
    the minimum distance to them (the final state included: negative after touching one). A run
    that never moved (no path, or a planner that only ever stopped) has no motion metrics (None);
    one without a path has no clearance either. SPL needs the shortest path: see
    `navlearn.evaluation.suites.Suite.shortest_length`."""
    poses, velocities, commands = record.trajectory()
    ref = record.reference_path
    ref_length = path_length(ref) if len(ref) else 0.0
    people = record.people_distance
    drove = len(commands) > 0  # not a run that ended at the start (no path)
    moved = drove and bool(np.any(velocities != 0.0))  # nor one whose planner only ever stopped: no motion to measure
    driven = path_length(poses)
    command_v, command_w = command_tracking_rmse(commands, velocities)
    plan_rmse = plan_tracking_rmse(record.plan_errors)
    return {
        "scenario": record.scenario, "controller": record.controller, "seed": record.seed,
        "outcome": record.outcome, "time_s": round(len(commands) * record.dt, 3),
        "path_length_m": round(driven, 4), "goal_error_m": round(final_goal_error(poses, record.goal), 4),
        "reference_length_m": round(ref_length, 4),
        "min_clearance_m": round(min(record.clearance.min(), record.final_clearance), 4) if drove else None,
        "tracking_rmse_m": round(tracking_rmse(poses, ref), 4) if len(ref) else None,
        "plan_tracking_rmse_m": None if plan_rmse is None else round(plan_rmse, 4),
        "success_on_truth": record.outcome == "success" and record.arrived_true,
        "rms_jerk_linear": round(rms_jerk(velocities[:, 0], record.dt), 4) if moved else None,
        "rms_jerk_angular": round(rms_jerk(velocities[:, 1], record.dt), 4) if moved else None,
        "avg_speed_mps": round(average_speed(poses, record.dt), 4) if moved else None,
        "mean_abs_speed_mps": round(mean_abs_speed(velocities), 4) if moved else None,
        "mean_cross_track_m": round(mean_cross_track_error(poses, ref), 4) if len(ref) else None,
        "command_rmse_v": round(command_v, 4) if moved else None,
        "command_rmse_w": round(command_w, 4) if moved else None,
        "recovery_cycles": record.modes.count("recovery"), "replans": record.replans,
        "stalls": record.stalls,
        "mover_collision": record.mover_collision,
        "intrusion_s": round(personal_space_intrusion(people, record.dt), 4) if len(people) else None,
        "min_people_distance_m": round(min(people.min(), record.final_people_distance), 4) if len(people) else None,
    }  # fmt: skip
