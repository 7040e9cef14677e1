"""The simulator's per-cycle work for many robots at once (`SimulatedRobot`s of a batch): lidar
casts, clearances and motion, one vectorised call per shared `World` (and robot profile)
instead of one per robot. Each robot's values are exactly those of its own call; what stays
per robot (each robot's lidar noise, movers, the realism profile's drive) is left to it.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.control.kinematics import RobotProfile
from navlearn.sim.episode import Moved, SimulatedRobot
from navlearn.sim.robot import step_robots


def _groups(robots: Sequence[SimulatedRobot], by_world: bool = True) -> list[list[int]]:
    """Indices of the robots, grouped by their robot profile (the whole profile: two robot files
    of one name are two robots) and (`by_world`) their shared World."""
    groups: dict[tuple[int, RobotProfile], list[int]] = defaultdict(list)
    for i, robot in enumerate(robots):
        groups[(id(robot.world) if by_world else 0, robot.profile)].append(i)
    return list(groups.values())


def cast_scans(robots: Sequence[SimulatedRobot]) -> list[NDArray[np.float64] | None]:
    """Each robot's exact lidar ranges (beams,) [m] at its true pose (`Lidar.cast`), None for a
    robot among movers (it casts its own)."""
    out: list[NDArray[np.float64] | None] = [None] * len(robots)
    for group in _groups(robots):
        castable = [i for i in group if robots[i].movers is None]
        if castable:
            world = robots[castable[0]].world
            ranges = world.lidar.cast(np.array([robots[i].pose for i in castable], dtype=np.float64))
            for row, i in enumerate(castable):
                out[i] = ranges[row]
    return out


def clearances(robots: Sequence[SimulatedRobot]) -> list[float]:
    """Each robot's `clearance()` [m]."""
    out = [0.0] * len(robots)
    for group in _groups(robots):
        first = robots[group[0]]
        grid = first.world.clearance(np.array([robots[i].pose[:2] for i in group], dtype=np.float64))
        for row, i in enumerate(group):
            out[i] = float(grid[row]) - first.profile.radius
    return out


def move(robots: Sequence[SimulatedRobot], commands: Sequence[ArrayLike]) -> list[Moved | None]:
    """Each `batchable` robot's motion under its command [v, w] for one period (`Moved`, for
    `SimulatedRobot.step`), None for the others (they move themselves): one motion step per
    robot profile, one collision check per World."""
    batch = [i for i, robot in enumerate(robots) if robot.batchable]
    poses: dict[int, NDArray[np.float64]] = {}
    velocities: dict[int, NDArray[np.float64]] = {}
    for group in _groups([robots[i] for i in batch], by_world=False):
        members = [batch[g] for g in group]
        pose, velocity = step_robots(
            robots[members[0]].profile,
            np.array([robots[i].pose for i in members], dtype=np.float64),
            np.array([robots[i].velocity for i in members], dtype=np.float64),
            np.array([np.asarray(commands[i], dtype=np.float64).reshape(2) for i in members]),
        )
        poses.update(zip(members, pose, strict=True))
        velocities.update(zip(members, velocity, strict=True))
    out: list[Moved | None] = [None] * len(robots)
    for group in _groups([robots[i] for i in batch]):
        members = [batch[g] for g in group]
        first = robots[members[0]]
        hits = first.world.collides(np.array([poses[i][:2] for i in members]), first.profile.radius)
        for i, hit in zip(members, hits, strict=True):
            out[i] = (poses[i], velocities[i], bool(hit))
    return out
