"""Offline replay: run a local planner over a recorded bag's odometry and scans and compare its
commands with the recorded ones (a first step to evaluating planners on real robot logs); or run
it on every scan of a real robot's CARMEN log (`replay_carmen`: no recorded commands to compare
with; the commands are checked finite and within the robot profile, and each cycle is timed).

For each recorded /cmd_vel message at time t the planner gets the latest odometry and scan at or
before t, after every /plan message up to t (the latest plan is followed, with the bag's goal, else
the plan's last point). Messages before the first odometry, scan and plan are skipped. On a bag of
`navlearn simulate --bag` with the same planner and settings this reproduces the recorded
commands, up to the scans' float32 rounding.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navlearn.control.base import RobotState
from navlearn.control.dwa import DWAConfig
from navlearn.control.kinematics import robot_profile
from navlearn.errors import InputError
from navlearn.geometry import arc_lengths
from navlearn.ros.bag import read_episode_bag
from navlearn.ros.core import robot_local_planner


@dataclass(frozen=True)
class ReplayResult:
    """Recorded and replayed commands (K, 2) [v, w] at the times (K,) [s] of the recorded ones."""

    times: NDArray[np.float64]
    recorded: NDArray[np.float64]
    replayed: NDArray[np.float64]
    tolerance: tuple[float, float] = (1e-3, 1e-3)
    """|dv| [m/s] and |dw| [rad/s] within which two commands count as the same."""
    recorded_robot: str = ""
    """The robot profile the bag's episode metadata names ("" if none)."""
    local_planner: str = "dwa"
    """The local planner replayed."""

    def summary(self) -> dict[str, float | int]:
        """commands, match_rate, rmse_v, rmse_w, max_dv, max_dw."""
        d = np.abs(self.replayed - self.recorded).reshape(-1, 2)
        match = (d[:, 0] <= self.tolerance[0]) & (d[:, 1] <= self.tolerance[1])
        empty = len(d) == 0
        return {
            "commands": len(d),
            "match_rate": 0.0 if empty else float(match.mean()),
            "rmse_v": 0.0 if empty else float(np.sqrt(np.mean(d[:, 0] ** 2))),
            "rmse_w": 0.0 if empty else float(np.sqrt(np.mean(d[:, 1] ** 2))),
            "max_dv": 0.0 if empty else float(d[:, 0].max()),
            "max_dw": 0.0 if empty else float(d[:, 1].max()),
        }


def replay_bag(
    path: str | Path,
    local_planner: str | None = None,
    robot: str | None = None,
    dwa_config: DWAConfig | None = None,
    model: str = "",
) -> ReplayResult:
    """Replay `local_planner` over the bag at `path` (see the module docstring); the planner and
    the robot profile default to those the bag's episode metadata names (else dwa and the
    TurtleBot3 Burger)."""
    episode = read_episode_bag(path)
    for what, n in (
        ("odometry", len(episode.odom_times)),
        ("scans", len(episode.scans)),
        ("commands", len(episode.cmd_times)),
    ):
        if n == 0:
            raise InputError(f"{path}: the bag has no {what}")
    if not episode.plans:
        raise InputError(f"{path}: the bag has no plan (/plan)")
    profile = robot_profile(robot or str(episode.meta.get("robot", "turtlebot3_burger")))
    local_planner = local_planner or str(episode.meta.get("controller") or "dwa")
    planner = robot_local_planner(local_planner, profile, dwa_config, model or "")
    next_plan, planned = 0, False
    times, recorded, replayed = [], [], []
    for t, command in zip(episode.cmd_times, episode.commands, strict=True):
        while next_plan < len(episode.plans) and episode.plans[next_plan][0] <= t:
            plan = episode.plans[next_plan][1]
            if len(plan):
                planner.set_plan(plan, episode.goal if episode.goal is not None else plan[-1])
                planned = True
            next_plan += 1
        i = int(np.searchsorted(episode.odom_times, t, side="right")) - 1
        j = int(np.searchsorted(episode.scan_times, t, side="right")) - 1
        if i < 0 or j < 0 or not planned:
            continue
        out = planner.compute(RobotState(episode.poses[i], episode.velocities[i]), episode.scans[j])
        times.append(t)
        recorded.append(command)
        replayed.append((out.v, out.w))
    commands = np.array(recorded).reshape(-1, 2), np.array(replayed).reshape(-1, 2)
    recorded_robot = str(episode.meta.get("robot", ""))
    return ReplayResult(np.array(times), *commands, recorded_robot=recorded_robot, local_planner=local_planner)


@dataclass(frozen=True)
class CarmenReplay:
    """A local planner's commands (K, 2) [v, w] on the K scans of a CARMEN log that have a goal
    `lookahead` metres ahead along the logged trajectory, and each cycle's time (K,) [s]."""

    commands: NDArray[np.float64]
    cycle_s: NDArray[np.float64]
    scans: int
    """Scans in the log (those within `lookahead` of its end have no goal and are not run)."""
    v_limits: tuple[float, float]
    w_max: float
    skipped: dict[str, int]
    invalid_ranges: int
    velocity_source: str = "odom"
    """Where the robot's velocity at each scan came from (`CarmenLog.scan_velocities`)."""
    logged_speeds: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """|tv| [m/s] the log's robot drove at each scan run: above the profile's v_max, the profile
    is not that robot's (the default, the Burger, drives at 0.22 m/s)."""
    robot: str = ""
    """The robot profile the planner drove."""
    logged_next_turns: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """rv [rad/s] of the log's robot at the scan after each scan run (what it did next; NaN after
    the last scan)."""

    def summary(self) -> dict[str, Any]:
        """scans, commands, finite, within_profile, cycle_ms (mean, p95, max after the first
        cycle, which includes compilation: first_cycle_ms), v and w ranges, what the reader
        skipped or replaced, the velocities' source, and how many scans the log's robot drove faster
        than the profile allows (faster_than_profile) and its top speed (logged_v_max) [m/s], and
        how often the planner turned as the log's robot did next (`turn_agreement`)."""
        c, ms = self.commands.reshape(-1, 2), 1e3 * self.cycle_s[1:]
        finite = bool(np.isfinite(c).all())
        lo, hi = self.v_limits
        inside = bool(((c[:, 0] >= lo - 1e-9) & (c[:, 0] <= hi + 1e-9) & (np.abs(c[:, 1]) <= self.w_max + 1e-9)).all())
        return {
            "scans": self.scans,
            "commands": len(c),
            "finite": finite,
            "within_profile": inside,
            "cycle_ms": {k: float(f(ms)) if len(ms) else 0.0 for k, f in CYCLE_STATS.items()},
            "first_cycle_ms": float(1e3 * self.cycle_s[0]) if len(self.cycle_s) else 0.0,
            "v_range": [float(c[:, 0].min()), float(c[:, 0].max())] if len(c) else [],
            "w_range": [float(c[:, 1].min()), float(c[:, 1].max())] if len(c) else [],
            "skipped": self.skipped,
            "invalid_ranges": self.invalid_ranges,
            "velocities": self.velocity_source,
            "robot": self.robot,
            "faster_than_profile": int((self.logged_speeds > self.v_limits[1] + 1e-9).sum()),
            "logged_v_max": float(self.logged_speeds.max()) if len(self.logged_speeds) else 0.0,
            **self.turn_agreement(),
        }

    def turn_agreement(self) -> dict[str, Any]:
        """turn_scans: the scans run after which the log's robot turned (|rv| >= TURNING_RAD_S);
        turn_agreement: the share of them on which the planner's command turned the same way
        (|w| >= TURNING_RAD_S, same sign; None without such scans). A measurement of how alike
        the planner and the log's driver chose, not a check: the driver had other goals."""
        c = self.commands.reshape(-1, 2)
        logged = self.logged_next_turns[: len(c)]
        turned = np.isfinite(logged) & (np.abs(logged) >= TURNING_RAD_S)
        same = (np.abs(c[: len(logged), 1]) >= TURNING_RAD_S) & (np.sign(c[: len(logged), 1]) == np.sign(logged))
        n = int(turned.sum())
        return {"turn_scans": n, "turn_agreement": float((same & turned).sum() / n) if n else None}


TURNING_RAD_S = 0.1
"""Turn rate [rad/s] from which a robot or a command counts as turning (`CarmenReplay.turn_agreement`)."""


CYCLE_STATS: dict[str, Callable[[NDArray[np.float64]], Any]] = {
    "mean": np.mean,
    "p95": lambda x: np.percentile(x, 95),
    "max": np.max,
}


def replay_carmen(
    path: str | Path,
    local_planner: str = "dwa",
    robot: str | None = None,
    dwa_config: DWAConfig | None = None,
    model: str = "",
    lookahead: float = 3.0,
) -> CarmenReplay:
    """Run `local_planner` on every scan of the CARMEN log at `path`: the robot at the scan's
    (corrected) laser pose moved back by the laser's offset (`CarmenLog.robot_poses`, the scan
    seen from there: `robot_scan`) with its velocity then (`CarmenLog.scan_velocities`: the latest
    ODOM's, or the odometry poses' change where the log recorded none), the plan the logged
    trajectory from there to the first pose `lookahead` [m] further along it (the goal)."""
    import time

    from navlearn.control.base import Scan
    from navlearn.maps.carmen import read_carmen_log

    if not (np.isfinite(lookahead) and lookahead > 0):
        raise InputError(f"lookahead must be a positive number of metres, got {lookahead}")
    log = read_carmen_log(path)
    profile = robot_profile(robot or "turtlebot3_burger")
    planner = robot_local_planner(local_planner, profile, dwa_config, model or "")
    poses = log.robot_poses()  # the log's poses are the laser's
    arc = arc_lengths(poses[:, :2])
    velocities, source = log.scan_velocities()
    commands, cycle = [], []
    for i in range(len(log.stamps)):
        j = int(np.searchsorted(arc, arc[i] + lookahead))
        if j >= len(arc):
            break
        path_xy = poses[i : j + 1, :2]
        planner.set_plan(path_xy, path_xy[-1])
        state = RobotState(poses[i].copy(), velocities[i].copy())
        scan = Scan(*log.robot_scan(i), log.range_max)
        start = time.perf_counter()
        out = planner.compute(state, scan)
        cycle.append(time.perf_counter() - start)
        commands.append((out.v, out.w))
    return CarmenReplay(
        np.array(commands, np.float64).reshape(-1, 2),
        np.array(cycle),
        len(log.stamps),
        (profile.v_min, profile.v_max),
        profile.w_max,
        log.skipped,
        log.invalid_ranges,
        source,
        logged_speeds=np.abs(velocities[: len(commands), 0]),
        robot=profile.name,
        logged_next_turns=np.append(velocities[1:, 1], np.nan)[: len(commands)],
    )
