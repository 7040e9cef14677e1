"""Periodic re-plans in a worker thread (`Navigator(background_replans=True)`, the ROS node's
loop): the cycle never waits for them, takes their path when it is ready, and drops one whose
goal or map was replaced. The planner here answers only when the test lets it (an Event), so
nothing depends on the host's speed."""

import threading

import numpy as np

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.maps import GridMap
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.navigation.navigator import rejoined
from navlearn.planning import AStarPlanner, PlanResult

NO_RETURNS = Scan(np.full(8, np.inf), np.linspace(-np.pi, np.pi, 8, endpoint=False))
WAIT = 10.0  # [s] a bound on each wait, never reached unless the code under test hangs


class GatedPlanner:
    """A* that, once `hold` is set, answers each query only after the test sets `go`."""

    def __init__(self) -> None:
        self.astar, self.hold, self.go, self.asked = AStarPlanner(), False, threading.Event(), threading.Event()
        self.threads: list[str] = []

    def plan(self, costmap, start_xy, goal_xy) -> PlanResult:  # type: ignore[no-untyped-def]
        self.threads.append(threading.current_thread().name)
        if self.hold:
            self.asked.set()
            assert self.go.wait(WAIT)
            self.go.clear()
        return self.astar.plan(costmap, start_xy, goal_xy)


def _navigator(background: bool) -> tuple[Navigator, GatedPlanner]:
    planner = GatedPlanner()
    nav = Navigator(planner, DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig(), background)
    nav.set_map(GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05))
    nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    assert nav.set_goal((4.0, 1.5), 0.0).status == "accepted"  # the first plan, in the cycle
    return nav, planner


def _cycle(nav: Navigator, now: float, x: float = 1.0):  # type: ignore[no-untyped-def]
    nav.update_odometry([x, 1.5, 0.0], [0.0, 0.0], now)
    nav.update_scan(NO_RETURNS, now)
    return nav.step(now)


def _replan_running(nav: Navigator, planner: GatedPlanner, now: float) -> None:
    """A cycle at `now` whose due re-plan is started in the worker and held there."""
    planner.hold = True
    step = _cycle(nav, now, x=1.5)
    assert step.reason == "drive" and step.new_plan is None  # the command did not wait for the plan
    assert planner.asked.wait(WAIT) and planner.threads[-1].startswith("navlearn-replan")
    planner.asked.clear()


def test_the_cycle_goes_on_while_the_re_plan_runs_and_takes_its_path_when_ready():
    nav, planner = _navigator(background=True)
    first = nav.path
    assert [_cycle(nav, 0.1 * i).new_plan for i in range(1, 10)] == [None] * 9
    _replan_running(nav, planner, 1.0)
    for now in (1.1, 1.2, 2.0, 2.1):  # still running at the next period: no second query
        assert _cycle(nav, now, x=1.5).new_plan is None
    planner.go.set()
    nav._replan.answer.result(WAIT)  # type: ignore[union-attr]
    taken = _cycle(nav, 2.2, x=1.5).new_plan
    assert taken is not None and taken[0].tolist() == [1.5, 1.5] and nav.path is taken and nav.path is not first
    assert nav.replans == 1 and len(nav.plan_seconds) == 2


def test_a_path_taken_after_the_robot_moved_starts_where_it_is_and_does_not_lead_back():
    nav, planner = _navigator(background=True)
    _replan_running(nav, planner, 1.0)  # asked with the robot at x = 1.5 m
    _cycle(nav, 1.5, x=1.6)
    planner.go.set()
    nav._replan.answer.result(WAIT)  # type: ignore[union-attr]
    taken = _cycle(nav, 2.0, x=1.7).new_plan  # 0.2 m on, within the Burger's 0.22 m/s
    assert taken is not None and taken[0].tolist() == [1.7, 1.5] and taken[-1].tolist() == [4.0, 1.5]
    assert (taken[1:, 0] >= 1.7).all() and np.allclose(taken[:, 1], 1.5, atol=0.05)  # cell centres
    assert nav.local.path is taken  # type: ignore[attr-defined]


def test_rejoined_joins_the_nearest_segment_the_robot_can_have_reached():
    u_turn = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.4], [0.0, 0.4]])  # out and back, 0.4 m apart
    here = np.array([0.5, 0.3])  # nearer the way back, which begins 2.4 m along
    assert rejoined(u_turn, here, 1.0).tolist() == [[0.5, 0.3], [0.5, 0.0], [2.0, 0.0], [2.0, 0.4], [0.0, 0.4]]
    assert rejoined(u_turn, here, 3.0).tolist() == [[0.5, 0.3], [0.5, 0.4], [0.0, 0.4]]  # unbounded: through the wall
    assert rejoined(u_turn, np.array([2.1, 0.2]), 3.0).tolist() == [[2.1, 0.2], [2.0, 0.2], [2.0, 0.4], [0.0, 0.4]]
    assert rejoined(u_turn[:2], np.array([-0.5, 0.0]), 0.0).tolist() == [[-0.5, 0.0], [0.0, 0.0], [2.0, 0.0]]  # behind
    assert rejoined(u_turn, np.array([1.0, 0.0]), 1.0).tolist() == [[1.0, 0.0], [2.0, 0.0], [2.0, 0.4], [0.0, 0.4]]
    assert rejoined(u_turn, np.array([2.0, 0.0]), 2.5).tolist() == [[2.0, 0.0], [2.0, 0.4], [0.0, 0.4]]  # a vertex


def test_a_re_plan_for_a_replaced_goal_is_dropped():
    nav, planner = _navigator(background=True)
    _replan_running(nav, planner, 1.0)
    planner.hold = False
    threading.Timer(0.2, planner.go.set).start()  # the new goal's plan waits for the worker's query
    assert nav.set_goal((3.0, 2.0), 1.05).status == "accepted"
    new = nav.path
    assert new is not None and new[-1].tolist() == [3.0, 2.0]
    for i in range(1, 5):
        assert _cycle(nav, 1.05 + 0.1 * i, x=1.5).new_plan is None  # the old goal's path never comes
    assert nav.path is new and nav.replans == 0


def test_without_background_re_plans_the_cycle_plans_itself():
    nav, planner = _navigator(background=False)
    for i in range(1, 11):
        step = _cycle(nav, 0.1 * i)
    assert step.new_plan is not None and set(planner.threads) == {threading.current_thread().name}


class CountingPlanner:
    """A* that records how many of its queries overlap (a planner reuses its buffers) and can fail."""

    def __init__(self) -> None:
        self.astar, self.running, self.most, self.fail = AStarPlanner(), 0, 0, False
        self.count, self.started = threading.Lock(), threading.Event()

    def plan(self, costmap, start_xy, goal_xy) -> PlanResult:  # type: ignore[no-untyped-def]
        with self.count:
            self.running += 1
            self.most = max(self.most, self.running)
        self.started.set()
        try:
            threading.Event().wait(0.05)  # long enough for a second query to start if nothing stopped it
            if self.fail:
                raise RuntimeError("planner broke")
            return self.astar.plan(costmap, start_xy, goal_xy)
        finally:
            with self.count:
                self.running -= 1


def test_one_planner_query_at_a_time_and_a_new_map_drops_the_running_re_plan():
    planner = CountingPlanner()
    nav = Navigator(planner, DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig(), True)
    grid = GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05)
    nav.set_map(grid)
    nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    assert nav.set_goal((4.0, 1.5), 0.0).status == "accepted"
    planner.started.clear()
    _cycle(nav, 1.0)  # the re-plan starts in the worker
    job = nav._replan
    assert job is not None and planner.started.wait(WAIT)  # running, so the new map cannot cancel it
    nav.set_map(grid)  # dropped; the next cycle's plan (in the cycle, after a new map) waits for it
    assert _cycle(nav, 1.01).new_plan is not None and job.answer.done() and nav._replan is None
    assert planner.most == 1 and nav.replans == 1


def test_a_failing_re_plan_raises_in_the_cycle_that_takes_it():
    nav, _ = _navigator(background=True)
    broken = CountingPlanner()
    broken.fail, nav.global_planner = True, broken
    _cycle(nav, 1.0)
    nav._replan.answer.exception(WAIT)  # type: ignore[union-attr]
    try:
        _cycle(nav, 1.1)
    except RuntimeError as exc:
        assert str(exc) == "planner broke"
    else:
        raise AssertionError("the worker's exception was lost")
    assert nav._replan is None and _cycle(nav, 1.2).reason == "drive"  # then the loop goes on
