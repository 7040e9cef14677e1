"""Metrics on hand-computed trajectories."""

import numpy as np
import pytest

from navlearn.errors import InputError
from navlearn.evaluation import metrics as m
from navlearn.evaluation.metrics import episode_summary
from navlearn.sim.episode import run_episode
from navlearn.sim.scenarios import load_scenario


def test_lengths_speeds_and_goal_error():
    poses = np.array([[0, 0, 0], [3, 0, 0], [3, 4, 0]], float)  # 3 m then 4 m
    assert m.path_length(poses) == 7.0
    assert m.average_speed(poses, dt=0.5) == 7.0  # 7 m in 2 x 0.5 s
    assert m.final_goal_error(poses, [3, 1]) == 3.0
    assert m.mean_abs_speed(np.array([[0.1, 0], [-0.3, 0], [0.2, 1]])) == pytest.approx(0.2)
    assert m.path_length(poses[:1]) == 0.0 and m.average_speed(poses[:1], 0.1) == 0.0


def test_rms_jerk_second_difference():
    v = np.array([0.0, 0.1, 0.3, 0.3])  # second differences: 0.1, -0.2 -> / 0.01
    assert m.rms_jerk(v, 0.1) == pytest.approx(np.sqrt((10.0**2 + 20.0**2) / 2))
    assert m.rms_jerk(np.arange(5) * 0.1, 0.1) == pytest.approx(0.0)  # constant acceleration
    assert m.rms_jerk([0.1, 0.2], 0.1) == 0.0


def test_cross_track_and_tracking_rmse():
    ref = np.array([[0, 0], [10, 0]], float)
    poses = np.array([[1, 0.3], [2, -0.4], [12, 0]], float)  # last: 2 m past the end
    assert m.cross_track_errors(poses, ref) == pytest.approx([0.3, 0.4, 2.0])
    assert m.tracking_rmse(poses, ref) == pytest.approx(np.sqrt((0.09 + 0.16 + 4) / 3))
    assert m.mean_cross_track_error(poses, ref) == pytest.approx(2.7 / 3)
    assert m.cross_track_errors([[1, 1]], [[0, 0]]) == pytest.approx([np.sqrt(2)])
    with pytest.raises(InputError, match="reference"):
        m.tracking_rmse(poses, np.zeros((0, 2)))


def test_command_tracking_rmse():
    cmds = np.array([[0.2, 0.0], [0.2, 1.0]])
    vel = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.5]])
    assert m.command_tracking_rmse(cmds, vel) == pytest.approx((np.sqrt(0.01 / 2), np.sqrt(0.25 / 2)))
    with pytest.raises(InputError, match="N \\+ 1"):
        m.command_tracking_rmse(cmds, vel[:2])


def test_spl_and_barn_score():
    assert m.spl(True, 10.0, 12.5) == pytest.approx(0.8)
    assert m.spl(True, 10.0, 9.0) == 1.0 and m.spl(False, 10.0, 10.0) == 0.0
    assert m.spl(True, 0.0, 9.0) is None and m.spl(False, 0.0, 9.0) is None  # no shortest path: no reference
    # reference 10 m -> OT 5 s; T clipped to [10, 40] s
    assert m.barn_score(True, 5.0, 10.0) == pytest.approx(0.5)
    assert m.barn_score(True, 20.0, 10.0) == pytest.approx(0.25)
    assert m.barn_score(True, 100.0, 10.0) == pytest.approx(0.125)
    assert m.barn_score(False, 20.0, 10.0) == 0.0


def test_episode_summary_of_a_real_run():
    record = run_episode(load_scenario("static"), seed=0)
    summary = episode_summary(record)
    poses, velocities, commands = record.trajectory()
    assert len(poses) == len(velocities) == len(commands) + 1
    assert summary["outcome"] == "success" and summary["time_s"] == pytest.approx(len(commands) * 0.1)
    assert summary["tracking_rmse_m"] < 0.2 and summary["path_length_m"] > 5.0
    assert summary["goal_error_m"] <= 0.15


def test_time_to_leave():
    poses = np.array([[0, 0], [0.05, 0], [0.1, 0], [3, 0]], float)
    assert m.time_to_leave(poses, 0.1, 0.1) == pytest.approx(0.2)
    assert m.time_to_leave(poses, 9.0, 0.1) is None


def test_a_collision_shows_in_the_minimum_clearance():
    """The state a collision ends in was not recorded: the minimum clearance (and distance to
    people) of a run that hit something stayed positive. A planner that drives into a wall."""
    from navlearn.control.base import Command

    class Ram:
        def set_plan(self, path, goal):  # type: ignore[no-untyped-def]
            pass

        def compute(self, state, scan):  # type: ignore[no-untyped-def]
            return Command(0.22, 0.3)

        def goal_reached(self, state):  # type: ignore[no-untyped-def]
            return False

    record = run_episode(load_scenario("static"), Ram(), seed=0)
    summary = m.episode_summary(record)
    assert record.outcome == "collision" and record.clearance.min() > 0
    assert summary["min_clearance_m"] == round(record.final_clearance, 4) < 0  # the overlap


def test_a_run_that_never_moved_has_no_motion_metrics():
    """A no-path run counted 0 jerk, 0 speed and 0 command error into its planner's means: a
    planner that failed to plan looked smoother."""
    from navlearn.sim.episode import EpisodeRecord

    summary = m.episode_summary(EpisodeRecord("static", "dwa", 0, outcome="no_path"))
    motion = ("rms_jerk_linear", "rms_jerk_angular", "avg_speed_mps", "mean_abs_speed_mps", "command_rmse_v")
    assert all(summary[k] is None for k in (*motion, "command_rmse_w", "min_clearance_m"))
    assert summary["path_length_m"] == 0.0 and summary["time_s"] == 0.0


def test_spl_measures_the_shortest_path_in_the_true_world():
    """SPL's shortest path ran on the known map, through the unmapped obstacles, and by cell
    centres within the robot's radius of a wall: 7.39 m in the obstacle scenario, where a
    collision-free route is at least 7.5 m."""
    from dataclasses import replace

    from navlearn.evaluation.suites import shortest_path_length

    scenario = load_scenario("obstacle")
    assert scenario.obstacles
    length, through = shortest_path_length(scenario), shortest_path_length(replace(scenario, obstacles=()))
    assert length > 7.5 and through < length
