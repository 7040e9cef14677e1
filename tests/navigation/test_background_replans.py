"""Plans in a worker thread (`Navigator(background_replans=True)`, the ROS node's loop): a new
goal's first plan and its re-plans. The cycle never waits for them ("planning" with a zero
command until a goal's first plan is ready), takes their path when it is ready, and drops one
whose goal or map was replaced. The planner here answers only when the test lets it (an Event),
so nothing depends on the host's speed."""

import copy
import threading
import time

import numpy as np
import pytest

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.errors import InputError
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


OPEN = GridMap.from_occupancy(np.zeros((60, 100), bool), 0.05)


def _navigator(background: bool, planner: GatedPlanner | None = None) -> tuple[Navigator, GatedPlanner]:
    """A navigator on a 5 x 3 m open map at (1, 1.5) m whose goal (4, 1.5) m has been planned."""
    planner = planner or GatedPlanner()
    nav = Navigator(planner, DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig(), background)
    nav.set_map(OPEN)
    nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    decision = nav.set_goal((4.0, 1.5), 0.0)
    if background:
        assert decision.status == "planning"
        _wait_for_plan(nav)
        decision = _cycle(nav, 0.0).goal
    assert decision is not None and decision.status == "accepted" and nav.path is decision.path
    return nav, planner


class SlowPlanner(AStarPlanner):
    """A* that takes 0.3 s a query and says when it is done (picklable: no events)."""

    def plan(self, costmap, start_xy, goal_xy) -> PlanResult:  # type: ignore[no-untyped-def]
        self.done = False
        time.sleep(0.3)
        result = super().plan(costmap, start_xy, goal_xy)
        self.done = True
        return result


def test_a_navigator_copied_after_a_goal_dropped_mid_plan_waits_for_that_query():
    """A query of a dropped goal may still run in the worker (A* ignores a cancel until its next
    1024 expansions): a copy then took the planner's buffers mid-query."""
    planner = SlowPlanner()
    nav = Navigator(planner, DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig(), True)
    nav.set_map(OPEN)
    nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    assert nav.set_goal((4.0, 1.5), 0.0).status == "planning"
    time.sleep(0.05)  # the worker has begun
    nav.drop_goal()
    twin = copy.deepcopy(nav)
    assert planner.done and twin.global_planner.done


def _wait_for_plan(nav: Navigator) -> None:
    """Until the worker thread's plan has finished (its exception, if any, is the cycle's)."""
    assert nav._replan is not None
    nav._replan.answer.exception(WAIT)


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
    _wait_for_plan(nav)
    taken = _cycle(nav, 2.2, x=1.5).new_plan
    assert taken is not None and taken[0].tolist() == [1.5, 1.5] and nav.path is taken and nav.path is not first
    assert nav.replans == 1 and len(nav.plan_seconds) == 2


def test_a_path_taken_after_the_robot_moved_starts_where_it_is_and_does_not_lead_back():
    nav, planner = _navigator(background=True)
    _replan_running(nav, planner, 1.0)  # asked with the robot at x = 1.5 m
    _cycle(nav, 1.5, x=1.6)
    planner.go.set()
    _wait_for_plan(nav)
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


def test_a_new_goal_is_planned_in_the_worker_while_the_cycle_says_planning():
    nav, planner = _navigator(background=True)
    planner.hold = True
    assert nav.set_goal((3.0, 2.0), 1.0).status == "planning"
    assert planner.asked.wait(WAIT) and planner.threads[-1].startswith("navlearn-replan")
    for now in (1.1, 1.2, 3.0):  # no re-plan starts meanwhile either
        step = _cycle(nav, now, x=1.5)
        assert (step.reason, step.command.tolist(), step.goal, step.new_plan) == ("planning", [0.0, 0.0], None, None)
    with pytest.raises(InputError, match="cannot be copied while its worker thread plans"):
        copy.deepcopy(nav)
    planner.go.set()
    _wait_for_plan(nav)
    step = _cycle(nav, 3.1, x=1.6)
    assert step.goal is not None and step.goal.status == "accepted" and step.reason == "drive"
    assert step.new_plan is step.goal.path is nav.path and nav.path[0].tolist() == [1.6, 1.5]  # re-joined
    assert nav.path[-1].tolist() == [3.0, 2.0] and nav.replans == 0 and planner.threads.count("MainThread") == 0


def test_a_goal_without_a_path_is_rejected_by_a_later_cycle():
    walled = np.zeros((60, 100), bool)
    walled[20:41, 60], walled[20:41, 80], walled[20, 60:81], walled[40, 60:81] = True, True, True, True
    nav, _ = _navigator(background=True)
    nav.set_map(GridMap.from_occupancy(walled, 0.05))
    assert nav.set_goal((3.5, 1.5), 1.0).status == "planning"  # free, but walled in
    _wait_for_plan(nav)
    step = _cycle(nav, 1.1)
    assert step.goal is not None and step.goal.status == "rejected"
    assert step.goal.reason.startswith("no path to goal (3.50, 1.50)")
    assert step.reason == "idle" and nav.goal is None


def _new_map_while_planning(occupied: np.ndarray):  # type: ignore[no-untyped-def]
    """The navigator and its first cycle after a new map came while the goal (3, 2) m was planned."""
    nav, planner = _navigator(background=True)
    planner.hold = True
    assert nav.set_goal((3.0, 2.0), 1.0).status == "planning"
    assert planner.asked.wait(WAIT)
    nav.set_map(GridMap.from_occupancy(occupied, 0.05))
    planner.hold = False
    planner.go.set()
    return nav, _cycle(nav, 1.1, x=1.5)  # the goal checked again on the new map


def test_a_new_map_that_rules_out_a_goal_being_planned_rejects_it():
    blocked = np.zeros((60, 100), bool)
    blocked[30:50, 50:70] = True  # the goal's cell is now occupied
    _, step = _new_map_while_planning(blocked)
    assert step.goal is not None and step.goal.status == "rejected" and "lies in a wall" in step.goal.reason


def test_a_goal_still_fine_on_a_new_map_is_planned_again_on_it():
    walled = np.zeros((60, 100), bool)
    walled[:50, 50] = True  # a wall between robot and goal, open at its top
    nav, step = _new_map_while_planning(walled)
    assert step.goal is not None and step.goal.status == "planning"
    assert step.goal.reason == "goal (3.00, 2.00) planning again on the new map"  # not the first word again
    _wait_for_plan(nav)
    step = _cycle(nav, 1.2, x=1.5)
    assert step.goal is not None and step.goal.status == "accepted"
    assert (step.goal.path[:, 1] > 2.5).any()  # around the wall's open end


def test_a_goal_whose_first_plan_fails_is_rejected_naming_the_error():
    nav, _ = _navigator(background=True)
    broken = CountingPlanner()
    broken.fail, nav.global_planner = True, broken
    assert nav.set_goal((3.0, 2.0), 1.0).status == "planning"
    _wait_for_plan(nav)
    step = _cycle(nav, 1.1)
    assert step.goal is not None and step.goal.status == "rejected" and step.reason == "idle"
    assert step.goal.reason == "the global planner failed: RuntimeError: planner broke"


def test_a_re_plan_for_a_replaced_goal_is_dropped():
    nav, planner = _navigator(background=True)
    _replan_running(nav, planner, 1.0)
    planner.hold = False
    assert nav.set_goal((3.0, 2.0), 1.05).status == "planning"  # the cycle does not wait for the worker
    assert _cycle(nav, 1.1, x=1.5).reason == "planning"  # the old goal's query still holds the worker
    planner.go.set()
    _wait_for_plan(nav)
    step = _cycle(nav, 1.2, x=1.5)
    assert step.goal is not None and step.goal.status == "accepted" and step.goal.path[-1].tolist() == [3.0, 2.0]
    new = nav.path
    for i in range(1, 5):
        assert _cycle(nav, 1.2 + 0.1 * i, x=1.5).new_plan is None  # the old goal's path never comes
    assert nav.path is new and nav.replans == 0


def test_dropping_a_goal_while_it_is_planned_stops_it():
    nav, planner = _navigator(background=True)
    planner.hold = True
    nav.set_goal((3.0, 2.0), 1.0)
    assert planner.asked.wait(WAIT)
    nav.drop_goal()
    planner.go.set()
    assert [_cycle(nav, 1.1 + 0.1 * i).reason for i in range(3)] == ["idle"] * 3 and nav.path is None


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
    nav, _ = _navigator(True, planner)  # type: ignore[arg-type]
    planner.started.clear()
    _cycle(nav, 1.0)  # the re-plan starts in the worker
    job = nav._replan
    assert job is not None and planner.started.wait(WAIT)  # running, so the new map cannot cancel it
    nav.set_map(OPEN)  # dropped; the plan after a new map starts at the next cycle, behind it
    assert _cycle(nav, 1.01).new_plan is None and nav._replan is not job
    _wait_for_plan(nav)
    assert _cycle(nav, 1.02).new_plan is not None and job.answer.done() and nav._replan is None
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


class CancellablePlanner(GatedPlanner):
    """A gated planner whose query its token releases (as the neural planner's stops its pass);
    with `late`, a query begins only once the test sets `begin` (the worker has taken the job)."""

    def __init__(self, late: bool = False) -> None:
        super().__init__()
        self.cancels, self.late, self.taken, self.begin = 0, late, threading.Event(), threading.Event()
        self.cancelled_at_start: dict[int, bool] = {}  # by id of the query's token

    def cancel(self) -> None:
        raise AssertionError("the navigation loop cancels a job by its token")

    def _stopped(self) -> None:
        self.cancels += 1
        self.go.set()

    def plan(self, costmap, start_xy, goal_xy, token=None) -> PlanResult:  # type: ignore[no-untyped-def, override]
        assert token is not None
        if self.late:
            self.taken.set()
            assert self.begin.wait(WAIT)
        self.cancelled_at_start[id(token)] = token.cancelled
        with token.while_running(self._stopped):
            return super().plan(costmap, start_xy, goal_xy)


def test_a_running_query_of_a_cancellable_planner_is_stopped_when_its_goal_is_replaced():
    planner = CancellablePlanner()
    nav, _ = _navigator(True, planner)
    _replan_running(nav, planner, 1.0)
    planner.hold = False
    assert nav.set_goal((3.0, 2.0), 1.05).status == "planning" and planner.cancels == 1
    _wait_for_plan(nav)  # the stopped query let the worker go on to the new goal's plan
    step = _cycle(nav, 1.1, x=1.5)
    assert step.goal is not None and step.goal.status == "accepted" and step.goal.path[-1].tolist() == [3.0, 2.0]
    assert nav.set_goal((3.5, 2.0), 1.2).status == "planning" and planner.cancels == 1  # none ran: none stopped
    _wait_for_plan(nav)


def test_a_job_dropped_after_the_worker_took_it_and_before_its_query_began_is_stopped_there():
    planner = CancellablePlanner()
    nav, _ = _navigator(True, planner)
    planner.late, planner.hold = True, True  # re-plans now wait for `begin`, then for `go`
    _cycle(nav, 1.0, x=1.5)  # a re-plan is due: the worker takes it
    assert planner.taken.wait(WAIT)
    job = nav._replan
    assert job is not None and job.answer.running()
    nav.set_goal((3.0, 2.0), 1.05)  # dropped before its query began: a planner-wide cancel would be lost
    planner.late = False
    planner.begin.set()  # the query begins after the cancel, and is stopped as it begins
    assert job.answer.result(WAIT)[0].ok and planner.cancelled_at_start[id(job.token)] and planner.cancels == 1
    assert nav._replan is not None and nav._replan is not job
    planner.go.set()  # the new goal's plan runs as usual
    _wait_for_plan(nav)
    assert planner.cancelled_at_start[id(nav._replan.token)] is False and planner.cancels == 1


def _walled(x: float) -> GridMap:
    """OPEN with a wall across its whole height at `x` [m]: no route from one side to the other."""
    occupied = np.zeros((60, 100), bool)
    occupied[:, int(x / 0.05)] = True
    return GridMap.from_occupancy(occupied, 0.05)


def _until_decided(nav: Navigator, start: float):  # type: ignore[no-untyped-def]
    """Cycles from `start` [s] until one carries a goal decision (the re-plan taken)."""
    for i in range(50):
        if nav._replan is not None:
            nav._replan.answer.exception(WAIT)
        step = _cycle(nav, start + 0.1 * i, x=1.5)
        if step.goal is not None:
            return step
    raise AssertionError("no goal decision in 50 cycles")


@pytest.mark.parametrize("background", [True, False])
def test_a_new_map_that_closes_every_route_rejects_the_goal(background: bool):
    nav, _ = _navigator(background)
    nav.set_map(_walled(2.5))  # the goal (4, 1.5) m itself stays free
    step = _until_decided(nav, 1.0)
    assert step.goal.status == "rejected" and step.goal.reason.startswith("on the new map, no path to goal")
    assert step.reason == "idle" and np.array_equal(step.command, [0.0, 0.0]) and nav.goal is None


@pytest.mark.parametrize("background", [True, False])
def test_returns_that_close_the_way_on_a_new_map_keep_the_goal(background: bool):
    nav, _ = _navigator(background)
    nav.set_map(OPEN)  # a new map with every route open, but a scan whose returns wall the robot in
    angles = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    nav.update_scan(Scan(np.full(720, 0.4), angles), 1.0)
    nav.update_odometry([1.5, 1.5, 0.0], [0.0, 0.0], 1.0)
    step = nav.step(1.0)
    for i in range(1, 10):  # the re-plan on the marked map finds no path: the goal stays
        if nav._replan is not None:
            nav._replan.answer.exception(WAIT)
        nav.update_scan(Scan(np.full(720, 0.4), angles), 1.0 + 0.1 * i)
        nav.update_odometry([1.5, 1.5, 0.0], [0.0, 0.0], 1.0 + 0.1 * i)
        step = nav.step(1.0 + 0.1 * i)
        assert step.goal is None or step.goal.status != "rejected"
    assert nav.goal is not None


@pytest.mark.parametrize("background", [True, False])
def test_a_robot_standing_by_a_wall_keeps_its_goal_when_the_same_map_comes_again(background: bool):
    """The review's case: a Jackal 0.20 m from a wall's cells (its first re-plan after the map,
    from there, answers START_OCCUPIED): the map joins start and goal, so the goal stays."""
    from navlearn.control.kinematics import JACKAL

    occupied = np.zeros((60, 100), bool)
    occupied[10, :] = True
    grid = GridMap.from_occupancy(occupied, 0.05)
    nav = Navigator(AStarPlanner(), DWAPlanner(JACKAL), JACKAL, NavigatorConfig(), background)
    nav.set_map(grid)
    nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    decision = nav.set_goal((4.0, 1.5), 0.0)
    if background:
        _wait_for_plan(nav)
        decision = nav.step(0.0).goal
    assert decision is not None and decision.status == "accepted"
    nav.set_map(grid)
    for i in range(30):
        if nav._replan is not None:
            nav._replan.answer.exception(WAIT)
        nav.update_odometry([1.5, 0.725, 0.0], [0.0, 0.0], 1.0 + 0.1 * i)
        nav.update_scan(NO_RETURNS, 1.0 + 0.1 * i)
        step = nav.step(1.0 + 0.1 * i)
        assert step.goal is None or step.goal.status != "rejected", step.goal
    assert nav.goal is not None


class OldCancellable(GatedPlanner):
    """A planner written before `CancelToken`: `cancel()` and a `plan` without a token."""

    def __init__(self) -> None:
        super().__init__()
        self.cancels = 0

    def cancel(self) -> None:
        self.cancels += 1
        self.go.set()


def test_a_planner_without_tokens_still_plans_and_is_cancelled_by_its_cancel():
    planner = OldCancellable()
    nav, _ = _navigator(True, planner)  # its plans ran (a token would have been a TypeError)
    _replan_running(nav, planner, 1.0)
    planner.hold = False
    assert nav.set_goal((3.0, 2.0), 1.05).status == "planning" and planner.cancels == 1
    _wait_for_plan(nav)
    assert _cycle(nav, 1.1, x=1.5).goal.status == "accepted"  # type: ignore[union-attr]


def test_a_goal_sent_again_while_it_waits_for_the_map_is_unchanged_and_planned_once_it_comes():
    nav = Navigator(AStarPlanner(), DWAPlanner(TURTLEBOT3_BURGER), TURTLEBOT3_BURGER, NavigatorConfig(), False)
    assert nav.set_goal((4.0, 1.5), 0.0).status == "waiting"
    assert nav.set_goal((4.0, 1.5), 0.1).status == "unchanged"  # not "waits for the map" at 10 Hz
    nav.set_map(OPEN)
    nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], 0.2)
    nav.update_scan(NO_RETURNS, 0.2)
    step = nav.step(0.2)
    assert step.goal is not None and step.goal.status == "accepted" and nav.goal is not None


def test_a_prepared_map_may_be_set_again_but_only_where_it_was_prepared():
    from navlearn.control.kinematics import JACKAL

    nav, _ = _navigator(False)
    prepared = nav.prepare_map(OPEN)
    nav.set_map(prepared)
    angles = np.linspace(-np.pi, np.pi, 8, endpoint=False)
    nav.update_scan(Scan(np.full(8, 0.5), angles), 0.0)  # returns marked in the re-planner's costmap
    nav.update_odometry([1.0, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.set_goal((4.0, 1.5), 0.0)
    nav.step(0.0)
    assert not np.array_equal(nav.seen_costmap().data, prepared.costmap.data)
    nav.set_map(prepared)  # again: its re-planner's costmap is as prepared, without those marks
    assert np.array_equal(nav.seen_costmap().data, prepared.costmap.data)
    jackal = Navigator(AStarPlanner(), DWAPlanner(JACKAL), JACKAL, NavigatorConfig(), False)
    with pytest.raises(InputError, match="the map was prepared for"):
        jackal.set_map(prepared)  # another radius: other costmaps
