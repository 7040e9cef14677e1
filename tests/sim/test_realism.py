"""Realism profiles: loading and validation, the realistic base (latency, motor lag, wheel
errors, localisation), the profiles' lidars, and what the navigator is given."""

from dataclasses import replace

import numpy as np
import pytest

from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile
from navlearn.errors import ConfigError
from navlearn.evaluation.metrics import episode_summary
from navlearn.maps import GridMap
from navlearn.sim.drive import Drive
from navlearn.sim.episode import run_episode
from navlearn.sim.lidar import Lidar, LidarConfig
from navlearn.sim.realism import (
    IDEAL,
    ActuationConfig,
    LocalisationConfig,
    RealismConfig,
    RobotRealism,
    builtin_profiles,
    realism_profile,
)
from navlearn.sim.scenarios import load_scenario

FAST = RobotProfile(acc_v=1e3, acc_w=1e3)  # no acceleration limit in the way


def _drive(actuation=None, localisation=None, profile=FAST, seed=0) -> Drive:
    actuation, localisation = actuation or ActuationConfig(), localisation or LocalisationConfig()
    realism = RealismConfig("test", actuation, localisation, {profile.name: RobotRealism(track_width=0.16)})
    return Drive(profile, realism, np.zeros(3), np.random.default_rng(seed))


def test_shipped_profiles_and_bad_ones():
    assert builtin_profiles() == ["ideal", "realistic"]
    assert realism_profile("ideal") == IDEAL and realism_profile("ideal").ideal
    realistic = realism_profile("realistic")
    assert not realistic.ideal and realistic.robot("jackal").lidar.beams == 541
    with pytest.raises(ConfigError, match=r"unknown realism profile 'gazebo'.*\['ideal', 'realistic'\]"):
        realism_profile("gazebo")
    with pytest.raises(ConfigError, match="ActuationConfig.latency must be >= 0.0, got -0.1"):
        RealismConfig(actuation=ActuationConfig(latency=-0.1))
    with pytest.raises(ConfigError, match=r"a robot platform is a name, got 1"):
        RealismConfig(robots={1: {}})  # type: ignore[dict-item]
    assert RealismConfig(robots={"bot.v2": {}}).robot("bot.v2") == RobotRealism()  # a file stem's name


def test_a_profile_drives_only_the_robots_it_names():
    """A user's robot has its own entry; a profile that names robots or sets wheel errors refuses
    a robot it does not name (its wheel errors and lidar were silently left out: exact wheels,
    the ideal lidar), and one with neither (latency, localisation) takes any robot."""
    mine = RealismConfig("mine", robots={"roomba": {"track_width": 0.235, "lidar": {"beams": 90}}})
    assert mine.robot("roomba").track_width == 0.235 and mine.robot("roomba").lidar.beams == 90
    with pytest.raises(
        ConfigError, match="realism profile 'mine' names robots roomba but not the robot platform 'jackal'"
    ):
        mine.robot("jackal")
    wheels = RealismConfig("wheels", ActuationConfig(slip_std=0.01))
    with pytest.raises(ConfigError, match="'wheels' sets wheel errors but not the robot platform 'turtlebot3_burger'"):
        Drive(TURTLEBOT3_BURGER, wheels, np.zeros(3), np.random.default_rng(0))
    late = RealismConfig("late", ActuationConfig(latency=0.1))
    assert late.robot("roomba") == RobotRealism()


def test_user_profiles_are_validated_yaml(tmp_path):
    good = tmp_path / "mine.yaml"
    good.write_text("actuation: {latency: 0.1}\nrobots: {jackal: {lidar: {beams: 100}}}\n")
    mine = realism_profile(good)
    assert mine.name == "mine" and mine.actuation.latency == 0.1 and mine.robot("jackal").lidar.beams == 100
    bad = tmp_path / "bad.yaml"
    bad.write_text("actuation: {lag: 0.1}\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: ActuationConfig: unknown field\(s\) \['lag'\]"):
        realism_profile(bad)
    broken = tmp_path / "broken.yaml"
    broken.write_text("actuation: [\n")
    with pytest.raises(ConfigError, match="broken.yaml: not valid YAML"):
        realism_profile(broken)


def test_latency_delays_the_command_by_whole_and_part_periods():
    drive = _drive(ActuationConfig(latency=0.2))
    speeds = []
    for _ in range(4):
        drive.step(np.array([0.2, 0.0]))
        speeds.append(drive.motor[0])
    assert speeds == pytest.approx([0.0, 0.0, 0.2, 0.2])
    half = _drive(ActuationConfig(latency=0.05))  # the command acts over the last 3 of 5 sub-periods
    half.step(np.array([0.2, 0.0]))
    assert half.motor[0] == pytest.approx(0.2) and half.pose[0] == pytest.approx(0.2 * 0.02 * 2.5)


def test_motor_lag_is_first_order():
    drive = _drive(ActuationConfig(motor_tau=0.1))
    drive.step(np.array([0.2, 0.0]))
    assert drive.motor[0] == pytest.approx(0.2 * (1 - np.exp(-1.0)))  # one tau
    limited = _drive(ActuationConfig(motor_tau=0.001), profile=TURTLEBOT3_BURGER)
    limited.step(np.array([0.2, 0.0]))
    assert limited.motor[0] == pytest.approx(0.2)  # 2.5 m/s^2 x 0.1 s allows 0.25 m/s
    slow = _drive(ActuationConfig(motor_tau=0.01), profile=RobotProfile(name="jackal", acc_v=0.5))
    slow.step(np.array([0.2, 0.0]))
    assert slow.motor[0] == pytest.approx(0.05)  # the acceleration limit on top of the lag


def test_wheel_errors_make_odometry_drift_and_localisation_corrects_it():
    drive = _drive(ActuationConfig(wheel_scale_std=0.01), seed=3)
    left, right = drive.scales
    for _ in range(50):
        drive.step(np.array([0.2, 0.0]))
    # the encoders' straight line: 5 s at 0.2 m/s less the first sub-period's ramp (0.1 m/s x 0.02 s)
    assert drive.estimate == pytest.approx([0.998, 0.0, 0.0], abs=1e-9)
    # the truth: an arc of length 0.998 (l + r) / 2 turning (r - l) / 0.16 * 0.998 rad
    length, turn = 0.998 * (left + right) / 2, (right - left) / 0.16 * 0.998
    assert drive.pose == pytest.approx([length * np.sin(turn) / turn, length * (1 - np.cos(turn)) / turn, turn])
    fixed = _drive(ActuationConfig(wheel_scale_std=0.01), LocalisationConfig(period=0.5, position_std=0.0), seed=3)
    for k in range(10):
        fixed.step(np.array([0.2, 0.0]))
        fixed.localise((k + 1) * 0.1)
    assert fixed.estimate == pytest.approx(fixed.pose)


def test_profile_lidars_have_their_field_of_view_and_dropouts():
    jackal = realism_profile("realistic").robot("jackal").lidar
    assert np.degrees(jackal.angles[[0, 1, -1]]) == pytest.approx([-135.0, -134.5, 135.0])
    occ = np.ones((50, 50), bool)
    occ[1:-1, 1:-1] = False
    cfg = LidarConfig(beams=2000, range_max=5.0, noise_std=0.0, dropout=0.1, invalid=0.05)
    ranges = Lidar(cfg, occ, GridMap.from_occupancy(occ, 0.05).spec).scan(
        np.array([[1.25, 1.25, 0.0]]), np.random.default_rng(0)
    )
    assert np.isinf(ranges).mean() == pytest.approx(0.1, abs=0.02) and np.isnan(ranges).mean() == pytest.approx(
        0.05, abs=0.015
    )


def test_a_wall_near_the_jackal_reads_at_its_distance():
    """The Jackal's lidar had range_min 0.5 m (the LMS111's specified range) on a 0.25 m robot: a
    wall 0.35 m from its centre read 0.5 m, and the DWA drove into what it saw as clearance."""
    from navlearn.control.kinematics import PROFILES

    realistic = realism_profile("realistic")
    for profile in PROFILES.values():
        assert realistic.robot(profile.platform).lidar.range_min < profile.radius + 0.05
    occ = np.zeros((40, 40), bool)
    occ[:, 27:] = True  # a wall from x = 1.35 m
    lidar = replace(realistic.robot("jackal").lidar, noise_std=0.0, dropout=0.0, invalid=0.0)
    ranges = Lidar(lidar, occ, GridMap.from_occupancy(occ, 0.05).spec).scan(np.array([[1.0, 1.0, 0.0]]), None)
    assert ranges[0, np.argmin(np.abs(lidar.angles))] == pytest.approx(0.35)


def test_realistic_episode_feeds_the_estimate_and_tracks_commands_imperfectly():
    scenario = load_scenario("static")
    ideal = episode_summary(run_episode(scenario, "dwa", seed=0))
    record = run_episode(scenario, "dwa", seed=0, realism=realism_profile("realistic"))
    real = episode_summary(record)
    assert ideal["command_rmse_v"] == 0.0 and real["command_rmse_v"] > 0.0 and real["command_rmse_w"] > 0.0
    assert record.estimates.shape == record.poses.shape
    gap = np.hypot(*(record.estimates[:, :2] - record.poses[:, :2]).T)
    assert 0.0 < gap.max() < 0.5
