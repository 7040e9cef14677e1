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
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWAConfig, DWAPlanner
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
    shield_acts: int = 0
    """Cycles where a learned planner's shield replaced an invalid choice (0 for the DWA)."""
    final_pose: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    final_velocity: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    scans: NDArray[np.float64] | None = None
    """With `keep_scans`: the lidar ranges (N, B) [m] that `commands[i]` was chosen on."""
    lidar: LidarConfig | None = None
    """With `keep_scans`: the lidar that took them."""
    plans: list[tuple[int, NDArray[np.float64]]] = field(default_factory=list)
    """With `keep_scans`: (cycle index, path (M, 2)) of every plan the local planner was given,
    the reference path at cycle 0 first."""

    def trajectory(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(poses (N + 1, 3), velocities (N + 1, 2), commands (N, 2)): the states at t = 0..N dt,
        the final one included, as `navlearn.evaluation.metrics` takes them."""
        poses = np.vstack([self.poses.reshape(-1, 3), self.final_pose[None]])
        velocities = np.vstack([self.velocities.reshape(-1, 2), self.final_velocity[None]])
        return poses, velocities, self.commands


CONTROLLERS = ("dwa", "teacher", "bc", "ppo", "learned")


def make_controller(
    name: str, robot: str, dwa_config: DWAConfig | None = None, model: str | Path | None = None
) -> DWAPlanner:
    """A local planner by name: "dwa"; "teacher" (the DWA with the smoothness critic that labels
    behaviour cloning); "bc" and "ppo" (the learned DWA with the shipped models, or with `model`
    when given); "learned" (the learned DWA with the model file `model`)."""
    profile = robot_profile(robot)
    if name == "dwa":
        return DWAPlanner(profile, dwa_config)
    if name == "teacher":
        from navlearn.control.learned.teacher import TeacherPlanner

        return TeacherPlanner(profile, dwa_config)
    if name in ("bc", "ppo", "learned"):
        from navlearn.control.learned.selector import LearnedDWAPlanner, shipped_model_path

        if model is None and name == "learned":
            raise ConfigError("the learned controller needs a model file (--model PATH)")
        path = model if model is not None else shipped_model_path(name)
        return LearnedDWAPlanner.from_file(path, profile, dwa_config)
    raise ConfigError(f"unknown controller {name!r}; available: {', '.join(CONTROLLERS)}")


class Simulation:
    """One running episode: the world, the robot's state, the global plan and its re-planning.

    `sense()` returns the next lidar scan (and re-plans when due); `apply(command)` advances
    the robot one control period and says whether it collided. The local planner is the
    caller's: `run_episode` and the Gymnasium environment both drive this class.
    """

    def __init__(
        self,
        scenario: Scenario,
        planner: DWAPlanner,
        seed: int = 0,
        lidar: LidarConfig | None = None,
        replan_period: float = 1.0,
    ) -> None:
        self.scenario = scenario
        self.planner = planner
        self.rng = np.random.default_rng(seed)
        self.profile = robot_profile(scenario.robot)
        self.world = World(scenario.grid, scenario.obstacles, lidar)
        self.pose = np.array(scenario.start, dtype=np.float64)
        self.velocity = np.zeros(2)
        self.goal = np.array(scenario.goal, dtype=np.float64)
        self.steps = 0
        self.replans = 0
        self.max_steps = int(round(scenario.time_limit / self.profile.dt))
        self._replan_every = int(round(replan_period / self.profile.dt)) if replan_period > 0 else 0
        self._seen = scenario.grid.occupied.copy()
        self._global = AStarPlanner(AStarConfig())
        if self.world.collides(self.pose[None, :2], self.profile.radius)[0]:
            raise InputError(
                f"scenario {scenario.name!r}: the start ({self.pose[0]:.3f}, {self.pose[1]:.3f}) puts the robot "
                "inside a wall or obstacle"
            )
        if self.world.collides(self.goal[None], 1e-6)[0]:
            raise InputError(
                f"scenario {scenario.name!r}: the goal ({self.goal[0]:.3f}, {self.goal[1]:.3f}) lies inside a wall "
                "or obstacle or off the map"
            )
        self.reference_path = self._plan()
        self.path = self.reference_path
        """The plan the local planner follows now."""
        if self.reference_path is not None:
            planner.set_plan(self.reference_path, self.goal)

    @property
    def state(self) -> RobotState:
        """The robot's pose and velocity now."""
        return RobotState(self.pose, self.velocity)

    def _plan(self) -> NDArray[np.float64] | None:
        """A* from the current position on the known map plus the returns seen so far."""
        grid = self.scenario.grid
        known = GridMap(np.where(self._seen, OCCUPIED, grid.data).astype(np.int8), grid.resolution, grid.origin)
        result = self._global.plan(Costmap.from_grid(known, robot_radius=self.profile.radius), self.pose[:2], self.goal)
        return np.vstack([self.pose[None, :2], result.path[1:-1], self.goal[None]]) if result.ok else None

    def sense(self) -> Scan:
        """The lidar scan at the current pose; re-plans first when a re-plan is due."""
        ranges = self.world.lidar.scan(self.pose[None], self.rng)[0]
        scan = Scan(ranges, self.world.lidar.angles, self.world.lidar.config.range_max)
        if self._replan_every and self.steps and self.steps % self._replan_every == 0:
            cells, inside = self.scenario.grid.world_to_cell(scan.points(self.pose))
            self._seen[cells[inside, 0], cells[inside, 1]] = True
            path = self._plan()
            if path is not None:
                self.planner.set_plan(path, self.goal)
                self.path = path
                self.replans += 1
        return scan

    def apply(self, command: NDArray[np.float64]) -> bool:
        """Execute a command for one control period; True if the robot collided."""
        pose, vel = step_robots(self.profile, self.pose[None], self.velocity[None], command[None])
        self.pose, self.velocity = pose[0], vel[0]
        self.steps += 1
        return bool(self.world.collides(self.pose[None, :2], self.profile.radius)[0])

    def clearance(self) -> float:
        """Distance [m] from the footprint to the nearest occupied cell of the true grid."""
        return float(self.world.clearance(self.pose[None, :2])[0]) - self.profile.radius


def run_episode(
    scenario: Scenario,
    controller: str = "dwa",
    seed: int = 0,
    lidar: LidarConfig | None = None,
    replan_period: float = 1.0,
    dwa_config: DWAConfig | None = None,
    model: str | Path | None = None,
    keep_scans: bool = False,
) -> EpisodeRecord:
    """Run one seeded episode (the seed drives the lidar noise); `replan_period` [s], 0: never;
    `model`: the model file of a learned controller (see `make_controller`); `keep_scans` also
    records the scans and every plan (what a ROS bag of the episode holds)."""
    planner = make_controller(controller, scenario.robot, dwa_config, model)
    sim = Simulation(scenario, planner, seed, lidar, replan_period)
    record = EpisodeRecord(scenario.name, controller, seed, dt=sim.profile.dt, goal=sim.goal.copy())
    record.final_pose = sim.pose.copy()
    if sim.reference_path is None:
        record.outcome = "no_path"
        return record
    record.reference_path = sim.reference_path
    poses, vels, cmds, clear, chosen, modes = [], [], [], [], [], []
    times: list[float] = []
    scans: list[NDArray[np.float64]] = []
    outcome = "timeout"
    while sim.steps < sim.max_steps:
        if planner.goal_reached(sim.state):
            outcome = "success"
            break
        scan = sim.sense()
        if keep_scans:
            scans.append(scan.ranges)
            path = sim.path
            if path is not None and (not record.plans or record.plans[-1][1] is not path):
                record.plans.append((len(times), path))
        cycle = planner.cycle(sim.state, scan)
        times.append(sim.steps * sim.profile.dt)
        poses.append(sim.pose)
        vels.append(sim.velocity)
        cmds.append(cycle.command)
        clear.append(sim.clearance())
        chosen.append(cycle.index)
        modes.append(cycle.mode)
        if sim.apply(cycle.command):
            outcome = "collision"
            break
    else:
        if planner.goal_reached(sim.state):
            outcome = "success"
    record.outcome = outcome
    record.final_pose = sim.pose
    record.final_velocity = sim.velocity
    record.replans = sim.replans
    record.shield_acts = int(getattr(planner, "shield_count", 0))
    if times:
        record.times, record.poses, record.velocities = np.array(times), np.array(poses), np.array(vels)
        record.commands, record.clearance = np.array(cmds), np.array(clear)
        record.chosen, record.modes = np.array(chosen, np.int64), modes
    if keep_scans:
        record.lidar = sim.world.lidar.config
        record.scans = np.array(scans).reshape(len(scans), len(sim.world.lidar.angles))
    return record
