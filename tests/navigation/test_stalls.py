"""The progress check (`NavigatorConfig.progress_timeout`): a robot held in one spot is sent
another way past what holds it, and a robot that moves is left alone."""

import numpy as np
import pytest

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.errors import ConfigError
from navlearn.maps import GridMap
from navlearn.maps.costmap import INSCRIBED
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.registry import make_global_planner

RES = 0.05
GOAL = (4.0, 1.5)
NO_RETURNS = Scan(np.full(8, np.inf), np.linspace(-np.pi, np.pi, 8, endpoint=False))


def _two_doors(wide_door: bool = True) -> GridMap:
    """A 5 x 3 m room split by a wall at x = 2.5 m with a narrow door at y = 1.5 m (0.25 m: the
    0.21 m Burger fits, A* takes it) and, unless `wide_door` is False, a wide one at y = 2.5-3 m."""
    occ = np.zeros((60, 100), bool)
    occ[:, 50] = True
    occ[28:33, 50] = False
    if wide_door:
        occ[50:60, 50] = False
    return GridMap.from_occupancy(occ, RES)


def _held(
    grid: GridMap, seconds: float, timeout: float = 10.0, moving: bool = False, background: bool = False
) -> Navigator:
    """A navigator driving to GOAL whose odometry stays at (2.1, 1.5) m in front of the narrow
    door (or, `moving`, creeps 0.1 m/s along y) for `seconds` of 0.1 s cycles; `background`:
    its plans in the worker thread, each cycle after the first waiting for the plan the last
    one started (the cycles themselves never wait)."""
    nav = Navigator(
        make_global_planner("astar"),
        DWAPlanner(),
        TURTLEBOT3_BURGER,
        NavigatorConfig(progress_timeout=timeout),
        background_replans=background,
    )
    nav.set_map(grid)
    nav.update_odometry([2.1, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    assert nav.set_goal(GOAL, 0.0).status == ("planning" if background else "accepted")
    for i in range(int(round(seconds / 0.1)) + (3 if background else 1)):  # and the cycles that take the plans
        now = i * 0.1
        y = 1.5 + (0.01 * i if moving else 0.0)
        if nav._replan is not None:
            nav._replan.answer.exception(10.0)
        nav.update_odometry([2.1, y, 0.0], [0.0, 0.0], now)
        nav.update_scan(NO_RETURNS, now)
        step = nav.step(now)
        assert not background or i > 0 or step.goal is not None and step.goal.status == "accepted"
    return nav


def _door_y(path: np.ndarray) -> float:
    """Where [m] a path crosses the wall (x = 2.5 m)."""
    return float(np.interp(2.525, path[:, 0], path[:, 1]))


@pytest.mark.parametrize("background", [False, True])
def test_a_held_robot_is_sent_through_the_other_door(background: bool):
    grid = _two_doors()
    before = _held(grid, 9.0, background=background)
    assert before.stalls == 0 and before.path is not None and abs(_door_y(before.path) - 1.5) < 0.1
    after = _held(grid, 10.0, background=background)
    assert after.stalls == 1 and after.path is not None
    assert _door_y(after.path) > 2.4  # the wide door
    assert after._layer is not None and after._layer.keepout.any()


def test_the_check_is_on_by_default_off_at_zero_and_a_moving_robot_never_stalls():
    assert NavigatorConfig().progress_timeout == 10.0  # Nav2's SimpleProgressChecker
    grid = _two_doors()
    off = _held(grid, 30.0, timeout=0.0)
    creeping = _held(grid, 30.0, moving=True)  # 0.1 m/s: the 0.5 m radius in 5 s, within each 10 s
    assert off.stalls == 0 and off.path is not None and abs(_door_y(off.path) - 1.5) < 0.1
    assert creeping.stalls == 0


@pytest.mark.parametrize("background", [False, True])
def test_marks_that_leave_no_path_are_dropped(background: bool):
    nav = _held(_two_doors(wide_door=False), 10.0, background=background)
    assert nav.stalls == 1 and nav.path is not None
    assert abs(_door_y(nav.path) - 1.5) < 0.1  # the only door, planned again without the marks
    assert nav._layer is not None and not nav._layer.keepout.any()


def test_a_new_goal_forgets_the_marks():
    nav = _held(_two_doors(), 10.0)
    assert nav._layer is not None and nav._layer.keepout.any()
    assert nav.set_goal(GOAL, 10.1).status == "unchanged" and nav._layer.keepout.any()  # the same goal, sent again
    nav.set_goal(np.add(GOAL, (0.0, 0.05)), 10.2)
    assert not nav._layer.keepout.any() and nav.path is not None and abs(_door_y(nav.path) - 1.5) < 0.1


def test_a_stalled_robot_brushing_a_wall_plans_from_the_nearest_free_cell():
    nav = _held(_two_doors(), 0.0)
    costmap = nav.seen_costmap()
    brushing = np.array([2.43, 1.2])  # 0.07 m from the wall's face: inside the 0.105 m inscribed band
    cell = tuple(costmap.world_to_cell(brushing)[0][0])
    assert costmap.data[cell] >= INSCRIBED
    start = nav._plan_start(costmap, brushing)
    assert costmap.data[tuple(costmap.world_to_cell(start)[0][0])] < INSCRIBED
    assert np.hypot(*(start - brushing)) <= TURTLEBOT3_BURGER.radius
    free = np.array([1.0, 1.0])
    assert nav._plan_start(costmap, free) is free


@pytest.mark.parametrize("field, value", [("progress_timeout", -1.0), ("progress_radius", 0.0)])
def test_bad_progress_settings_are_named(field: str, value: float):
    with pytest.raises(ConfigError, match=field):
        NavigatorConfig(**{field: value})


def test_the_ros_node_passes_its_progress_timeout_on():
    from navlearn.ros.config import NodeConfig
    from navlearn.ros.core import node_navigator

    assert node_navigator(NodeConfig(progress_timeout=0.0)).config.progress_timeout == 0.0
    assert node_navigator().config.progress_timeout == 10.0
    with pytest.raises(ConfigError, match="progress_timeout"):
        NodeConfig(progress_timeout=-1.0)


def test_with_background_replans_a_stall_is_planned_in_the_worker_while_the_cycle_drives_on():
    from tests.navigation.test_background_replans import GatedPlanner

    planner = GatedPlanner()
    config = NavigatorConfig(progress_timeout=1.0, replan_period=0.0)
    nav = Navigator(planner, DWAPlanner(), TURTLEBOT3_BURGER, config, background_replans=True)
    nav.set_map(_two_doors())

    def cycle(now: float):  # type: ignore[no-untyped-def]
        nav.update_odometry([2.1, 1.5, 0.0], [0.0, 0.0], now)
        nav.update_scan(NO_RETURNS, now)
        return nav.step(now)

    nav.update_odometry([2.1, 1.5, 0.0], [0.0, 0.0], 0.0)
    assert nav.set_goal(GOAL, 0.0).status == "planning"
    assert nav._replan is not None and nav._replan.answer.exception(10.0) is None
    assert cycle(0.0).goal.status == "accepted"
    for i in range(1, 10):
        assert cycle(i * 0.1).reason == "drive" and nav.stalls == 0
    planner.hold = True
    stalled = cycle(1.0)
    assert nav.stalls == 1 and stalled.reason == "drive" and stalled.new_plan is None  # it did not wait
    assert planner.asked.wait(10.0) and planner.threads[-1].startswith("navlearn-replan")
    assert nav.path is not None and abs(_door_y(nav.path) - 1.5) < 0.1  # kept meanwhile
    planner.go.set()
    assert nav._replan is not None and nav._replan.answer.exception(10.0) is None
    taken = cycle(1.1)
    assert taken.new_plan is not None and _door_y(taken.new_plan) > 2.4 and nav.path is taken.new_plan


def test_the_re_planners_costmap_is_a_whole_build_of_map_returns_and_marks_without_building_one():
    from navlearn.maps import OCCUPIED, Costmap

    nav = _held(_two_doors(), 10.0)  # a stall: its marks lie on the path through the near door
    layer = nav._layer
    assert layer is not None and layer.keepout.any() and nav.grid is not None
    grid = nav.grid

    def whole(marked: np.ndarray) -> np.ndarray:
        known = GridMap(np.where(marked, OCCUPIED, grid.data).astype(np.int8), grid.resolution, grid.origin)
        return Costmap.from_grid(known, TURTLEBOT3_BURGER.radius, 0.55, 3.0).data

    growing = layer._growing
    assert np.array_equal(nav.seen_costmap().data, whole(layer.seen | layer.keepout))
    layer.drop_keepout()
    assert np.array_equal(nav.seen_costmap().data, whole(layer.seen)) and layer._growing is growing  # not rebuilt
    again = Navigator(make_global_planner("astar"), DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER)
    again.set_map(again.prepare_map(grid))  # as the ROS node does, outside its lock
    assert again.costmap is not None and nav.costmap is not None
    assert np.array_equal(again.costmap.data, nav.costmap.data)


def test_a_plan_from_the_nearest_free_cell_is_taken_though_it_starts_away_from_the_robot():
    # the Jackal (0.25 m) wedged 0.03 m from the wall: the stall's re-plan starts ~5 cells away,
    # beyond the navigator's 2-cell check of a path's ends, which measures from where it was asked
    from navlearn.control.kinematics import JACKAL

    nav = Navigator(make_global_planner("astar"), DWAPlanner(JACKAL), JACKAL, NavigatorConfig())
    nav.set_map(_two_doors())
    wedged = np.array([2.47, 1.0])
    assert nav.update_odometry([*wedged, 0.0], [0.0, 0.0], 0.0) == ""
    assert nav.update_scan(Scan(np.full(8, np.inf), np.linspace(-np.pi, np.pi, 8, endpoint=False)), 0.0) == ""
    origin = nav._plan_start(nav.seen_costmap(), wedged)
    assert np.hypot(*(origin - wedged)) > 2 * RES
    nav.goal = np.array(GOAL)
    path = nav._plan(nav.goal, snap=True)
    assert isinstance(path, np.ndarray), path
    assert np.array_equal(path[0], wedged)  # spliced to start at the robot
