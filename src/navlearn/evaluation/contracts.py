"""Checks that a planner keeps the interface the navigation loop calls it through, for the
authors of planners (as Gymnasium's `check_env` is for environments): call them from your own
tests. Each raises `PluginError` naming the first broken promise; none judges how well a planner
plans or drives (`navlearn evaluate` measures that).

- `check_global_planner`: on the shipped `turtlebot3_world` map, a query between two free points
  gives an OK `PlanResult` whose path runs from the start to the goal (the navigation loop's
  `path_problem`) through traversable straight segments; a start or a goal in the centre pillar
  and a goal off the map give a failed result (not an exception).
- `check_local_planner`: commands within the robot's limits as `Command`s of finite v and w, on a
  scan with inf and NaN beams too; `goal_reached` says True at the goal and False 2 m from it;
  one closed-loop episode of the paper's static scenario runs to its end.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from navlearn.control.base import Command, LocalPlanner, RobotState, Scan
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile, robot_profile
from navlearn.errors import PluginError, first_line
from navlearn.maps import Costmap, resolve_map
from navlearn.navigation.navigator import checked_command, checked_plan, goal_reached, path_problem
from navlearn.planning import GlobalPlanner, PlanResult
from navlearn.planning.lines import line_traversable
from navlearn.registry import make_global_planner, make_local_planner
from navlearn.sim.episode import run_episode
from navlearn.sim.scenarios import load_scenario

FREE_START, FREE_GOAL = (-2.0, -0.5), (1.9, 0.6)
"""A query on `turtlebot3_world` between two free points [m] (the README's)."""
PILLAR = (0.0, 0.0)
"""The centre of `turtlebot3_world`'s middle pillar [m]: occupied."""
OFF_MAP = (99.0, 0.0)


def check_global_planner(planner: GlobalPlanner | str) -> None:
    """PluginError unless `planner` (or the planner registered under that name, built with no
    model and no fallback) keeps the global planner's contract (module docstring)."""
    planner = make_global_planner(planner) if isinstance(planner, str) else planner
    name = type(planner).__name__
    costmap = Costmap.from_grid(resolve_map("turtlebot3_world"), robot_radius=TURTLEBOT3_BURGER.radius)
    result = _planned(planner, costmap, FREE_START, FREE_GOAL, "two free points")
    if not result.ok:
        raise PluginError(f"{name}.plan found no path between two free points: {result.status.name}: {result.message}")
    start, goal = np.array(FREE_START), np.array(FREE_GOAL)
    if problem := path_problem(result.path, start, goal, costmap.spec):
        raise PluginError(f"{name}.plan's path {problem}")
    cells, _ = costmap.world_to_cell(result.path)
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        if not line_traversable(costmap.data, a, b):
            raise PluginError(f"{name}.plan's path crosses an occupied or inscribed cell between cells {a} and {b}")
    for query, what in (
        ((PILLAR, FREE_GOAL), "a start inside an obstacle"),
        ((FREE_START, PILLAR), "a goal inside an obstacle"),
        ((FREE_START, OFF_MAP), "a goal off the map"),
    ):
        if (failed := _planned(planner, costmap, *query, what)).ok:
            raise PluginError(f"{name}.plan returned an OK plan for {what} (want a failed PlanResult saying why)")
        if not failed.message:
            raise PluginError(f"{name}.plan's failed PlanResult for {what} says nothing (PlanResult.message)")


def check_local_planner(
    planner: LocalPlanner | str, robot: str = "turtlebot3_burger", model: str | None = None
) -> None:
    """PluginError unless `planner` (or the planner registered under that name, built with
    `model`) keeps the local planner's contract (module docstring) driving `robot` (a profile
    name or YAML file: the one the planner was built for)."""
    profile = robot_profile(robot)
    local = make_local_planner(planner, profile, model=model) if isinstance(planner, str) else planner
    name = type(local).__name__
    goal = np.array([2.0, 0.0])
    local.set_plan(np.array([[0.0, 0.0], [1.0, 0.0], goal]), goal)
    state = RobotState(np.zeros(3), np.zeros(2))
    angles = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    ranges = np.full(360, 3.0)
    ranges[::7], ranges[3::7] = np.inf, np.nan  # no returns, dropped beams
    for scan in (Scan(np.full(360, 3.0), angles), Scan(ranges, angles)):
        _check_limits(name, checked_command(local, local.compute(state, scan)), profile)
    if goal_reached(local, RobotState(np.array([*goal, 0.0]), np.zeros(2))) is not True:
        raise PluginError(f"{name}.goal_reached is False at the goal itself")
    if goal_reached(local, state):
        raise PluginError(f"{name}.goal_reached is True 2 m from the goal")
    scenario = replace(load_scenario("static"), robot=robot)
    run_episode(scenario, local, seed=0)  # the loop checks each command and goal check


def _planned(
    planner: GlobalPlanner, costmap: Costmap, start: tuple[float, float], goal: tuple[float, float], what: str
) -> PlanResult:
    """`planner`'s answer from `start` to `goal` [m] (`checked_plan`), a query of `what`: PluginError
    if it raises (a query it cannot answer is a failed PlanResult saying why)."""
    try:
        result = planner.plan(costmap, start, goal)
    except Exception as exc:
        raise PluginError(
            f"{type(planner).__name__}.plan raised {type(exc).__name__} ({first_line(exc)}) for {what} "
            "(want a PlanResult, failed and saying why where there is no path)"
        ) from exc
    return checked_plan(planner, result)


def _check_limits(name: str, command: Command, profile: RobotProfile) -> None:
    """PluginError unless `command` is within `profile`'s limits (the loop clips what is beyond
    them: the robot would not drive as the planner asked)."""
    if not (profile.v_min - 1e-9 <= command.v <= profile.v_max + 1e-9 and abs(command.w) <= profile.w_max + 1e-9):
        raise PluginError(
            f"{name}.compute asked for v {command.v:.3f} m/s, w {command.w:.3f} rad/s, beyond {profile.name}'s "
            f"v in [{profile.v_min}, {profile.v_max}] m/s, |w| <= {profile.w_max} rad/s"
        )
