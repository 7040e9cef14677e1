"""Episodes in the simulator: the world (`SimulatedRobot`: true grid, unmapped obstacles, movers,
the robot's motion and its lidar, under a realism profile) driven at 10 Hz by the navigation loop
(`navlearn.navigation.Navigator`) over any global and local planner -> an episode record.

The record keeps the first plan as the reference path (what tracking error is measured against)
and counts re-plans. An episode ends with "success" (within the local planner's goal tolerance),
"collision" (the footprint touches the true grid or a mover: `EpisodeRecord.mover_collision`
tells which), "timeout" (the scenario's time limit) or "no_path" (the global planner found none
from the start). The navigator sees the world only through its scans and odometry (under a
realism profile, the pose estimate): never the movers' truth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.control.base import LocalPlanner, RobotState, Scan
from navlearn.control.dwa import DWAConfig
from navlearn.control.kinematics import robot_profile
from navlearn.errors import InputError
from navlearn.navigation import Navigator, NavigatorConfig, Step
from navlearn.navigation.tracking import track_rows
from navlearn.planning import GlobalPlanner
from navlearn.registry import make_global_planner, make_local_planner
from navlearn.sim.drive import Drive
from navlearn.sim.lidar import LidarConfig
from navlearn.sim.movers import Movers
from navlearn.sim.oracle import oracle_tracks
from navlearn.sim.realism import IDEAL, RealismConfig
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
    global_plans: int = 0
    """Global planner calls (the first plan and every re-plan)."""
    global_fallbacks: int = 0
    """Of them, those answered by the global planner's fallback (the neural planner's A*)."""
    global_plan_ms: float | None = None
    """Median wall time [ms] of the global planner's calls (the first plan and every re-plan; the
    median, so that a first call's JIT or model loading does not count)."""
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
    mover_collision: bool = False
    """Whether the collision that ended the episode touched a mover."""
    people_distance: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """With pedestrians: surface-to-surface distance [m] from the footprint to the nearest person
    at each cycle's state (empty without pedestrians)."""
    people: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0, 3)))
    """With movers: the people (N, P, 3) x, y, radius [m] at each cycle's state."""
    boxes: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0, 5)))
    """With movers: carts and doors (N, R, 5) x, y, heading, half length, half width at each cycle."""
    estimates: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    """Under a realism profile that is not ideal: the pose estimate (N, 3) the navigator had."""

    def trajectory(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(poses (N + 1, 3), velocities (N + 1, 2), commands (N, 2)): the states at t = 0..N dt,
        the final one included, as `navlearn.evaluation.metrics` takes them."""
        poses = np.vstack([self.poses.reshape(-1, 3), self.final_pose[None]])
        velocities = np.vstack([self.velocities.reshape(-1, 2), self.final_velocity[None]])
        return poses, velocities, self.commands


class SimulatedRobot:
    """The world of one episode: a scenario's true grid, unmapped obstacles and movers, the
    robot's true state, its motion model and its lidar (noise from `seed`), under a realism
    profile (`navlearn.sim.realism`; ideal: the acceleration-limited model and exact odometry;
    else `navlearn.sim.drive`, its lidar the profile's for this robot unless `lidar` is given).
    `velocity` is the odometry's (the encoders'); `estimate` the pose the navigator is given. With
    `freeze_on_collision` (the ROS sim) a colliding step leaves the robot where it was, stopped;
    without it (episodes) the robot moves into the contact pose, where the episode ends."""

    def __init__(
        self,
        scenario: Scenario,
        seed: int = 0,
        lidar: LidarConfig | None = None,
        freeze_on_collision: bool = False,
        realism: RealismConfig | None = None,
    ) -> None:
        self.scenario = scenario
        self.profile = robot_profile(scenario.robot)
        self.realism = realism or IDEAL
        if lidar is None and not self.realism.ideal:
            lidar = self.realism.robot(self.profile.platform).lidar
        self.world = World(scenario.grid, scenario.obstacles, lidar)
        self.movers = Movers(scenario.movers, self.world.true_occupied, self.world.spec) if scenario.movers else None
        self.rng = np.random.default_rng(seed)
        self.pose = np.array(scenario.start, dtype=np.float64)
        self.velocity = np.zeros(2)
        self.drive = None
        if not self.realism.ideal:
            self.drive = Drive(self.profile, self.realism, self.pose, np.random.default_rng([seed, 1]))
        self.goal = np.array(scenario.goal, dtype=np.float64)
        self.freeze_on_collision = freeze_on_collision
        self.collided = False
        self.mover_collision = False
        self.steps = 0
        self.max_steps = int(round(scenario.time_limit / self.profile.dt))
        if self.world.collides(self.pose[None, :2], self.profile.radius)[0]:
            raise InputError(
                f"scenario {scenario.name!r}: the start ({self.pose[0]:.3f}, {self.pose[1]:.3f}) puts the robot "
                "inside a wall or obstacle"
            )
        if self.movers is not None and self.movers.distances(self.pose[:2], self.profile.radius)[1] < 0:
            raise InputError(f"scenario {scenario.name!r}: a mover overlaps the robot at the start")
        if self.world.collides(self.goal[None], 1e-6)[0]:
            raise InputError(
                f"scenario {scenario.name!r}: the goal ({self.goal[0]:.3f}, {self.goal[1]:.3f}) lies inside a wall "
                "or obstacle or off the map"
            )

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.steps * self.profile.dt

    @property
    def state(self) -> RobotState:
        """The robot's true pose and its odometry velocity now."""
        return RobotState(self.pose, self.velocity)

    @property
    def estimate(self) -> NDArray[np.float64]:
        """The pose the navigator is given: the true one (ideal) or the localised odometry."""
        return self.pose if self.drive is None else self.drive.estimate

    @property
    def observed_state(self) -> RobotState:
        """What the robot knows of itself: the pose estimate and the odometry velocity."""
        return RobotState(self.estimate, self.velocity)

    def scan(self) -> Scan:
        """The lidar scan at the current pose, occluded by the movers (inf: no return)."""
        if self.movers is None:
            ranges = self.world.lidar.scan(self.pose[None], self.rng)[0]
        else:
            ranges = self.world.lidar.scan(self.pose[None], self.rng, self.movers.discs(), self.movers.boxes())[0]
        return Scan(ranges, self.world.lidar.angles, self.world.lidar.config.range_max)

    def step(self, command: ArrayLike) -> bool:
        """Execute a command [v, w] for one control period (the movers move with it); True if the
        robot collided."""
        self.steps += 1
        if self.collided and self.freeze_on_collision:
            return True
        cmd = np.asarray(command, dtype=np.float64).reshape(1, 2)
        agent = self._as_agent() if self.movers is not None else None  # as the people saw it
        if self.drive is None:
            pose, vel = step_robots(self.profile, self.pose[None], self.velocity[None], cmd)
        else:
            saved = (self.drive.pose, self.drive.estimate, self.drive.motor, self.drive.true_velocity)
            self.drive.step(cmd[0])
            pose, vel = self.drive.pose[None], self.drive.motor[None]
        if self.movers is not None and agent is not None:
            self.movers.step(self.profile.dt, agent)
        self.collided = bool(self.world.collides(pose[:, :2], self.profile.radius)[0])
        if self.movers is not None:
            self.mover_collision = self.movers.distances(pose[0, :2], self.profile.radius)[1] < 0
            self.collided |= self.mover_collision
        if self.collided and self.freeze_on_collision:
            self.velocity = np.zeros(2)
            if self.drive is not None:
                self.drive.pose, self.drive.estimate, _, _ = saved
                self.drive.motor, self.drive.true_velocity = np.zeros(2), np.zeros(2)
        else:
            self.pose, self.velocity = pose[0], vel[0]
        return self.collided

    def _as_agent(self) -> NDArray[np.float64]:
        """The robot as the pedestrians see it: x, y, vx, vy [m, m/s] (true motion), radius [m]."""
        v = float((self.velocity if self.drive is None else self.drive.true_velocity)[0])
        c, s = np.cos(self.pose[2]), np.sin(self.pose[2])
        return np.array([self.pose[0], self.pose[1], v * c, v * s, self.profile.radius])

    def people_distance(self) -> float:
        """Surface distance [m] from the footprint to the nearest person (inf: nobody)."""
        return np.inf if self.movers is None else self.movers.distances(self.pose[:2], self.profile.radius)[0]

    def clearance(self) -> float:
        """Distance [m] from the footprint to the nearest occupied cell of the true grid."""
        return float(self.world.clearance(self.pose[None, :2])[0]) - self.profile.radius

    def goal_distance(self) -> float:
        """Distance [m] from the robot to the scenario's goal."""
        return float(np.hypot(*(self.pose[:2] - self.goal)))


class Simulation:
    """One running episode: a `SimulatedRobot` and the `Navigator` that drives it. The navigator
    knows the scenario's map (not its unmapped obstacles, nor the movers) and gets the robot's pose
    estimate as odometry (the true pose under the ideal profile). `sense()` hands the navigator this
    cycle's odometry and scan (a new scan every scan period of the realism profile's lidar; the
    last one in between); `reference_path` is the first plan (None: no path from the start)."""

    def __init__(
        self,
        scenario: Scenario,
        global_planner: GlobalPlanner,
        local_planner: LocalPlanner,
        seed: int = 0,
        lidar: LidarConfig | None = None,
        navigation: NavigatorConfig | None = None,
        realism: RealismConfig | None = None,
    ) -> None:
        self.robot = SimulatedRobot(scenario, seed, lidar, realism=realism)
        platform = self.robot.profile.platform
        self.scan_period = self.robot.realism.robot(platform).scan_period if self.robot.drive else 0.0
        self._next_scan = 0.0
        self._last_scan: Scan | None = None
        self.navigator = Navigator(global_planner, local_planner, self.robot.profile, navigation)
        self.navigator.set_map(scenario.grid)
        self.navigator.update_odometry(self.robot.pose, self.robot.velocity, 0.0)
        decision = self.navigator.set_goal(self.robot.goal, 0.0)
        self.reference_path = decision.path
        self.no_path_reason = "" if decision.path is not None else decision.reason

    def sense(self) -> Scan:
        """This cycle's scan, handed to the navigator with the odometry (and, when the navigator
        follows the "oracle", the movers' truth)."""
        robot, now = self.robot, self.robot.time
        if self.navigator.config.movers == "oracle" and robot.movers is not None:
            self.navigator.update_movers(track_rows(oracle_tracks(robot.movers)))
        if robot.drive is None:
            scan = robot.scan()
            self.navigator.update_odometry(robot.pose, robot.velocity, now)
            self.navigator.update_scan(scan, now)
            return scan
        robot.drive.localise(now)
        self.navigator.update_odometry(robot.estimate, robot.velocity, now)
        if self._last_scan is None or now + 1e-9 >= self._next_scan:
            self._last_scan = robot.scan()
            self._next_scan = now + self.scan_period
            self.navigator.update_scan(self._last_scan, now)
        return self._last_scan


@dataclass(frozen=True)
class EpisodeConfig:
    """What shapes a closed-loop episode besides its scenario, planners and seed (`--config FILE`
    of `navlearn simulate` and `navlearn evaluate local`: a YAML with these sections)."""

    navigation: NavigatorConfig = field(default_factory=NavigatorConfig)
    """The navigation loop: re-planning period, costmap inflation, timeouts."""
    dwa: DWAConfig = field(default_factory=DWAConfig)
    """The DWA lattice and critics of the DWA-family local planners."""


PERSONAL_SPACE = 0.5
"""Surface-to-surface distance [m] from the footprint to a person under which the robot intrudes
on their personal space (the `intrusion_s` metric)."""


CycleHook = Callable[[RobotState, Scan, Step], None]
"""Called every cycle with the state and scan the command was chosen on and the navigator's step."""
StartHook = Callable[[Simulation], None]
"""Called once with the episode's `Simulation` before its first cycle (after its first plan)."""


def run_episode(
    scenario: Scenario,
    controller: str | LocalPlanner = "dwa",
    seed: int = 0,
    lidar: LidarConfig | None = None,
    config: EpisodeConfig | None = None,
    model: str | Path | None = None,
    keep_scans: bool = False,
    global_planner: str | GlobalPlanner = "astar",
    global_model: str | Path | None = None,
    on_cycle: CycleHook | None = None,
    on_start: StartHook | None = None,
    realism: RealismConfig | None = None,
) -> EpisodeRecord:
    """Run one seeded episode (the seed drives the lidar noise). `controller` and
    `global_planner` are registered names (`navlearn.registry`) or planner objects; `model` and
    `global_model` their model files; `config` the navigation loop's and the DWA's settings (the
    DWA's for a local planner given by name); `keep_scans` also records the scans and every plan
    (what a ROS bag of the episode holds); `realism` the realism profile (default ideal);
    `on_start` and `on_cycle` watch the episode (a live view, data collection) and must not change
    it."""
    config = config or EpisodeConfig()
    profile = robot_profile(scenario.robot)
    local = make_local_planner(controller, profile, config.dwa, model) if isinstance(controller, str) else controller
    glob = make_global_planner(global_planner, global_model) if isinstance(global_planner, str) else global_planner
    name = controller if isinstance(controller, str) else type(controller).__name__
    sim = Simulation(scenario, glob, local, seed, lidar, config.navigation, realism)
    robot, navigator = sim.robot, sim.navigator
    record = EpisodeRecord(scenario.name, name, seed, dt=profile.dt, goal=robot.goal.copy())
    record.final_pose = robot.pose.copy()
    if on_start is not None:
        on_start(sim)
    if sim.reference_path is None:
        record.outcome = "no_path"
        _record_global_plans(record, navigator)
        return record
    record.reference_path = sim.reference_path
    poses, vels, cmds, clear, chosen, modes = [], [], [], [], [], []
    people, boxes, people_dist, estimates = [], [], [], []
    times: list[float] = []
    scans: list[NDArray[np.float64]] = []
    shielded = 0
    outcome = "timeout"
    while robot.steps < robot.max_steps:
        state = robot.observed_state
        scan = sim.sense()
        step = navigator.step(robot.time)
        if step.reason == "goal_reached":
            outcome = "success"
            break
        if on_cycle is not None:
            on_cycle(state, scan, step)
        if keep_scans:
            scans.append(scan.ranges)
            path = navigator.path
            if path is not None and (not record.plans or record.plans[-1][1] is not path):
                record.plans.append((len(times), path))
        times.append(robot.time)
        poses.append(robot.pose)
        vels.append(robot.velocity)
        cmds.append(step.command)
        clear.append(robot.clearance())
        chosen.append(step.cycle.index if step.cycle is not None else -1)
        shielded += step.cycle is not None and step.cycle.shielded
        modes.append(step.mode)
        if robot.movers is not None:
            people.append(robot.movers.discs())
            boxes.append(robot.movers.boxes())
            if len(robot.movers.pos):
                people_dist.append(robot.people_distance())
        if robot.drive is not None:
            estimates.append(robot.estimate.copy())
        if robot.step(step.command):
            outcome = "collision"
            break
    else:
        if local.goal_reached(robot.observed_state):
            outcome = "success"
    record.outcome = outcome
    record.mover_collision = outcome == "collision" and robot.mover_collision
    record.final_pose = robot.pose
    record.final_velocity = robot.velocity
    record.replans = navigator.replans
    _record_global_plans(record, navigator)
    record.shield_acts = shielded
    if times:
        record.times, record.poses, record.velocities = np.array(times), np.array(poses), np.array(vels)
        record.commands, record.clearance = np.array(cmds), np.array(clear)
        record.chosen, record.modes = np.array(chosen, np.int64), modes
        if people:
            record.people, record.boxes = np.array(people), np.array(boxes)
            record.people_distance = np.array(people_dist)
        if estimates:
            record.estimates = np.array(estimates)
    if keep_scans:
        record.lidar = robot.world.lidar.config
        record.scans = np.array(scans).reshape(len(scans), len(robot.world.lidar.angles))
    return record


def _record_global_plans(record: EpisodeRecord, navigator: Navigator) -> None:
    """The global planner's calls, fallbacks and median call time [ms] of an episode."""
    seconds = navigator.plan_seconds
    record.global_plans, record.global_fallbacks = len(seconds), navigator.fallback_plans
    record.global_plan_ms = 1e3 * float(np.median(seconds)) if seconds else None
