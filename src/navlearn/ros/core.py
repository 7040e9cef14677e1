"""The ROS-free logic of the navigation node and of the ROS sim.

`Navigator` is what the node does each cycle, with plain numpy inputs and a `now` [s] from
whatever clock the adapter uses (ROS time, simulated time, a test's numbers): it keeps the map,
the latest odometry and scan with the times they arrived, validates and plans goals, re-plans
periodically and turns the local planner's output into a safe command. The rospy node
(`navlearn.ros.node`) only converts messages and calls it, so a ROS 2 node is a thin layer too.

Safety rules of `Navigator.step` (each gives a zero command and names its reason):
- no goal ("idle"), the goal reached ("goal_reached");
- odometry or scan older than its timeout, or never received ("stale_odom", "stale_scan");
- a planner that exposes its DWA cycle (`last_cycle`) reports no valid candidate
  ("no_valid_candidate": the node stops instead of DWA's rotate-in-place recovery);
- every command is passed through the robot profile's limits, NaN and inf becoming 0.

Goals are checked before planning: off the map, in an occupied, inscribed or unknown cell of the
costmap, or with no path, a goal is rejected with a reason. A goal that arrives before the map or
the first odometry waits for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.config import load_yaml
from navlearn.control.base import LocalPlanner, RobotState, Scan
from navlearn.control.dwa import DWAConfig, DWACycle, DWAPlanner
from navlearn.control.kinematics import PROFILES, RobotProfile, robot_profile
from navlearn.errors import ConfigError
from navlearn.maps import Costmap, GridMap
from navlearn.maps.costmap import INSCRIBED, NO_INFORMATION
from navlearn.planning import AStarConfig, AStarPlanner, GlobalPlanner
from navlearn.ros.config import GLOBAL_PLANNERS, LOCAL_PLANNERS, NodeConfig
from navlearn.sim.lidar import LidarConfig
from navlearn.sim.robot import step_robots
from navlearn.sim.scenarios import Scenario
from navlearn.sim.world import World


def resolve_profile(name_or_path: str) -> RobotProfile:
    """A built-in robot profile by name, or a YAML file of RobotProfile fields."""
    if name_or_path in PROFILES:
        return robot_profile(name_or_path)
    if Path(name_or_path).is_file():
        return load_yaml(RobotProfile, name_or_path)
    raise ConfigError(f"robot {name_or_path!r} is neither a built-in profile {sorted(PROFILES)} nor a YAML file")


def make_local_planner(
    name: str, profile: RobotProfile, dwa_config: DWAConfig | None = None, model: str = ""
) -> LocalPlanner:
    """The local planner of `name`: "dwa", or "learned" (the learned DWA with the model file
    `model`, a .pt or a .onnx of `navlearn export onnx --kind local`; empty: the shipped
    PPO-refined model)."""
    if name == "dwa":
        return DWAPlanner(profile, dwa_config)
    if name == "learned":
        from navlearn.control.learned.selector import LearnedDWAPlanner, shipped_model_path

        return LearnedDWAPlanner.from_file(model or shipped_model_path("ppo"), profile, dwa_config)
    raise ConfigError(f"unknown local planner {name!r}; available: {', '.join(LOCAL_PLANNERS)}")


def make_global_planner(name: str, model: str = "") -> GlobalPlanner:
    """The global planner of `name`: "astar", or "neural" with the checkpoint `model` (.pt or
    .onnx; empty: the shipped model) and A* as its fallback, so that a failed rollout does not
    strand the robot."""
    if name == "astar":
        return AStarPlanner(AStarConfig())
    if name == "neural":
        from navlearn.planning.neural.planner import NeuralPlanner

        return NeuralPlanner.from_checkpoint(model or None, fallback=True)
    raise ConfigError(f"unknown global planner {name!r}; available: {', '.join(GLOBAL_PLANNERS)}")


@dataclass(frozen=True)
class GoalDecision:
    """What became of a goal: accepted (and planned), waiting (for the map or odometry) or
    rejected, with the reason."""

    status: str
    """"accepted", "waiting" or "rejected"."""
    reason: str
    path: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class Step:
    """One control cycle's output: the command [v, w] to publish, why, and what to show."""

    command: NDArray[np.float64]
    reason: str
    """"drive", "idle", "goal_reached", "stale_odom", "stale_scan" or "no_valid_candidate"."""
    cycle: DWACycle | None = None
    """The DWA cycle behind the command (candidate trajectories for RViz), when there is one."""
    new_plan: NDArray[np.float64] | None = None
    """The path (N, 2) [m] when this cycle planned anew."""
    goal: GoalDecision | None = None
    """The decision on a goal that waited for the map or odometry, made this cycle."""


class Navigator:
    """The node's control logic (see the module docstring)."""

    def __init__(self, config: NodeConfig | None = None) -> None:
        self.config = config or NodeConfig()
        cfg = self.config
        self.profile = resolve_profile(cfg.robot)
        dwa = load_yaml(DWAConfig, cfg.dwa_config) if cfg.dwa_config else None
        self.local = make_local_planner(cfg.local_planner, self.profile, dwa, cfg.local_model)
        self.global_planner = make_global_planner(cfg.global_planner, cfg.global_model)
        self.costmap: Costmap | None = None
        self.goal: NDArray[np.float64] | None = None
        self.path: NDArray[np.float64] | None = None
        self._pending: NDArray[np.float64] | None = None
        self._odom: tuple[NDArray[np.float64], NDArray[np.float64], float] | None = None
        self._scan: tuple[Scan, float] | None = None
        self._planned_at = 0.0

    def set_map(self, grid: GridMap) -> None:
        """A new map: its costmap for planning (the active goal, if any, is re-planned next cycle)."""
        self.costmap = Costmap.from_grid(
            grid, self.profile.radius, self.config.inflation_radius, self.config.cost_scaling
        )
        self._planned_at = -np.inf

    def update_odometry(self, pose: ArrayLike, velocity: ArrayLike, now: float) -> None:
        """The robot's pose (x [m], y [m], theta [rad]) and velocity (v [m/s], w [rad/s]) at `now` [s]."""
        self._odom = (np.asarray(pose, dtype=np.float64), np.asarray(velocity, dtype=np.float64), now)

    def update_scan(self, scan: Scan, now: float) -> None:
        """The latest lidar scan, received at `now` [s]."""
        self._scan = (scan, now)

    def drop_goal(self) -> None:
        """Forget the goal (the robot stops at the next cycle)."""
        self.goal, self.path, self._pending = None, None, None

    def set_goal(self, goal_xy: ArrayLike, now: float) -> GoalDecision:
        """A new goal (x [m], y [m]) in the map frame: plan to it, or say why not. The previous goal
        is dropped either way."""
        self.drop_goal()
        goal = np.asarray(goal_xy, dtype=np.float64).reshape(-1)
        if goal.shape != (2,) or not np.isfinite(goal).all():
            return GoalDecision("rejected", f"goal must be two finite numbers, got {goal.tolist()}")
        if self.costmap is None or self._odom is None:
            self._pending = goal
            missing = "map" if self.costmap is None else "odometry"
            return GoalDecision("waiting", f"goal ({goal[0]:.2f}, {goal[1]:.2f}) waits for the {missing}")
        reason = self.goal_problem(goal)
        if reason:
            return GoalDecision("rejected", reason)
        path = self._plan(goal)
        if isinstance(path, str):
            return GoalDecision("rejected", path)
        self.goal, self.path, self._planned_at = goal, path, now
        length = float(np.hypot(*np.diff(path, axis=0).T).sum())
        return GoalDecision("accepted", f"goal ({goal[0]:.2f}, {goal[1]:.2f}) accepted: path {length:.2f} m", path)

    def goal_problem(self, goal: NDArray[np.float64]) -> str:
        """Why the costmap rules out a goal ("" if it does not)."""
        assert self.costmap is not None
        cells, inside = self.costmap.world_to_cell(goal)
        where = f"goal ({goal[0]:.2f}, {goal[1]:.2f})"
        if not inside[0]:
            (x0, y0), (w, h) = self.costmap.origin[:2], self.costmap.spec.size_m
            return f"{where} lies off the map (x {x0:.2f}..{x0 + w:.2f}, y {y0:.2f}..{y0 + h:.2f} m)"
        cost = int(self.costmap.data[cells[0, 0], cells[0, 1]])
        if cost == NO_INFORMATION:
            return f"{where} lies in unknown space"
        if cost >= INSCRIBED:
            return f"{where} lies in a wall or within the robot's radius of one (cost {cost})"
        return ""

    def _plan(self, goal: NDArray[np.float64]) -> NDArray[np.float64] | str:
        """A path (N, 2) from the current position to `goal`, or why there is none."""
        assert self.costmap is not None and self._odom is not None
        start = self._odom[0][:2]
        result = self.global_planner.plan(self.costmap, start, goal)
        if not result.ok:
            return f"no path to goal ({goal[0]:.2f}, {goal[1]:.2f}): {result.status.name}: {result.message}"
        path = np.vstack([start[None], result.path[1:-1], goal[None]])
        self.local.set_plan(path, goal)
        return path

    def step(self, now: float) -> Step:
        """One control cycle at `now` [s]."""
        decision = None
        if self._pending is not None and self.costmap is not None and self._odom is not None:
            decision = self.set_goal(self._pending, now)
        if self.goal is None:
            return Step(np.zeros(2), "idle", goal=decision)
        cfg = self.config
        if self._odom is None or now - self._odom[2] > cfg.odom_timeout:
            return Step(np.zeros(2), "stale_odom", goal=decision)
        if self._scan is None or now - self._scan[1] > cfg.scan_timeout:
            return Step(np.zeros(2), "stale_scan", goal=decision)
        state = RobotState(self._odom[0], self._odom[1])
        if self.local.goal_reached(state):
            self.goal, self.path = None, None
            return Step(np.zeros(2), "goal_reached", goal=decision)
        new_plan = decision.path if decision is not None else None
        due = cfg.replan_period > 0 and now - self._planned_at >= cfg.replan_period
        if due or self._planned_at == -np.inf:  # periodically, and at once on a new map
            path = self._plan(self.goal)
            self._planned_at = now
            if not isinstance(path, str):
                self.path = new_plan = path
        command = self.local.compute(state, self._scan[0])
        cycle = getattr(self.local, "last_cycle", None)
        cycle = cycle if isinstance(cycle, DWACycle) else None
        if cycle is not None and not cycle.valid.any():
            return Step(np.zeros(2), "no_valid_candidate", cycle, new_plan, decision)
        safe = self.profile.clip_command([command.v, command.w])
        return Step(safe, "drive", cycle, new_plan, decision)


class SimulatedRobot:
    """The world of the ROS sim: a scenario's true grid, the robot's motion model and its lidar.
    `step(command)` advances one control period and returns whether the robot collided (a
    collided robot stays where it is, stopped)."""

    def __init__(self, scenario: Scenario, seed: int = 0, lidar: LidarConfig | None = None) -> None:
        self.scenario = scenario
        self.profile = robot_profile(scenario.robot)
        self.world = World(scenario.grid, scenario.obstacles, lidar)
        self.rng = np.random.default_rng(seed)
        self.pose = np.array(scenario.start, dtype=np.float64)
        self.velocity = np.zeros(2)
        self.collided = False
        self.steps = 0

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.steps * self.profile.dt

    def scan(self) -> NDArray[np.float64]:
        """Lidar ranges (beams,) [m] at the current pose (inf: no return)."""
        return self.world.lidar.scan(self.pose[None], self.rng)[0]

    def step(self, command: ArrayLike) -> bool:
        """Execute a command [v, w] for one control period; True once the robot has collided."""
        self.steps += 1
        if self.collided:
            return True
        cmd = np.asarray(command, dtype=np.float64).reshape(1, 2)
        pose, vel = step_robots(self.profile, self.pose[None], self.velocity[None], cmd)
        if self.world.collides(pose[:, :2], self.profile.radius)[0]:
            self.collided, self.velocity = True, np.zeros(2)
        else:
            self.pose, self.velocity = pose[0], vel[0]
        return self.collided

    def goal_distance(self) -> float:
        """Distance [m] from the robot to the scenario's goal."""
        return float(np.hypot(*(self.pose[:2] - np.asarray(self.scenario.goal))))
