"""BARN's protocol (its `run.py`): a run ends as a success at the first state within 1 m of the
goal, so its time and path stop there, or as a timeout 100 s after the robot first moved 0.1 m,
where the score's clock starts too; the reference path is measured through the cell coordinates
run.py gives it; SPL's shortest path ends at the 1 m circle."""

from pathlib import Path

import numpy as np
import pytest

from navlearn.control.base import Command, RobotState, Scan
from navlearn.evaluation.metrics import BARN_REFERENCE_SPEED, barn_score, episode_summary
from navlearn.evaluation.suites import BARN_WAIT_LIMIT_S, BarnEnding, BarnSuite, Suite, barn_reference_length
from navlearn.sim.episode import EpisodeRecord, run_episode
from navlearn.sim.scenarios import BARN_GOAL, BARN_START, BARN_TIME_LIMIT

BARN = Path(__file__).parents[1] / "data" / "external" / "barn"
GRID = BARN / "grid_files" / "grid_3.npy"


def _record(xs: np.ndarray, outcome: str = "timeout") -> EpisodeRecord:
    """An episode driving through x = xs (y = 0) at one state per 0.1 s, the goal at (10, 0)."""
    n = len(xs) - 1
    poses = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    return EpisodeRecord(
        "barn:test",
        "dwa",
        0,
        outcome=outcome,
        goal=np.array([10.0, 0.0]),
        times=np.arange(n) * 0.1,
        poses=poses[:-1],
        velocities=np.ones((n, 2)),
        commands=np.ones((n, 2)),
        clearance=np.ones(n),
        chosen=np.zeros(n, np.int64),
        modes=["dwa"] * n,
        final_pose=poses[-1],
        final_velocity=np.ones(2),
    )


def _ending(xs: np.ndarray) -> tuple[str | None, int]:
    """(BARN's outcome, the state it comes at) of states at x = xs (y = 0, one per 0.1 s), asked
    after each move as the episode asks; (None, last state) if none comes."""
    rule = BarnEnding((0.0, 0.0), (10.0, 0.0), 0.1)
    for k in range(1, len(xs)):
        if (outcome := rule(np.array([xs[k], 0.0, 0.0]), k)) is not None:
            return outcome, k
    return None, len(xs) - 1


def test_a_run_ends_at_its_first_state_within_1_m_of_the_goal():
    # reaches x = 9.0 (1 m from the goal) at state 45, then would drive on: BARN stops at 45
    xs = np.concatenate([np.linspace(0.0, 9.0, 46), np.linspace(9.2, 12.0, 15)])
    assert _ending(xs) == ("success", 45)
    assert _ending(np.linspace(0.0, 8.5, 30)) == (None, 29)  # not there yet


def test_the_100_s_count_from_the_robot_s_first_tenth_of_a_metre():
    # stands 3 s, then moves (0.1 m at state 30): BARN's clock reads 100 s at state 30 + 1000
    crawl = np.concatenate([np.zeros(30), np.linspace(0.1, 9.0, 1050)])  # within 1 m at state 1079
    assert _ending(crawl) == ("timeout", 1030)
    exactly = np.concatenate([np.zeros(30), np.linspace(0.1, 9.0, 1001)])  # within 1 m at 100.0 s
    assert _ending(exactly) == ("timeout", 1030)  # run.py: "timeout" once the clock reads 100 s
    just_before = np.concatenate([np.zeros(30), np.linspace(0.1, 9.0, 1000)])
    assert _ending(just_before) == ("success", 1029)
    assert _ending(np.zeros(150)) == ("timeout", round(BARN_WAIT_LIMIT_S / 0.1))  # never moved: 10 s
    late = np.concatenate([np.zeros(100), np.linspace(0.1, 9.0, 200)])  # moves at 10.0 s: on time
    assert _ending(late) == ("success", 299)


class _StandStill:
    """A local planner that never moves the robot."""

    def set_plan(self, path: np.ndarray, goal_xy: np.ndarray) -> None:
        pass

    def compute(self, state: RobotState, scan: Scan) -> Command:
        return Command(0.0, 0.0)

    def goal_reached(self, state: RobotState) -> bool:
        return False


def test_a_barn_episode_stops_where_barn_does_so_its_counts_stop_there_too():
    suite = BarnSuite()
    scenario = suite.scenario(f"barn:{GRID}")
    assert scenario.time_limit == BARN_TIME_LIMIT + BARN_WAIT_LIMIT_S + 1.0  # long enough for the rule
    still = run_episode(scenario, _StandStill(), end_rule=suite.end_rule(f"barn:{GRID}", scenario))
    assert still.outcome == "timeout" and len(still.commands) == round(BARN_WAIT_LIMIT_S / 0.1)
    assert still.stalls == 0  # the progress check's 10 s had not passed: nothing counted beyond the end
    driven = run_episode(scenario, "dwa", end_rule=suite.end_rule(f"barn:{GRID}", scenario))
    assert driven.outcome == "success"
    assert np.hypot(*(driven.final_pose[:2] - scenario.goal)) <= 1.0  # stopped at 1 m, not at the goal
    assert np.hypot(*(driven.poses[-1, :2] - scenario.goal)) > 1.0  # the state before was outside


def test_barn_spl_measures_the_shortest_path_to_the_1_m_success_circle():
    suite = BarnSuite()
    scenario = suite.scenario(f"barn:{GRID}")
    to_goal = Suite().shortest_length(scenario)
    assert to_goal >= 10.0  # start (-2, 3) to goal (-2, 13), around the cylinders
    assert suite.shortest_length(scenario) == pytest.approx(to_goal - 1.0)


def test_the_score_clock_starts_once_the_robot_moved_a_tenth_of_a_metre():
    # stands still for 2 s (20 states), then 0.1 m per state to x = 9
    xs = np.concatenate([np.zeros(20), np.linspace(0.1, 9.0, 90)])
    suite = BarnSuite()
    ended = _record(xs, "success")  # as BARN ended it, at x = 9
    scores = suite.score(f"barn:{GRID}", ended, episode_summary(ended))
    assert scores["barn_success"] is True
    moving = 0.1 * (len(ended.commands) - 20)  # the clock started at state 20, 0.1 m from the start
    assert scores["score"] == pytest.approx(barn_score(True, moving, barn_reference_length(GRID)))


def test_the_reference_path_is_measured_as_barns_run_py_measures_it():
    raw = np.load(BARN / "path_files" / "path_3.npy")
    # run.py: path_coord_to_gazebo_coord(x, y) = (0.15 x - 0.075 - 4.5, 0.15 y + 0.075 + 5), start and goal added
    cells = np.column_stack([0.15 * raw[:, 0] - 4.575, 0.15 * raw[:, 1] + 5.075])
    points = np.vstack([BARN_START[:2], cells, BARN_GOAL])
    expected = float(np.sum(np.hypot(*np.diff(points, axis=0).T)))
    assert barn_reference_length(GRID) == pytest.approx(expected, rel=1e-12)
    assert BARN_REFERENCE_SPEED == 2.0
