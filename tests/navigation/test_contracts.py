"""Contracts every registered planner keeps, checked through the registries (a new planner is
tested here by registering it): the shipped checkers (`navlearn.evaluation.contracts`, which
planner authors call from their own tests) on each, what the shipped planners promise beyond
them, and that the checkers catch each broken promise."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from navlearn.control.base import Command, RobotState, Scan
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.control.learned.selector import shipped_model_path
from navlearn.errors import InputError, PluginError
from navlearn.evaluation.contracts import FREE_GOAL, FREE_START, check_global_planner, check_local_planner
from navlearn.maps import Costmap, resolve_map
from navlearn.maps.costmap import INSCRIBED
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.planning import PlanResult, PlanStatus
from navlearn.registry import GLOBAL_PLANNERS, LOCAL_PLANNERS, make_global_planner, make_local_planner
from navlearn.sim.episode import SimulatedRobot, run_episode
from navlearn.sim.scenarios import load_scenario
from tests.test_registry import PurePursuit

MODELS = {"learned": str(shipped_model_path("ppo"))}


@pytest.fixture(scope="module")
def costmap() -> Costmap:
    return Costmap.from_grid(resolve_map("turtlebot3_world"), robot_radius=0.105)


@pytest.fixture(scope="module")
def paper_model(tmp_path_factory: pytest.TempPathFactory) -> str:
    """An untrained paper-variant checkpoint (none is shipped): its plans come from the A* fallback."""
    from navlearn.planning.neural.model import ModelConfig, build_model, save_model

    config = ModelConfig(variant="paper", size=32, width=8)
    return str(save_model(tmp_path_factory.mktemp("paper") / "paper.pt", build_model(config), config))


@pytest.mark.parametrize("name", GLOBAL_PLANNERS.names())
def test_global_planners_return_plan_results_and_never_cross_a_wall(
    name: str, costmap: Costmap, paper_model: str
) -> None:
    planner = make_global_planner(
        name, paper_model if name == "neural_paper" else None, fallback=name == "neural_paper"
    )
    check_global_planner(planner)
    ok = planner.plan(costmap, (-2.0, -0.5), (1.9, 0.6))
    assert isinstance(ok, PlanResult) and ok.status is PlanStatus.OK
    cells = ok.cells
    assert np.abs(np.diff(cells, axis=0)).max() <= 1  # 8-connected
    assert (costmap.data[cells[:, 0], cells[:, 1]] < INSCRIBED).all()
    assert np.allclose(ok.path[0], (-2.0, -0.5), atol=costmap.resolution)
    assert planner.plan(costmap, (0.0, 0.0), (1.9, 0.6)).status is PlanStatus.START_OCCUPIED  # the centre pillar
    assert planner.plan(costmap, (-2.0, -0.5), (0.0, 0.0)).status is PlanStatus.GOAL_OCCUPIED
    assert planner.plan(costmap, (-2.0, -0.5), (99.0, 0.0)).status is PlanStatus.OUT_OF_BOUNDS
    with pytest.raises(InputError, match=r"start must be one point \(x, y\), got shape \(2, 2\)"):
        planner.plan(costmap, [(-2.0, -0.5), (-1.9, -0.5)], (1.9, 0.6))  # its second row was taken as the goal


@pytest.mark.parametrize("name", LOCAL_PLANNERS.names())
def test_local_planners_drive_within_the_profile_and_never_execute_an_invalid_candidate(name: str) -> None:
    planner = make_local_planner(name, TURTLEBOT3_BURGER, model=MODELS.get(name))
    check_local_planner(planner)
    record = run_episode(load_scenario("obstacle"), planner, seed=0)
    assert record.outcome == "success"
    p = TURTLEBOT3_BURGER
    v, w = record.commands[:, 0], record.commands[:, 1]
    assert np.isfinite(record.commands).all()
    assert (v >= p.v_min - 1e-12).all() and (v <= p.v_max + 1e-12).all() and (np.abs(w) <= p.w_max + 1e-12).all()
    selected = np.array(record.modes) == "select"
    assert (record.chosen[selected] >= 0).all() and (record.chosen[~selected] == -1).all()


@pytest.mark.parametrize("name", LOCAL_PLANNERS.names())
def test_local_planners_stop_when_no_candidate_is_valid(name: str) -> None:
    scenario = load_scenario("static")
    robot = SimulatedRobot(scenario)
    local = make_local_planner(name, TURTLEBOT3_BURGER, model=MODELS.get(name))
    nav = Navigator(make_global_planner("astar"), local, TURTLEBOT3_BURGER, NavigatorConfig(on_no_valid="stop"))
    nav.set_map(scenario.grid)
    nav.update_odometry(robot.pose, robot.velocity, 0.0)
    assert nav.set_goal(scenario.goal, 0.0).status == "accepted"
    scan = robot.scan()
    nav.update_scan(type(scan)(np.full_like(scan.ranges, 0.05), scan.angles), 0.0)  # walls closer than the radius
    step = nav.step(0.0)
    assert step.reason == "no_valid_candidate" and np.array_equal(step.command, [0.0, 0.0])


class _Straight:
    """A broken global planner: the straight line from start to goal, OK whatever lies between."""

    def __init__(self, end: tuple[float, float] | None = None) -> None:
        self.end = end

    def plan(self, costmap: Costmap, start_xy: object, goal_xy: object) -> PlanResult:
        a, b = np.asarray(start_xy, float), np.asarray(self.end or goal_xy, float)
        path = a + np.linspace(0.0, 1.0, 50)[:, None] * (b - a)
        return PlanResult(PlanStatus.OK, costmap.world_to_cell(path)[0], path)


class _Raising:
    """A global planner that raises where it finds no path."""

    def plan(self, costmap: Costmap, start_xy: object, goal_xy: object) -> PlanResult:
        result = make_global_planner("astar").plan(costmap, start_xy, goal_xy)
        if not result.ok:
            raise ValueError("goal off the map")
        return result


class _Astar:
    """A global planner that answers through A* and then breaks one promise (`mistake`)."""

    def __init__(self, mistake: str) -> None:
        self.astar, self.mistake = make_global_planner("astar"), mistake

    def plan(self, costmap: Costmap, start_xy: object, goal_xy: object) -> PlanResult:
        result = self.astar.plan(costmap, start_xy, goal_xy)
        return replace(result, message="" if self.mistake == "silent" else result.message)


@pytest.mark.parametrize(
    ("planner", "error"),
    [
        (_Straight(), "_Straight.plan's path crosses an occupied or inscribed cell"),
        (_Straight(end=(1.0, 0.6)), "_Straight.plan's path ends 0.90 m from the goal"),
        (_Astar("silent"), "_Astar.plan's failed PlanResult for a start inside an obstacle says nothing"),
        (_Raising(), "_Raising.plan raised ValueError (goal off the map) for a start inside an obstacle"),
    ],
)
def test_the_global_checker_finds_each_broken_promise(planner: object, error: str) -> None:
    with pytest.raises(PluginError, match=re.escape(error)):
        check_global_planner(planner)  # type: ignore[arg-type]


def test_the_global_checker_refuses_an_ok_plan_from_inside_a_wall(costmap: Costmap) -> None:
    """A planner that gives A*'s plan between the free points and the straight line for any other
    query: an OK plan from inside the pillar."""

    class FromAnywhere(_Astar):
        def plan(self, costmap: Costmap, start_xy: object, goal_xy: object) -> PlanResult:
            if tuple(start_xy) == FREE_START and tuple(goal_xy) == FREE_GOAL:  # type: ignore[arg-type]
                return super().plan(costmap, start_xy, goal_xy)
            return _Straight().plan(costmap, start_xy, goal_xy)

    with pytest.raises(PluginError, match="returned an OK plan for a start inside an obstacle"):
        check_global_planner(FromAnywhere("none"))


class _Broken(PurePursuit):
    """A local planner (the pure pursuit of tests/test_registry.py) with one broken promise."""

    def __init__(self, mistake: str) -> None:
        super().__init__(TURTLEBOT3_BURGER)
        self.mistake = mistake

    def compute(self, state: RobotState, scan: Scan) -> Command:
        command = super().compute(state, scan)
        if self.mistake == "too fast":
            return Command(2 * TURTLEBOT3_BURGER.v_max, command.w)
        if self.mistake == "nan beams" and not np.isfinite(scan.ranges).all():
            return Command(float(np.min(scan.ranges)), 0.0)  # NaN
        return command

    def goal_reached(self, state: RobotState) -> bool:
        return {"never arrives": False, "always arrived": True}.get(self.mistake, super().goal_reached(state))


@pytest.mark.parametrize(
    ("mistake", "error"),
    [
        ("too fast", "_Broken.compute asked for v 0.440 m/s, w 0.000 rad/s, beyond turtlebot3_burger's v in"),
        ("nan beams", "_Broken.compute returned Command(v=nan, w=0.0), not a Command of finite numbers"),
        ("never arrives", "_Broken.goal_reached is False at the goal itself"),
        ("always arrived", "_Broken.goal_reached is True 2 m from the goal"),
    ],
)
def test_the_local_checker_finds_each_broken_promise(mistake: str, error: str) -> None:
    with pytest.raises(PluginError, match=re.escape(error)):
        check_local_planner(_Broken(mistake))


def test_a_pure_pursuit_keeps_the_local_contract() -> None:
    """The checker asks nothing of the DWA family's (no candidate table, no `cycle`)."""
    check_local_planner(PurePursuit(TURTLEBOT3_BURGER))
