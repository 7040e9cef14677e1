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
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.control.base import LocalPlanner, RobotState, Scan
from navlearn.control.dwa import DWAConfig
from navlearn.control.kinematics import RobotProfile, robot_profile
from navlearn.errors import InputError
from navlearn.geometry import cross_track_errors
from navlearn.navigation import Navigator, NavigatorConfig, Step
from navlearn.navigation.navigator import Situation, goal_reached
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

Moved = tuple[NDArray[np.float64], NDArray[np.float64], bool]
"""A robot's motion over one period computed by a batched caller: pose (3,), velocity (2,),
whether that pose touches the true grid."""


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
    plan_errors: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """Distance [m] from the true pose to the global plan the local planner followed when
    `commands[i]` was chosen (the plan in force: the latest re-plan; NaN in a cycle without one)."""
    chosen: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    modes: list[str] = field(default_factory=list)
    replans: int = 0
    stalls: int = 0
    """Stalls the navigator detected and recovered from (`NavigatorConfig.progress_timeout`)."""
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
    final_clearance: float = np.inf
    """`clearance` at the final pose [m] (<= 0 after a collision with the true grid)."""
    final_people_distance: float = np.inf
    """`people_distance` at the final pose [m] (negative: overlapping a person)."""
    arrived_true: bool = False
    """Whether the local planner's goal check passes on the final true pose (the run's success is
    judged on the pose estimate, which under a realism profile is not the true pose)."""
    scans: NDArray[np.float64] | None = None
    """With `keep_scans`: the lidar ranges (N, B) [m] that `commands[i]` was chosen on."""
    lidar: LidarConfig | None = None
    """With `keep_scans`: the lidar that took them."""
    plans: list[tuple[int, NDArray[np.float64]]] = field(default_factory=list)
    """With `keep_scans`: (cycle index, path (M, 2)) of every plan the local planner was given,
    the reference path at cycle 0 first."""
    mover_collision: bool = False
    """Whether the collision that ended the episode touched a mover."""
    no_path_reason: str = ""
    """With outcome "no_path": why the goal was rejected (the global planner's or the goal check's words)."""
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


def lidar_config(profile: RobotProfile, realism: RealismConfig, lidar: LidarConfig | None = None) -> LidarConfig:
    """The lidar a robot of `profile` carries: `lidar` if given, else the realism profile's for
    it (the default lidar under the ideal profile)."""
    if lidar is not None:
        return lidar
    return LidarConfig() if realism.ideal else realism.robot(profile.platform).lidar


class SimulatedRobot:
    """The world of one episode: a scenario's true grid, unmapped obstacles and movers, the
    robot's true state, its motion model and its lidar (noise from `seed`), under a realism
    profile (`navlearn.sim.realism`; ideal: the acceleration-limited model and exact odometry;
    else `navlearn.sim.drive`, its lidar the profile's for this robot unless `lidar` is given).
    `velocity` is the odometry's (the encoders'); `estimate` the pose the navigator is given. With
    `freeze_on_collision` (the ROS sim) a colliding step leaves the robot where it was, stopped;
    without it (episodes) the robot moves into the contact pose, where the episode ends. `world`
    shares one `World` of this scenario and lidar between robots (a batch, `navlearn.sim.batch`)."""

    def __init__(
        self,
        scenario: Scenario,
        seed: int = 0,
        lidar: LidarConfig | None = None,
        freeze_on_collision: bool = False,
        realism: RealismConfig | None = None,
        world: World | None = None,
    ) -> None:
        self.scenario = scenario
        self.profile = robot_profile(scenario.robot)
        self.realism = realism or IDEAL
        lidar = lidar_config(self.profile, self.realism, lidar)
        if world is None:
            world = World(scenario.grid, scenario.obstacles, lidar)
        elif world.known is not scenario.grid or world.lidar.config != lidar:
            raise InputError(f"scenario {scenario.name!r}: a shared World must be of its grid and its lidar")
        self.world = world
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
            raise InputError(  # the scenario holds its start on the map: the footprint may still leave it
                f"scenario {scenario.name!r}: at the start ({self.pose[0]:.3f}, {self.pose[1]:.3f}) the robot's "
                f"footprint (radius {self.profile.radius:g} m) overlaps a wall or obstacle or leaves the map"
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

    def scan(self, cast: NDArray[np.float64] | None = None) -> Scan:
        """The lidar scan at the current pose, occluded by the movers (inf: no return). `cast`:
        this pose's exact ranges (beams,) [m] when a batched caller cast them (`Lidar.cast`; a
        robot without movers); the noise is this robot's either way."""
        lidar = self.world.lidar
        if cast is None:
            occluders = (None, None) if self.movers is None else (self.movers.discs(), self.movers.boxes())
            exact = lidar.cast(self.pose[None], *occluders)
        elif self.movers is None:
            exact = np.array(cast, dtype=np.float64).reshape(1, lidar.config.beams)
        else:
            raise InputError("a robot among movers casts its own scans (they occlude its lidar)")
        return Scan(lidar.corrupt(exact, self.rng)[0], lidar.angles, lidar.config.range_max)

    @property
    def batchable(self) -> bool:
        """Whether `step` may take a batched caller's motion (`moved`): the ideal profile, no movers."""
        return self.drive is None and self.movers is None and not self.freeze_on_collision

    def step(self, command: ArrayLike, moved: Moved | None = None) -> bool:
        """Execute a command [v, w] for one control period (the movers move with it); True if the
        robot collided. `moved`: (pose (3,), velocity (2,), whether that pose touches the true
        grid) when a batched caller (`navlearn.sim.batch`) stepped this `batchable` robot already."""
        self.steps += 1
        if self.collided and self.freeze_on_collision:
            return True
        if moved is not None:
            if not self.batchable:
                raise InputError("only an ideal robot without movers takes a batched caller's motion")
            self.pose, self.velocity, self.collided = moved[0], moved[1], bool(moved[2])
            return self.collided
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
        world: World | None = None,
    ) -> None:
        self.robot = SimulatedRobot(scenario, seed, lidar, realism=realism, world=world)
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

    def sense(self, cast: NDArray[np.float64] | None = None) -> Scan:
        """This cycle's scan, handed to the navigator with the odometry (and, when the navigator
        follows the "oracle", the movers' truth); `cast` as in `SimulatedRobot.scan`."""
        robot, now = self.robot, self.robot.time
        if self.navigator.config.movers == "oracle" and robot.movers is not None:
            self.navigator.update_movers(track_rows(oracle_tracks(robot.movers)))
        if robot.drive is None:
            scan = robot.scan(cast)
            self.navigator.update_odometry(robot.pose, robot.velocity, now)
            self.navigator.update_scan(scan, now)
            return scan
        robot.drive.localise(now)
        self.navigator.update_odometry(robot.estimate, robot.velocity, now)
        if self._last_scan is None or now + 1e-9 >= self._next_scan:
            self._last_scan = robot.scan(cast)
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
EndRule = Callable[[NDArray[np.float64], int], str | None]
"""A benchmark's own ending, asked after every cycle's motion (unless the robot collided) with
the robot's true pose (x, y, heading) and the cycles so far: an outcome ends the episode there
(BARN's: `evaluation.suites.BarnEnding`)."""


class Episode:
    """One seeded episode, cycle by cycle (`run_episode`'s arguments, besides `world`: a `World`
    of this scenario shared by a batch). A cycle is `begin` (sense, then the navigator's checks
    and re-plan: a `Step` when the cycle ends early, else the `Situation` the local planner
    chooses in), the navigator's `finish` of the local planner's command, then `end` (record and
    move). `run_episode` runs them one episode at a time; `navlearn.evaluation.batched` runs many
    in lock step, with the lidar, the local planners and the motion batched. `record` is complete
    once `done`."""

    def __init__(
        self,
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
        world: World | None = None,
        end_rule: EndRule | None = None,
    ) -> None:
        config = config or EpisodeConfig()
        profile = robot_profile(scenario.robot)
        if isinstance(controller, str):
            local = make_local_planner(controller, profile, config.dwa, model)
        else:
            local = controller
        glob = make_global_planner(global_planner, global_model) if isinstance(global_planner, str) else global_planner
        name = controller if isinstance(controller, str) else type(controller).__name__
        self.sim = Simulation(scenario, glob, local, seed, lidar, config.navigation, realism, world)
        self.robot, self.navigator, self.local = self.sim.robot, self.sim.navigator, local
        self.keep_scans, self.on_cycle, self.end_rule = keep_scans, on_cycle, end_rule
        self.record = EpisodeRecord(scenario.name, name, seed, dt=profile.dt, goal=self.robot.goal.copy())
        self.record.final_pose = self.robot.pose.copy()
        self.done = False
        if on_start is not None:
            on_start(self.sim)
        if self.sim.reference_path is None:
            self.record.outcome, self.record.no_path_reason = "no_path", self.sim.no_path_reason
            _record_global_plans(self.record, self.navigator)
            self.done = True
            return
        self.record.reference_path = self.sim.reference_path
        self._rows: dict[str, list[Any]] = {name: [] for name in _ROWS}
        self._shielded = 0
        self._state: RobotState | None = None
        self._scan: Scan | None = None
        if self.robot.steps >= self.robot.max_steps:  # a time limit under one period
            self._close("success" if goal_reached(local, self.robot.observed_state) else "timeout")

    def begin(self, cast: NDArray[np.float64] | None = None) -> Situation | Step:
        """Sense (`cast` as in `SimulatedRobot.scan`) and run the navigator's checks and re-plan."""
        self._state = self.robot.observed_state
        self._scan = self.sim.sense(cast)
        return self.navigator.begin(self.robot.time)

    def end(
        self,
        step: Step,
        clearance: float | None = None,
        moved: Moved | None = None,
    ) -> None:
        """Record the cycle's step and execute its command; `clearance` (this cycle's, [m]) and
        `moved` (as in `SimulatedRobot.step`) when a batched caller computed them."""
        robot, rows = self.robot, self._rows
        if step.reason == "goal_reached":
            return self._close("success")
        assert self._state is not None and self._scan is not None, "end() follows begin()"
        if self.on_cycle is not None:
            self.on_cycle(self._state, self._scan, step)
        if self.keep_scans:
            rows["scans"].append(self._scan.ranges)
            path = self.navigator.path
            if path is not None and (not self.record.plans or self.record.plans[-1][1] is not path):
                self.record.plans.append((len(rows["times"]), path))
        rows["times"].append(robot.time)
        rows["poses"].append(robot.pose)
        rows["velocities"].append(robot.velocity)
        rows["commands"].append(step.command)
        rows["clearance"].append(robot.clearance() if clearance is None else clearance)
        plan = self.navigator.path
        rows["plan_errors"].append(np.nan if plan is None else float(cross_track_errors(robot.pose[None], plan)[0]))
        rows["chosen"].append(step.cycle.index if step.cycle is not None else -1)
        self._shielded += step.cycle is not None and step.cycle.shielded
        rows["modes"].append(step.mode)
        if robot.movers is not None:
            rows["people"].append(robot.movers.discs())
            rows["boxes"].append(robot.movers.boxes())
            if len(robot.movers.pos):
                rows["people_distance"].append(robot.people_distance())
        if robot.drive is not None:
            rows["estimates"].append(robot.estimate.copy())
        if robot.step(step.command, moved):
            return self._close("collision")
        if self.end_rule is not None and (outcome := self.end_rule(robot.pose, robot.steps)) is not None:
            return self._close(outcome)
        if robot.steps >= robot.max_steps:
            self._close("success" if goal_reached(self.local, robot.observed_state) else "timeout")

    def _close(self, outcome: str) -> None:
        """Finish the record with its outcome."""
        record, robot, rows = self.record, self.robot, self._rows
        record.outcome = outcome
        record.mover_collision = outcome == "collision" and robot.mover_collision
        record.final_pose = robot.pose
        record.final_velocity = robot.velocity
        record.final_clearance, record.final_people_distance = robot.clearance(), robot.people_distance()
        record.arrived_true = goal_reached(self.local, robot.state)
        record.replans = self.navigator.replans
        record.stalls = self.navigator.stalls
        _record_global_plans(record, self.navigator)
        record.shield_acts = self._shielded
        if rows["times"]:
            record.times, record.poses = np.array(rows["times"]), np.array(rows["poses"])
            record.velocities, record.commands = np.array(rows["velocities"]), np.array(rows["commands"])
            record.clearance, record.chosen = np.array(rows["clearance"]), np.array(rows["chosen"], np.int64)
            record.plan_errors = np.array(rows["plan_errors"])
            record.modes = rows["modes"]
            if rows["people"]:
                record.people, record.boxes = np.array(rows["people"]), np.array(rows["boxes"])
                record.people_distance = np.array(rows["people_distance"])
            if rows["estimates"]:
                record.estimates = np.array(rows["estimates"])
        if self.keep_scans:
            scans, beams = rows["scans"], len(robot.world.lidar.angles)
            record.lidar = robot.world.lidar.config
            record.scans = np.array(scans).reshape(len(scans), beams)
        self.done = True


_ROWS = (
    "times", "poses", "velocities", "commands", "clearance", "plan_errors", "chosen", "modes", "people", "boxes",
    "people_distance", "estimates", "scans",
)  # fmt: skip
"""The per-cycle columns an `Episode` collects."""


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
    end_rule: EndRule | None = None,
) -> EpisodeRecord:
    """Run one seeded episode (the seed drives the lidar noise). `controller` and
    `global_planner` are registered names (`navlearn.registry`) or planner objects; `model` and
    `global_model` their model files; `config` the navigation loop's and the DWA's settings (the
    DWA's for a local planner given by name); `keep_scans` also records the scans and every plan
    (what a ROS bag of the episode holds); `realism` the realism profile (default ideal);
    `on_start` and `on_cycle` watch the episode (a live view, data collection) and must not change
    it; `end_rule` a benchmark's own ending (`EndRule`)."""
    episode = Episode(
        scenario, controller, seed, lidar, config, model, keep_scans, global_planner, global_model, on_cycle,
        on_start, realism, end_rule=end_rule,
    )  # fmt: skip
    while not episode.done:
        begun = episode.begin()
        if isinstance(begun, Step):
            episode.end(begun)
        else:
            episode.end(episode.navigator.finish(begun, episode.local.compute(begun.state, begun.scan)))
    return episode.record


def _record_global_plans(record: EpisodeRecord, navigator: Navigator) -> None:
    """The global planner's calls, fallbacks and median call time [ms] of an episode."""
    seconds = navigator.plan_seconds
    record.global_plans, record.global_fallbacks = len(seconds), navigator.fallback_plans
    record.global_plan_ms = 1e3 * float(np.median(seconds)) if seconds else None
