"""The CARMEN log reader and `navlearn replay LOG` on a real robot's log (tests/data/carmen)."""

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.errors import MapFormatError
from navlearn.maps.carmen import beam_angles, read_carmen_log

INTEL = Path(__file__).resolve().parents[1] / "data" / "external" / "carmen" / "intel-corrected.log.gz"
POSE = "1.0 2.0 0.5 1.1 2.1 0.6"


def flaser(ranges: list[str], t: float, pose: str = POSE) -> str:
    return f"FLASER {len(ranges)} {' '.join(ranges)} {pose} {t} host {t}"


def robot_laser(ranges: list[str], t: float, pose: str = "1.0 2.0 0.5 1.0 2.0 0.5", max_range: float = 81.83) -> str:
    """A ROBOTLASER1 line (CARMEN 0.7) of a SICK LMS over 180 degrees, 1 degree apart, no
    remissions; `pose` the laser's then the robot's."""
    head = f"ROBOTLASER1 0 -1.5708 3.1416 0.0174533 {max_range} 0.01 0 {len(ranges)} {' '.join(ranges)} 0"
    return f"{head} {pose} 0.1 0.05 0.5 0.3 1 {t} host {t}"


def odom(t: float, tv: float = 0.2, rv: float = 0.1) -> str:
    return f"ODOM 1 2 0.5 {tv} {rv} 0 {t} host {t}"


def test_the_intel_log_reads_with_its_imperfections_counted():
    log = read_carmen_log(INTEL)
    assert log.ranges.shape == (906, 180) and log.skipped["stamp_order"] == 4 and log.skipped["beam_count"] == 0
    assert (np.diff(log.stamps) > 0).all() and (np.diff(log.odom_times) > 0).all()
    assert len(log.odom_times) + log.skipped["odom_order"] == 14541
    assert np.isinf(log.ranges).sum() == 4168 and log.invalid_ranges == 0  # the 81.83 m max-range readings kept
    finite = log.ranges[np.isfinite(log.ranges)]
    assert finite.min() > 0 and finite.max() < 80
    assert np.isfinite(log.poses).all() and np.isfinite(log.velocities).all()
    assert log.angles[0] == -math.pi / 2 and np.allclose(np.diff(log.angles), math.pi / 180)


@pytest.mark.parametrize(
    ("lines", "expect"),
    [
        ([flaser(["1", "nan", "-1", "0", "inf", "-inf", "90"], 1.0)], {"invalid": 4, "inf": 6, "scans": 1}),
        ([flaser(["1", "2"], 1.0), flaser(["1", "2", "3"], 2.0), flaser(["1", "2"], 3.0)], {"beam_count": 1}),
        # one glitched stamp drops itself only (it dropped every scan after it: a CARMEN audit's finding)
        ([flaser(["1"], 99999.0 if t == 5 else float(t)) for t in range(1, 21)], {"stamp_order": 1, "scans": 19}),
        ([odom(1.0), odom(0.0), odom(1.0), odom(2.0), flaser(["1"], 1.5)], {"odom_order": 1, "odom": 3}),
        (["# comment", "PARAM x 1 host 0", "NEFF 3", "RLASER 1 2", flaser(["1"], 1.0)], {"scans": 1}),
    ],
    ids=["bad ranges", "wrong beam count", "non-monotonic stamps", "odometry out of order", "other lines"],
)
@pytest.mark.parametrize("compressed", [False, True])
def test_imperfect_logs_have_defined_handling(
    lines: list[str], expect: dict[str, int], compressed: bool, tmp_path: Path
):
    path = tmp_path / ("l.log.gz" if compressed else "l.log")
    text = "\n".join(lines) + "\n"
    path.write_bytes(gzip.compress(text.encode()) if compressed else text.encode())
    log = read_carmen_log(path)
    got = {
        "invalid": log.invalid_ranges,
        "inf": int(np.isinf(log.ranges).sum()),
        "scans": len(log.stamps),
        "odom": len(log.odom_times),
        **log.skipped,
    }
    assert {k: got[k] for k in expect} == expect
    assert (np.diff(log.stamps) > 0).all()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("FLASER 3 1 2 " + POSE + " 1 host 1\n", "line 1 (FLASER): expected 3 ranges and 9 more fields, got 13"),
        ("FLASER x 1 " + POSE + " 1 host 1\n", "line 1 (FLASER): malformed numbers"),
        ("FLASER 1 1 1 2 nan 1 2 0 1 host 1\n", "line 1 (FLASER): non-finite pose or timestamp"),
        ("ODOM 1 2 3\n", "line 1 (ODOM): expected 10 fields, got 4"),
        ("ODOM 1 2 inf 0 0 0 1 host 1\n", "line 1 (ODOM): non-finite odometry"),
        ("PARAM x 1\n", "no FLASER or ROBOTLASER1 lines"),
        ("", "no FLASER or ROBOTLASER1 lines"),
        ("ROBOTLASER1 0 -1.5 3.1 0.1 5\n", "line 1 (ROBOTLASER1): expected at least 24 fields, got 6"),
        (robot_laser(["1", "2"], 1.0).replace(" 2 1 2 0 ", " 2 1 2 3 ", 1) + "\n", "expected 2 ranges, 3 remissions"),
        (robot_laser(["1"], 1.0).replace("3.1416 0.0174533", "3.1416 0") + "\n", "an angle step"),
        (robot_laser(["1"], 1.0, pose="1 2 nan 1 2 0") + "\n", "line 1 (ROBOTLASER1): non-finite pose"),
    ],
)
def test_malformed_logs_are_named_errors(text: str, message: str, tmp_path: Path):
    (tmp_path / "l.log").write_text(text)
    with pytest.raises(MapFormatError, match="l.log") as info:
        read_carmen_log(tmp_path / "l.log")
    assert message in str(info.value) and "\n" not in str(info.value)


def test_beam_angles_cover_180_degrees():
    assert np.allclose(beam_angles(181)[[0, -1]], [-math.pi / 2, math.pi / 2])
    assert np.isclose(beam_angles(360)[1] - beam_angles(360)[0], math.pi / 360)


@pytest.mark.parametrize("planner", ["dwa", "learned"])
def test_replay_of_the_intel_log_gives_finite_commands_within_the_profile(planner: str, capsys):  # type: ignore[no-untyped-def]
    from navlearn.control.kinematics import robot_profile

    assert main(["replay", str(INTEL), "--local-planner", planner, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    profile = robot_profile("turtlebot3_burger")
    assert s["scans"] == 906 and s["commands"] == 900 and s["finite"] and s["within_profile"]  # the last 6: no goal
    assert 0.0 <= s["v_range"][0] <= s["v_range"][1] <= profile.v_max and max(map(abs, s["w_range"])) <= profile.w_max
    assert s["v_range"][1] > 0 and 0 < s["cycle_ms"]["mean"] < 1000


def test_replay_prints_what_it_skipped_in_words(capsys):  # type: ignore[no-untyped-def]
    assert main(["replay", str(INTEL)]) == 0
    out = capsys.readouterr().out
    assert "skipped: 4 scans out of time order, 4150 odometry out of time order;" in out
    # the default Burger (0.22 m/s) is not the Intel lab's robot: said, not silent (a CARMEN audit's finding)
    assert "drove faster than the turtlebot3_burger profile allows on 367 of 900 scans (up to 0.74 m/s)" in out
    assert main(["replay", str(INTEL), "--robot", "jackal_fast"]) == 0
    assert "faster than" not in capsys.readouterr().out


def test_replay_where_no_scan_can_run_is_an_error_not_a_pass(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    ranges = ["1.0"] * 180
    lines = [odom(0.0, 0.0, 0.0)] + [flaser(ranges, 0.1 * (i + 1)) for i in range(5)]  # a robot standing still
    (tmp_path / "still.log").write_text("\n".join(lines) + "\n")
    assert main(["replay", str(tmp_path / "still.log")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none of its 5 scans could be run" in err, err


def test_replay_of_a_broken_log_is_one_line(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    (tmp_path / "l.log").write_text("ODOM 1 2 3\n")
    assert main(["replay", str(tmp_path / "l.log")]) == 2
    assert (
        capsys.readouterr().err == f"navlearn: error: {tmp_path / 'l.log'}: line 1 (ODOM): expected 10 fields, got 4\n"
    )


def test_velocities_come_from_the_odometry_poses_where_the_log_recorded_none(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    log = read_carmen_log(INTEL)
    assert not log.velocities.any()  # every ODOM line of the Intel log says tv = rv = 0
    velocities, source = log.scan_velocities()
    assert source == "poses" and velocities.shape == (906, 2) and not velocities[0].any()
    assert 0.1 < np.median(np.abs(velocities[:, 0])) < 0.3  # the robot drove at ~0.17 m/s
    moving = "\n".join(f"FLASER 1 1.0 1 2 0.5 {1 + 0.1 * k} 2 {0.05 * k} {k * 0.5} host {k * 0.5}" for k in range(3))
    path = tmp_path / "l.log"
    path.write_text(f"{odom(0.0, 0.0, 0.0)}\n{moving}\n")
    velocities, source = read_carmen_log(path).scan_velocities()
    # 0.1 m along x and 0.05 rad per 0.5 s: tv is the step along the heading it started from
    assert source == "poses" and np.allclose(velocities[1:], [[0.2, 0.1], [0.2 * np.cos(0.05), 0.1]])
    path.write_text(f"{odom(0.0)}\n{moving}\n")
    velocities, source = read_carmen_log(path).scan_velocities()
    assert source == "odom" and np.allclose(velocities, [[0.2, 0.1]] * 3)
    assert main(["replay", str(INTEL)]) == 0
    assert "velocities from the odometry poses (its ODOM velocities are all zero" in capsys.readouterr().out


def test_a_clock_reset_is_refused_naming_the_line_where_time_goes_back(tmp_path: Path):
    """Two logs joined: kept in time order, half the scans would go (they went silently)."""
    path = tmp_path / "joined.log"
    path.write_text("\n".join(flaser(["1"], float(t)) for t in [*range(1, 11), *range(1, 11)]) + "\n")
    with pytest.raises(MapFormatError, match="line 11's scan time goes back 9.000 s; kept in time order, 10 of 20"):
        read_carmen_log(path)


def test_a_log_cut_short_keeps_the_lines_before_the_cut(tmp_path: Path):
    """A logger stopped mid-write leaves a last line cut short; the whole log was refused."""
    text = "\n".join(flaser(["1", "2"], float(t)) for t in range(1, 6)) + "\n"
    (tmp_path / "cut.log").write_text(text + flaser(["1", "2"], 6.0)[:20])
    log = read_carmen_log(tmp_path / "cut.log")
    assert len(log.stamps) == 5 and log.skipped["truncated_end"] == 1
    long = "\n".join(flaser(["1", "2"], float(t)) for t in range(1, 201)) + "\n"
    (tmp_path / "cut.log.gz").write_bytes(gzip.compress(long.encode())[:-30])  # a gzip stream cut short
    log = read_carmen_log(tmp_path / "cut.log.gz")
    assert log.skipped["truncated_end"] == 1 and 100 < len(log.stamps) < 200
    (tmp_path / "bad.log").write_text(flaser(["1", "2"], 1.0)[:20] + "\n" + text)  # cut short but not at the end
    with pytest.raises(MapFormatError, match="line 1 \\(FLASER\\): expected 2 ranges"):
        read_carmen_log(tmp_path / "bad.log")


def test_the_most_common_beam_count_decides_which_scans_are_kept(tmp_path: Path):
    """The first scan's count decided: a first scan of 181 beams dropped the 180-beam log."""
    lines = [flaser(["1"] * 181, 1.0)] + [flaser(["1"] * 180, float(t)) for t in range(2, 7)]
    (tmp_path / "l.log").write_text("\n".join(lines) + "\n")
    log = read_carmen_log(tmp_path / "l.log")
    assert log.ranges.shape == (5, 180) and log.skipped["beam_count"] == 1


def test_a_front_laser_offset_puts_the_robot_behind_the_laser(tmp_path: Path):
    """FLASER's pose is the laser's: with PARAM robot_frontlaser_offset 0.3 the robot's centre was
    placed 0.3 m ahead of where it was (a CARMEN audit's finding)."""
    lines = ["PARAM robot_frontlaser_offset 0.3 nohost 0"] + [
        flaser(["1.0", "inf", "2.0"], float(t), pose=f"{t} 0 0 {t} 0 0") for t in range(1, 7)
    ]
    (tmp_path / "l.log").write_text("\n".join(lines) + "\n")
    log = read_carmen_log(tmp_path / "l.log")
    assert log.laser_offset == 0.3 and np.allclose(log.robot_poses()[0], [0.7, 0.0, 0.0])
    ranges, angles = log.robot_scan(0)  # beams at -90, 0, 90 degrees: the first hit seen from 0.3 m behind
    assert ranges[0] == pytest.approx(math.hypot(0.3, 1.0)) and angles[0] == pytest.approx(-math.atan2(1.0, 0.3))
    assert np.isinf(ranges[1]) and angles[1] == log.angles[1]  # no return: its direction kept
    world = np.array([log.poses[0, 0], 0.0]) + 1.0 * np.array([np.cos(log.angles[0]), np.sin(log.angles[0])])
    seen = log.robot_poses()[0, :2] + ranges[0] * np.array([np.cos(angles[0]), np.sin(angles[0])])
    assert np.allclose(world, seen)  # the same point in the world from either
    assert read_carmen_log(INTEL).laser_offset == 0.0  # the Intel log's PARAM says 0
    (tmp_path / "bad.log").write_text("PARAM robot_frontlaser_offset 5e3 nohost 0\n" + lines[1] + "\n")
    with pytest.raises(MapFormatError, match="line 1 \\(PARAM robot_frontlaser_offset\\): expected an offset"):
        read_carmen_log(tmp_path / "bad.log")


def test_a_robotlaser1_log_reads_and_replays_as_its_flaser_twin(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """Logs of CARMEN 0.7 and later (ROBOTLASER1 lines only) were refused as not CARMEN logs. The
    Intel log's scans written as ROBOTLASER1 lines (the angles of FLASER's 180-beam convention,
    the laser's pose for both poses) read back scan for scan."""
    flaser_log = read_carmen_log(INTEL)
    with gzip.open(INTEL, "rt") as fh:
        lines = fh.read().splitlines()
    twin = []
    for line in lines:
        parts = line.split()
        if parts and parts[0] == "FLASER":
            n = int(parts[1])
            ranges, pose, stamp = parts[2 : 2 + n], parts[2 + n : 5 + n], parts[8 + n]
            head = f"ROBOTLASER1 0 {-math.pi / 2!r} {math.pi!r} {math.pi / 180!r} 81.83 0.01 0 {n} {' '.join(ranges)}"
            line = f"{head} 0 {' '.join(pose)} {' '.join(pose)} 0 0 0.5 0.3 1 {stamp} host {stamp}"
        twin.append(line)
    path = tmp_path / "intel-robotlaser.log"
    path.write_text("\n".join(twin) + "\n")
    log = read_carmen_log(path)
    assert log.scan_type == "ROBOTLASER1" and flaser_log.scan_type == "FLASER"
    assert np.array_equal(log.ranges, flaser_log.ranges) and np.array_equal(log.poses, flaser_log.poses)
    assert np.array_equal(log.stamps, flaser_log.stamps) and log.skipped == flaser_log.skipped
    assert np.allclose(log.angles, flaser_log.angles, atol=1e-12) and log.laser_offset == 0.0
    assert log.range_max == pytest.approx(80.0)  # the reader's bound under the line's 81.83 m
    summaries = []
    for log_path in (INTEL, path):
        assert main(["replay", str(log_path), "--json"]) == 0
        summaries.append(json.loads(capsys.readouterr().out))
    same = ("scans", "commands", "v_range", "w_range", "faster_than_profile", "skipped")
    assert {k: summaries[0][k] for k in same} == {k: summaries[1][k] for k in same}


def test_a_robotlaser1_log_gives_its_lasers_offset_and_maximum_range(tmp_path: Path):
    """The laser's pose on the robot's is the offset; readings at the line's maximum range are no
    return; a log with both line types is read from its FLASER lines."""
    pose = lambda t: f"{t + 0.2 * math.cos(0.5)} {2 + 0.2 * math.sin(0.5)} 0.5 {t} 2 0.5"  # noqa: E731
    lines = [robot_laser(["1.0", "5.6", "2.0"], float(t), pose(t), max_range=5.6) for t in range(1, 7)]
    (tmp_path / "l.log").write_text("\n".join(lines) + "\n")
    log = read_carmen_log(tmp_path / "l.log")
    assert log.laser_offset == pytest.approx(0.2) and np.allclose(log.robot_poses()[0], [1.0, 2.0, 0.5])
    assert log.range_max == 5.6 and np.isinf(log.ranges[:, 1]).all() and (log.ranges[:, [0, 2]] < 5.6).all()
    assert np.allclose(log.angles, -1.5708 + 0.0174533 * np.arange(3))
    both = [flaser(["1", "1"], float(t)) for t in range(1, 4)] + lines
    (tmp_path / "both.log").write_text("\n".join(both) + "\n")
    assert read_carmen_log(tmp_path / "both.log").ranges.shape == (3, 2)
    side = [robot_laser(["1.0"], float(t), f"{t} 2.1 0.5 {t} 2 0.5") for t in range(1, 4)]  # 0.1 m across
    (tmp_path / "side.log").write_text("\n".join(side) + "\n")
    with pytest.raises(MapFormatError, match="the replay takes a laser on the robot's axis facing forward"):
        read_carmen_log(tmp_path / "side.log")


def test_replay_says_how_often_the_planner_turned_as_the_logs_robot_did_next(capsys):  # type: ignore[no-untyped-def]
    """The replay's checks passed any command inside the limits; nothing compared the commands
    with the logged motion (a CARMEN audit's finding). A measurement, not a check."""
    from navlearn.ros.replay import CarmenReplay

    replay = CarmenReplay(
        commands=np.array([[0.1, 0.2], [0.1, -0.2], [0.1, 0.0], [0.1, 0.3], [0.1, 0.05]]),
        cycle_s=np.zeros(5), scans=5, v_limits=(0.0, 0.22), w_max=2.84, skipped={}, invalid_ranges=0,
        logged_next_turns=np.array([0.5, 0.5, -0.4, np.nan, 0.02]),
    )  # fmt: skip
    assert replay.turn_agreement() == {"turn_scans": 3, "turn_agreement": pytest.approx(1 / 3)}
    assert main(["replay", str(INTEL), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["turn_scans"] == 428 and 0.8 < s["turn_agreement"] <= 1.0  # 88.6 % with the DWA
    assert main(["replay", str(INTEL)]) == 0
    assert "turned as the log's robot did next on 88.6% of the 428 scans it turned after" in capsys.readouterr().out


def test_a_backward_laser_is_refused_whatever_the_scan_count_and_a_flaser_logs_robotlaser1_lines_are_not_read(
    tmp_path: Path,
):
    """The mount's yaw was the median of wrapped angles: near +-pi an even count of scans gave 0,
    and a backward laser read as a forward one (a review's finding). A FLASER log that old code
    read was refused for a malformed ROBOTLASER1 line."""
    for count in (5, 6):
        lines = []
        for t in range(1, count + 1):
            turn = math.pi - 1e-9 if t % 2 else -math.pi + 1e-9  # rounding on both sides of +-pi
            lines.append(robot_laser(["1.0"], float(t), f"{t - 0.2} 2 {turn} {t} 2 0"))
        (tmp_path / "back.log").write_text("\n".join(lines) + "\n")
        with pytest.raises(MapFormatError, match="180.0 degrees turned"):
            read_carmen_log(tmp_path / "back.log")
    bad = "ROBOTLASER1 0 -1.5 3.1 0.1 5"
    both = [bad] + [flaser(["1", "1"], float(t)) for t in range(1, 4)] + [bad, robot_laser(["1"], 9.0)]
    (tmp_path / "both.log").write_text("\n".join(both) + "\n")
    log = read_carmen_log(tmp_path / "both.log")
    assert log.scan_type == "FLASER" and log.ranges.shape == (3, 2)
    (tmp_path / "only.log").write_text(bad + "\n" + robot_laser(["1"], 9.0) + "\n")
    with pytest.raises(MapFormatError, match="line 1 \\(ROBOTLASER1\\): expected at least 24 fields"):
        read_carmen_log(tmp_path / "only.log")
