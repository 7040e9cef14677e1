"""What the navigation loop does with inputs a driver gets wrong: a clock that is not finite or
goes back, a map that rules out the goal, movers, goals and scans that are not numbers. Each is
refused with its reason, and the loop stops the robot rather than driving on stale data."""

import numpy as np
import pytest

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.errors import InputError, PluginError
from navlearn.maps import GridMap
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.planning import AStarPlanner

NO_RETURNS = Scan(np.full(8, np.inf), np.linspace(-np.pi, np.pi, 8, endpoint=False))


class CountingAStar(AStarPlanner):
    """A* that counts its queries."""

    queries = 0

    def plan(self, costmap, start_xy, goal_xy):  # type: ignore[no-untyped-def]
        self.queries += 1
        return super().plan(costmap, start_xy, goal_xy)


def _navigator(occupied: np.ndarray | None = None) -> Navigator:
    """A Burger at (1, 1.5) m on a 5 x 3 m map, its goal (4, 1.5) m planned at t = 0."""
    nav = Navigator(CountingAStar(), DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig())
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool) if occupied is None else occupied, 0.05))
    _sense(nav, 0.0)
    assert nav.set_goal((4.0, 1.5), 0.0).status == "accepted"
    return nav


def _sense(nav: Navigator, now: float) -> None:
    assert nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], now) == ""
    assert nav.update_scan(NO_RETURNS, now) == ""


def test_a_time_that_is_no_finite_number_is_refused():
    nav = _navigator()
    for now in (float("nan"), float("inf"), "0.1", None):
        assert "its time must be a finite number [s]" in nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], now)  # type: ignore[arg-type]
        assert "its time must be a finite number [s]" in nav.update_scan(NO_RETURNS, now)  # type: ignore[arg-type]
        with pytest.raises(InputError, match="a cycle's time must be a finite number"):
            nav.step(now)  # type: ignore[arg-type]
    assert nav.step(10.0).reason == "stale_odom"  # the last good odometry is from t = 0


def test_sensor_data_from_before_a_clock_went_back_is_stale():
    nav = _navigator()
    _sense(nav, 100.0)
    assert nav.step(100.0).reason == "drive"
    assert nav.step(0.1).reason == "stale_odom"  # the clock restarted; the last odometry is from t = 100 s
    _sense(nav, 0.2)
    assert nav.step(0.2).reason == "drive"


def test_a_clock_that_goes_back_re_plans_at_once_and_then_by_the_period():
    nav = _navigator()
    planner = nav.global_planner
    assert isinstance(planner, CountingAStar)
    _sense(nav, 100.0)
    nav.step(100.0)  # a re-plan at t = 100 s
    asked = planner.queries
    for now in (0.1, 0.5, 1.2):  # the clock restarted (a simulator's /clock, a bag played again)
        _sense(nav, now)
        nav.step(now)
    assert planner.queries == asked + 2  # at 0.1 (time went back) and at 1.2 (a period later)


def test_a_new_map_that_rules_out_the_goal_rejects_it_at_the_next_cycle():
    nav = _navigator()
    blocked = np.zeros((60, 100), bool)
    blocked[20:40, 70:90] = True  # over the goal
    nav.set_map(GridMap.from_occupancy(blocked, 0.05))
    _sense(nav, 0.1)
    step = nav.step(0.1)
    assert step.goal is not None and step.goal.status == "rejected" and step.reason == "idle"
    assert step.goal.reason.startswith("on the new map, goal (4.00, 1.50) lies in a wall")
    assert nav.goal is None and nav.step(0.2).goal is None  # reported once
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))
    assert nav.set_goal((4.0, 1.5), 0.25).status == "accepted"
    nav.set_map(GridMap.from_occupancy(blocked, 0.05))  # rules it out, to be said at the next cycle
    assert nav.set_goal((2.0, 1.0), 0.25).status == "accepted"  # but a new goal comes first
    assert nav.step(0.25).goal is None  # no word of the goal it replaced
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))
    assert nav.set_goal((4.0, 1.5), 0.3).status == "accepted"
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))  # still fine: kept, re-planned
    _sense(nav, 0.4)
    assert nav.step(0.4).new_plan is not None and nav.goal is not None


@pytest.mark.parametrize(
    ("movers", "needle"),
    [
        ([[1.0, 1.0, 0.0, 0.0, -0.3]], "a radius must be >= 0"),
        ([0.0, 0.0, 0.0], "need rows of 5 finite numbers"),
        ("abc", "need rows of 5 finite numbers"),
        ([[1.0, np.nan, 0.0, 0.0, 0.3]], "need rows of 5 finite numbers"),
    ],
)
def test_bad_movers_are_ignored_and_the_loop_goes_on(movers, needle):  # type: ignore[no-untyped-def]
    nav = _navigator()
    assert needle in nav.update_movers(movers)
    _sense(nav, 0.1)
    assert nav.step(0.1).reason == "drive" and nav.movers.shape == (0, 5)


def test_goals_scans_and_maps_that_are_not_numbers_are_refused():
    nav = _navigator()
    for goal in ("ab", {"x": 1}, (1.0, 2.0, 3.0), None):
        decision = nav.set_goal(goal, 0.1)  # type: ignore[arg-type]
        assert decision.status == "rejected" and decision.reason.startswith("goal must be two finite numbers")
    assert nav.update_scan(np.zeros(8), 0.1) == "scan ignored: expected a Scan, got ndarray"  # type: ignore[arg-type]
    with pytest.raises(InputError, match="set_map needs a GridMap, got ndarray"):
        nav.set_map(np.zeros((10, 10)))  # type: ignore[arg-type]


class Misleading(AStarPlanner):
    """A* whose paths are made wrong by `spoil`."""

    def __init__(self, spoil) -> None:  # type: ignore[no-untyped-def]
        super().__init__()
        self.spoil = spoil

    def plan(self, costmap, start_xy, goal_xy):  # type: ignore[no-untyped-def]
        from dataclasses import replace

        result = super().plan(costmap, start_xy, goal_xy)
        return replace(result, path=self.spoil(result.path))


@pytest.mark.parametrize(
    ("spoil", "needle"),
    [
        (lambda p: p[:0], "not a finite (N, 2) array"),
        (lambda p: np.full(p.shape, "x"), "not a finite (N, 2) array"),
        (lambda p: np.where(np.arange(len(p))[:, None] == 3, np.nan, p), "not a finite"),
        (lambda p: p.T, "not a finite"),
        (lambda p: p + (0.0, 1.0), "m from the start (at most 0.10 m)"),
        (lambda p: np.vstack([p[:-1], [[4.0, 2.9]]]), "m from the goal (at most 0.10 m)"),
        (lambda p: np.vstack([p[:2], [[1e6, 1e6]], p[2:]]), "leaves the map"),
    ],
)
def test_a_global_path_that_does_not_run_from_start_to_goal_on_the_map_is_refused(spoil, needle):  # type: ignore[no-untyped-def]
    nav = Navigator(Misleading(spoil), DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig())
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))
    _sense(nav, 0.0)
    decision = nav.set_goal((4.0, 1.5), 0.0)
    assert decision.status == "rejected" and needle in decision.reason, decision.reason
    assert "the global planner's path" in decision.reason


def test_a_local_planner_s_goal_check_must_say_true_or_false():
    class Unsure(DWAPlanner):
        def goal_reached(self, state):  # type: ignore[no-untyped-def]
            return "no"  # reads as arrived

    nav = Navigator(AStarPlanner(), Unsure(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig())
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))
    _sense(nav, 0.0)
    assert nav.set_goal((4.0, 1.5), 0.0).status == "accepted"
    with pytest.raises(PluginError, match="Unsure.goal_reached returned 'no', not True or False"):
        nav.step(0.0)


def test_a_goal_in_the_robot_s_own_cell_is_accepted():
    # A* answers with the one cell; the navigator joins it into [start, goal]
    nav = Navigator(AStarPlanner(), DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig())
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))
    _sense(nav, 0.0)
    decision = nav.set_goal((1.02, 1.52), 0.0)
    assert decision.status == "accepted" and decision.path is not None and len(decision.path) == 2


def test_only_plans_the_fallback_answered_count_as_its_plans():
    """A* failing behind the neural planner counted as 'a plan by the fallback': the demo's six
    fallback plans were all A*'s NO_PATH (a report audit's finding)."""
    from dataclasses import replace

    from navlearn.planning.base import PlanResult, PlanStatus

    class FallbackAStar(AStarPlanner):
        """A* whose answers read as a fallback's; it fails when `failing`."""

        failing = False

        def plan(self, costmap, start_xy, goal_xy):  # type: ignore[no-untyped-def]
            if self.failing:
                return PlanResult(PlanStatus.NO_PATH, message="boxed in", fallback=True)
            return replace(super().plan(costmap, start_xy, goal_xy), fallback=True)

    planner = FallbackAStar()
    nav = Navigator(planner, DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig())
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))
    _sense(nav, 0.0)
    assert nav.set_goal((4.0, 1.5), 0.0).status == "accepted" and nav.fallback_plans == 1
    planner.failing = True
    assert nav.set_goal((3.0, 1.5), 0.0).status == "rejected" and nav.fallback_plans == 1
