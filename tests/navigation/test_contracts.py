"""Contracts every registered planner keeps, checked through the registries (a new planner is
tested here by registering it)."""

from __future__ import annotations

import numpy as np
import pytest

from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.control.learned.selector import shipped_model_path
from navlearn.errors import InputError
from navlearn.maps import Costmap, resolve_map
from navlearn.maps.costmap import INSCRIBED
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.planning import PlanResult, PlanStatus
from navlearn.registry import GLOBAL_PLANNERS, LOCAL_PLANNERS, make_global_planner, make_local_planner
from navlearn.sim.episode import SimulatedRobot, run_episode
from navlearn.sim.scenarios import load_scenario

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
