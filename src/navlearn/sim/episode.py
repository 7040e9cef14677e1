"""The closed loop: A* on the known map -> reference path -> local planner at 10 Hz in the
simulator -> an episode record.

As in Nav2, the global path is re-planned every `replan_period` seconds on the known map plus
every lidar return seen so far (marked as occupied, never cleared), so an unmapped obstacle that
blocks the route is planned around instead of trapping the local planner. The record keeps the
first plan as the reference path (what tracking error is measured against) and counts re-plans.

An episode ends with "success" (within the planner's goal tolerance), "collision" (the footprint
touches the true grid), "timeout" (the scenario's time limit) or "no_path" (A* found none).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import robot_profile
from navlearn.errors import ConfigError, InputError
from navlearn.maps import OCCUPIED, Costmap, GridMap
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.sim.lidar import LidarConfig
from navlearn.sim.robot import step_robots
from navlearn.sim.scenarios import Scenario
from navlearn.sim.world import World

OUTCOMES = ("success", "collision", "timeout", "no_path")


@dataclass
class EpisodeRecord:
    """One episode, sampled every control period. Arrays are (N, ...) over the N cycles run;
    `poses[i]` and `velocities[i]` are the state when `commands[i]` was chosen, and `final_pose`
    the state after the last command."""

    scenario: str
    controller: str
    seed: int
    outcome: str = "timeout"
    dt: float = 0.1
    reference_path: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    goal: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    poses: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    velocities: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    commands: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    clearance: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    chosen: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    modes: list[str] = field(default_factory=list)
    replans: int = 0
    final_pose: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    @property
    def duration(self) -> float:
        """Time to the end of the episode [s]."""
        return float(len(self.commands) * self.dt)

    @property
    def path_length(self) -> float:
        """Length of the driven path [m]."""
        xy = np.vstack([self.poses[:, :2], self.final_pose[None, :2]]) if len(self.poses) else self.final_pose[None, :2]
        return float(np.hypot(*np.diff(xy, axis=0).T).sum())

    def summary(self) -> dict[str, object]:
        """Outcome, time [s], driven path length [m] and final distance to the goal [m]."""
        return {
            "scenario": self.scenario,
            "controller": self.controller,
            "seed": self.seed,
            "outcome": self.outcome,
            "time_s": round(self.duration, 3),
            "path_length_m": round(self.path_length, 4),
            "goal_error_m": round(float(np.hypot(*(self.final_pose[:2] - self.goal))), 4),
            "reference_length_m": round(float(np.hypot(*np.diff(self.reference_path, axis=0).T).sum()), 4),
            "min_clearance_m": round(float(self.clearance.min()), 4) if len(self.clearance) else None,
            "recovery_cycles": self.modes.count("recovery"),
            "replans": self.replans,
        }


def make_controller(name: str, robot: str):  # type: ignore[no-untyped-def]
    """A local planner by name (only "dwa" until the learned planner lands)."""
    if name == "dwa":
        return DWAPlanner(robot_profile(robot))
    raise ConfigError(f"unknown controller {name!r}; available: dwa")


def run_episode(
    scenario: Scenario,
    controller: str = "dwa",
    seed: int = 0,
    lidar: LidarConfig | None = None,
    replan_period: float = 1.0,
) -> EpisodeRecord:
    """Run one seeded episode (the seed drives the lidar noise); `replan_period` [s], 0: never."""
    rng = np.random.default_rng(seed)
    profile = robot_profile(scenario.robot)
    world = World(scenario.grid, scenario.obstacles, lidar)
    planner = make_controller(controller, scenario.robot)
    record = EpisodeRecord(scenario.name, controller, seed, dt=profile.dt, goal=np.array(scenario.goal))
    pose = np.array(scenario.start, dtype=np.float64)
    record.final_pose = pose.copy()
    goal = np.array(scenario.goal, dtype=np.float64)
    if world.collides(pose[None, :2], profile.radius)[0]:
        raise InputError(f"scenario {scenario.name!r}: the start ({pose[0]:.3f}, {pose[1]:.3f}) puts the robot inside a wall or obstacle")
    if world.collides(goal[None], 1e-6)[0]:
        raise InputError(f"scenario {scenario.name!r}: the goal ({goal[0]:.3f}, {goal[1]:.3f}) lies inside a wall or obstacle or off the map")
    global_planner = AStarPlanner(AStarConfig())
    seen = scenario.grid.occupied.copy()

    def plan_from(xy: NDArray[np.float64]) -> NDArray[np.float64] | None:
        grid = GridMap(
            np.where(seen, OCCUPIED, scenario.grid.data).astype(np.int8), scenario.grid.resolution, scenario.grid.origin
        )
        result = global_planner.plan(Costmap.from_grid(grid, robot_radius=profile.radius), xy, goal)
        return np.vstack([xy[None], result.path[1:-1], goal[None]]) if result.ok else None

    path = plan_from(pose[:2])
    if path is None:
        record.outcome = "no_path"
        return record
    record.reference_path = path
    planner.set_plan(path, goal)
    vel = np.zeros(2)
    angles = world.lidar.config.angles
    times, poses, vels, cmds, clear, chosen, modes = [], [], [], [], [], [], []
    n_steps = int(round(scenario.time_limit / profile.dt))
    replan_every = int(round(replan_period / profile.dt)) if replan_period > 0 else 0
    outcome = "timeout"
    for k in range(n_steps):
        state = RobotState(pose, vel)
        if planner.goal_reached(state):
            outcome = "success"
            break
        ranges = world.lidar.scan(pose[None], rng)[0]
        scan = Scan(ranges, angles, world.lidar.config.range_max)
        if replan_every and k and k % replan_every == 0:
            cells, inside = scenario.grid.world_to_cell(scan.points(pose))
            seen[cells[inside, 0], cells[inside, 1]] = True
            new_path = plan_from(pose[:2])
            if new_path is not None:
                planner.set_plan(new_path, goal)
                record.replans += 1
        cycle = planner.cycle(state, scan)
        times.append(k * profile.dt)
        poses.append(pose)
        vels.append(vel)
        cmds.append(cycle.command)
        clear.append(float(world.clearance(pose[None, :2])[0]) - profile.radius)
        chosen.append(cycle.index)
        modes.append(cycle.mode)
        new_pose, new_vel = step_robots(profile, pose[None], vel[None], cycle.command[None])
        pose, vel = new_pose[0], new_vel[0]
        if world.collides(pose[None, :2], profile.radius)[0]:
            outcome = "collision"
            break
    else:
        if planner.goal_reached(RobotState(pose, vel)):
            outcome = "success"
    record.outcome = outcome
    record.final_pose = pose
    if times:
        record.times, record.poses, record.velocities = np.array(times), np.array(poses), np.array(vels)
        record.commands, record.clearance = np.array(cmds), np.array(clear)
        record.chosen, record.modes = np.array(chosen, np.int64), modes
    return record
