"""Metrics on hand-computed trajectories."""

from dataclasses import replace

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


def test_a_planner_that_only_stops_has_no_motion_metrics():
    """Its run counted jerk 0 and speed 0 into the all-runs means: a planner that never drove
    looked smoothest (an evaluation audit's finding). Its clearance, at the start, stays."""
    from navlearn.control.base import Command

    class Stop:
        def set_plan(self, path, goal):  # type: ignore[no-untyped-def]
            self.goal = goal

        def compute(self, state, scan):  # type: ignore[no-untyped-def]
            return Command(0.0, 0.0)

        def goal_reached(self, state):  # type: ignore[no-untyped-def]
            return False

    scenario = replace(load_scenario("static"), time_limit=3.0)
    summary = episode_summary(run_episode(scenario, controller=Stop(), seed=0))
    assert summary["outcome"] == "timeout" and summary["time_s"] == pytest.approx(3.0)
    motion = ("rms_jerk_linear", "rms_jerk_angular", "avg_speed_mps", "mean_abs_speed_mps", "command_rmse_v")
    assert all(summary[k] is None for k in (*motion, "command_rmse_w")) and summary["min_clearance_m"] > 0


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


def test_plan_tracking_rmse_skips_cycles_without_a_plan():
    assert m.plan_tracking_rmse([0.3, np.nan, 0.4]) == pytest.approx(np.sqrt((0.09 + 0.16) / 2))
    assert m.plan_tracking_rmse([np.nan, np.nan]) is None and m.plan_tracking_rmse([]) is None


def test_tracking_to_the_plan_in_force_measures_each_cycle_against_the_latest_plan():
    record = run_episode(load_scenario("obstacle"), seed=0, keep_scans=True)  # keep_scans: every plan kept
    starts = [i for i, _ in record.plans]
    assert len(record.plans) > 3 and len(record.plan_errors) == len(record.commands)
    for i, pose in enumerate(record.poses):
        plan = record.plans[int(np.searchsorted(starts, i, side="right")) - 1][1]
        assert record.plan_errors[i] == pytest.approx(m.cross_track_errors(pose[None], plan)[0])
    summary = episode_summary(record)
    assert summary["plan_tracking_rmse_m"] == pytest.approx(np.sqrt(np.mean(record.plan_errors**2)), abs=1e-4)
    assert summary["plan_tracking_rmse_m"] < summary["tracking_rmse_m"]  # re-routes leave the first plan


def test_success_on_the_true_pose_under_the_realistic_profile():
    from navlearn.control.dwa import DWAConfig
    from navlearn.sim.realism import realism_profile

    tolerance = DWAConfig().goal_tolerance
    truths = []
    for seed in (870, 871):  # fresh seeds: the estimate arrives in both, the true pose in 870 only
        summary = episode_summary(run_episode(load_scenario("static"), seed=seed, realism=realism_profile("realistic")))
        assert summary["outcome"] == "success"
        assert summary["success_on_truth"] == (summary["goal_error_m"] <= tolerance)
        truths.append(summary["success_on_truth"])
    assert truths == [True, False]
    assert episode_summary(run_episode(load_scenario("static"), seed=0))["success_on_truth"]  # ideal: the same
