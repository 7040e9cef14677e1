"""BARN's protocol (its `run.py`): a run ends as a success at the first state within 1 m of the
goal, so its time and path stop there, or as a timeout 100 s after the robot first moved 0.1 m,
where the score's clock starts too; the reference path is measured through the cell coordinates
run.py gives it; SPL's shortest path ends at the 1 m circle."""

from pathlib import Path

import numpy as np
import pytest

from navlearn.evaluation.metrics import BARN_REFERENCE_SPEED, barn_score, episode_summary
from navlearn.evaluation.suites import BARN_WAIT_LIMIT_S, BarnSuite, Suite, barn_reference_length
from navlearn.sim.episode import EpisodeRecord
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
        plans=[(0, np.zeros((2, 2))), (60, np.zeros((2, 2)))],
        final_pose=poses[-1],
        final_velocity=np.ones(2),
    )


def test_a_run_ends_at_its_first_state_within_1_m_of_the_goal():
    # reaches x = 9.0 (1 m from the goal) at state 45, then drives on and back: BARN stopped at 45
    xs = np.concatenate([np.linspace(0.0, 9.0, 46), np.linspace(9.2, 12.0, 15), np.linspace(12.0, 8.0, 40)])
    record = _record(xs)
    ended = BarnSuite().ended(f"barn:{GRID}", record)
    assert ended.outcome == "success" and len(ended.commands) == 45 and np.allclose(ended.final_pose, [9.0, 0, 0])
    assert len(ended.poses) == len(ended.clearance) == len(ended.modes) == 45 and len(ended.plans) == 1
    summary = episode_summary(ended)
    assert summary["time_s"] == pytest.approx(4.5) and summary["path_length_m"] == pytest.approx(9.0)
    assert episode_summary(record)["path_length_m"] == pytest.approx(16.0)  # the whole episode's
    never = _record(np.linspace(0.0, 8.5, 30))
    assert BarnSuite().ended(f"barn:{GRID}", never) is never
    crash = _record(np.linspace(0.0, 9.0, 46), outcome="collision")  # collided at its first state within 1 m
    assert BarnSuite().ended(f"barn:{GRID}", crash).outcome == "collision"


def test_the_100_s_count_from_the_robot_s_first_tenth_of_a_metre():
    # stands 3 s, then crawls 8.9 m in 105 s: BARN's clock reads 100 s at state 30 + 1000
    xs = np.concatenate([np.zeros(30), np.linspace(0.1, 9.0, 1050)])
    ended = BarnSuite().ended(f"barn:{GRID}", _record(xs))
    assert ended.outcome == "timeout" and len(ended.commands) == 1030
    assert np.hypot(*(ended.final_pose[:2] - ended.goal)) > 1.0  # within 1 m only after 100 s
    quicker = np.concatenate([np.zeros(30), np.linspace(0.1, 9.0, 950)])  # at 1 m 95 s after moving
    assert BarnSuite().ended(f"barn:{GRID}", _record(quicker)).outcome == "success"
    stuck = BarnSuite().ended(f"barn:{GRID}", _record(np.zeros(150)))  # never moved: ends at 10 s
    assert stuck.outcome == "timeout" and len(stuck.commands) == round(BARN_WAIT_LIMIT_S / 0.1)
    scenario = BarnSuite().scenario(f"barn:{GRID}")
    assert scenario.time_limit == BARN_TIME_LIMIT + BARN_WAIT_LIMIT_S  # simulated long enough for both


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
    ended = suite.ended(f"barn:{GRID}", _record(xs))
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
