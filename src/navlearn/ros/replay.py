"""Offline replay: run a local planner over a recorded bag's odometry and scans and compare its
commands with the recorded ones (a first step to evaluating planners on real robot logs).

For each recorded /cmd_vel message at time t the planner gets the latest odometry and scan at or
before t, after every /plan message up to t (the latest plan is followed, with the bag's goal, else
the plan's last point). Messages before the first odometry, scan and plan are skipped. On a bag of
`navlearn simulate --bag` with the same planner and settings this reproduces the recorded
commands, up to the scans' float32 rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from navlearn.control.base import RobotState
from navlearn.control.dwa import DWAConfig
from navlearn.errors import InputError
from navlearn.registry import make_local_planner
from navlearn.ros.bag import read_episode_bag
from navlearn.ros.core import resolve_profile


@dataclass(frozen=True)
class ReplayResult:
    """Recorded and replayed commands (K, 2) [v, w] at the times (K,) [s] of the recorded ones."""

    times: NDArray[np.float64]
    recorded: NDArray[np.float64]
    replayed: NDArray[np.float64]
    tolerance: tuple[float, float] = (1e-3, 1e-3)
    """|dv| [m/s] and |dw| [rad/s] within which two commands count as the same."""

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
    local_planner: str = "dwa",
    robot: str | None = None,
    dwa_config: DWAConfig | None = None,
    model: str = "",
) -> ReplayResult:
    """Replay `local_planner` over the bag at `path` (see the module docstring); the robot
    profile defaults to the one the bag's episode metadata names."""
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
    profile = resolve_profile(robot or str(episode.meta.get("robot", "turtlebot3_burger")))
    planner = make_local_planner(local_planner, profile, dwa_config, model or None)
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
    return ReplayResult(np.array(times), np.array(recorded).reshape(-1, 2), np.array(replayed).reshape(-1, 2))
