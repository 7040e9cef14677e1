"""ROS 2 bags (MCAP) of episodes: round trip, replay, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.control.dwa import DWAConfig
from navlearn.errors import InputError
from navlearn.navigation import NavigatorConfig
from navlearn.sim.episode import EpisodeConfig, run_episode
from navlearn.sim.scenarios import load_scenario
from tests.ros.conftest import require


@pytest.fixture(scope="module")
def episode():
    require("rosbags")
    scenario = load_scenario("static")
    return scenario, run_episode(scenario, seed=3, keep_scans=True)


@pytest.fixture(scope="module")
def bag(episode, tmp_path_factory):
    from navlearn.ros.bag import write_episode_bag

    scenario, record = episode
    return write_episode_bag(tmp_path_factory.mktemp("bags") / "static", record, scenario)


def test_the_bag_is_an_mcap_rosbag2_with_standard_types(bag):
    from rosbags.rosbag2 import Reader

    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "static.mcap"]
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert types == {
        "/map": "nav_msgs/msg/OccupancyGrid",
        "/goal_pose": "geometry_msgs/msg/PoseStamped",
        "/plan": "nav_msgs/msg/Path",
        "/odom": "nav_msgs/msg/Odometry",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/scan": "sensor_msgs/msg/LaserScan",
        "/cmd_vel": "geometry_msgs/msg/Twist",
        "/navlearn/episode": "std_msgs/msg/String",
    }
    assert counts["/odom"] == counts["/tf"] == counts["/scan"] + 1 == counts["/cmd_vel"] + 1
    assert counts["/map"] == counts["/goal_pose"] == 1


def test_round_trip_gives_the_same_poses_scans_and_commands(episode, bag):
    from navlearn.ros.bag import read_episode_bag

    scenario, record = episode
    back = read_episode_bag(bag)
    n = len(record.commands)
    assert n > 100 and record.outcome == "success"
    assert np.allclose(back.poses, np.vstack([record.poses, record.final_pose]), atol=1e-12, rtol=0)
    assert np.array_equal(back.velocities, np.vstack([record.velocities, record.final_velocity]))
    assert np.array_equal(back.commands, record.commands)
    assert np.allclose(back.odom_times, np.arange(n + 1) * record.dt) and np.allclose(back.cmd_times, record.times)
    ranges = np.array([s.ranges for s in back.scans])
    assert ranges.shape == record.scans.shape
    assert np.array_equal(np.isinf(ranges), np.isinf(record.scans))
    hit = np.isfinite(record.scans)
    assert np.array_equal(ranges[hit], record.scans[hit].astype(np.float32).astype(np.float64))
    assert np.allclose(back.scans[0].angles, record.lidar.angles)
    assert np.array_equal(back.grid.data, scenario.grid.data) and back.grid.origin == scenario.grid.origin
    assert np.array_equal(back.goal, record.goal)
    assert len(back.plans) == len(record.plans) > 1  # the reference path and the re-plans
    for (t, path), (i, original) in zip(back.plans, record.plans, strict=True):
        assert np.isclose(t, i * record.dt) and np.array_equal(path, original)
    assert back.meta == {
        "scenario": "static",
        "controller": "dwa",
        "seed": 3,
        "robot": "turtlebot3_burger",
        "outcome": "success",
        "dt": 0.1,
    }


def test_replay_reproduces_the_recorded_commands_and_tells_a_different_planner(bag, tmp_path):
    from navlearn.ros.replay import replay_bag

    same = replay_bag(bag).summary()
    assert same["commands"] > 100 and same["match_rate"] == 1.0 and same["max_dv"] < 1e-9 and same["max_dw"] < 1e-9
    other = replay_bag(
        bag, dwa_config=DWAConfig(critic_settings={"speed": {"weight": 0.0}, "path": {"weight": 2.0}})
    ).summary()
    assert other["commands"] == same["commands"] and other["match_rate"] < 0.9 and other["rmse_w"] > 0.01


def test_writing_needs_scans_and_a_new_folder(episode, bag, tmp_path):
    from navlearn.ros.bag import write_episode_bag

    scenario, record = episode
    with pytest.raises(InputError, match="keep_scans"):
        write_episode_bag(
            tmp_path / "b",
            run_episode(scenario, seed=0, config=EpisodeConfig(NavigatorConfig(replan_period=0.0))),
            scenario,
        )
    with pytest.raises(FileExistsError):
        write_episode_bag(bag, record, scenario)
    assert list(bag.parent.iterdir()) == [bag]  # nothing left beside it


def _copy_with(bag, tmp_path, name, edit):
    """A copy of `bag` named `name` whose .mcap bytes went through `edit`."""
    import shutil

    copy = tmp_path / name
    shutil.copytree(bag, copy)
    (mcap,) = copy.glob("*.mcap")
    mcap.write_bytes(bytes(edit(bytearray(mcap.read_bytes()))))
    return copy


def test_a_corrupt_bag_is_one_line_naming_it(bag, tmp_path):
    import random

    from navlearn.ros.bag import read_episode_bag

    broken_yaml = _copy_with(bag, tmp_path, "yaml", lambda data: data)
    (broken_yaml / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  version: [unclosed\n")
    with pytest.raises(InputError, match="yaml: cannot read the bag") as info:
        read_episode_bag(broken_yaml)
    assert len(str(info.value).splitlines()) == 1

    def not_json(data):
        at = data.index(b'{"scenario"')
        data[at] = ord("x")
        return data

    with pytest.raises(InputError, match=r"not_json: the /navlearn/episode message at [0-9.]+ s is not JSON"):
        read_episode_bag(_copy_with(bag, tmp_path, "not_json", not_json))

    rng = random.Random(0)  # bytes overwritten at random: garbled records, indices and messages

    def garble(data):
        for _ in range(rng.choice([1, 4, 20])):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return data

    failed = 0
    for trial in range(40):
        try:
            read_episode_bag(_copy_with(bag, tmp_path, f"garbled{trial}", garble))
        except InputError as exc:
            assert f"garbled{trial}: " in str(exc) and len(str(exc).splitlines()) == 1
            failed += 1
    assert failed > 0


def test_cli_simulate_bag_then_replay(tmp_path, capsys):
    require("rosbags")
    out = tmp_path / "ep"
    assert main(["simulate", "--scenario", "static", "--seed", "1", "--bag", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["bag"] == str(out) and (out / "metadata.yaml").is_file()
    assert main(["replay", str(out), "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)
    assert replay["match_rate"] == 1.0 and replay["commands"] == round(summary["time_s"] / 0.1)
    assert main(["replay", str(out)]) == 0
    said = capsys.readouterr()
    assert "100.0% the recorded command (within 0.001 m/s and 0.001 rad/s)" in said.out and not said.err
    assert main(["replay", str(out), "--robot", "jackal", "--json"]) == 0  # allowed, but said
    assert "the bag was recorded with turtlebot3_burger, replayed with jackal" in capsys.readouterr().err
    assert main(["simulate", "--scenario", "static", "--bag", str(out)]) == 2
    assert capsys.readouterr().err.strip() == f"navlearn: error: --bag {out} already exists"
    assert main(["replay", str(tmp_path / "missing")]) == 2
    assert capsys.readouterr().err.strip().endswith("missing: no such bag folder or log file")
    assert main(["replay", str(out), "--lookahead", "5"]) == 2  # it would be ignored
    assert "--lookahead is for CARMEN logs" in capsys.readouterr().err


def test_a_bag_is_replayed_with_the_planner_it_recorded(tmp_path, capsys):
    """`replay` of a PPO run's bag replayed dwa: a 65 % match that looked like a fault (a
    fresh-user audit's finding)."""
    require("rosbags")
    out = tmp_path / "ep"
    assert main(["simulate", "--scenario", "static", "--controller", "teacher", "--bag", str(out)]) == 0
    capsys.readouterr()
    assert main(["replay", str(out)]) == 0
    said = capsys.readouterr().out
    assert "replayed with teacher: 100.0% the recorded command" in said
    assert main(["replay", str(out), "--local-planner", "dwa", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["match_rate"] < 1.0


def test_a_realistic_run_replays_on_the_estimates_its_navigator_had(tmp_path):
    """Under the realistic profile the navigator plans on the localised odometry: /odom carries
    that estimate (so the replay agrees), /ground_truth the true pose."""
    require("rosbags")
    from navlearn.ros.bag import GROUND_TRUTH, read_episode_bag, write_episode_bag
    from navlearn.ros.replay import replay_bag
    from navlearn.sim.realism import realism_profile

    scenario = load_scenario("static")
    record = run_episode(scenario, controller="teacher", seed=0, keep_scans=True, realism=realism_profile("realistic"))
    assert np.abs(record.estimates - record.poses).max() > 0.01
    path = write_episode_bag(tmp_path / "realistic", record, scenario)
    episode = read_episode_bag(path)
    assert np.allclose(episode.poses[:, :2], record.estimates[:, :2])  # the final state on /ground_truth only
    assert replay_bag(path, local_planner="teacher").summary()["match_rate"] == 1.0
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        truth = [c for c in reader.connections if c.topic == GROUND_TRUTH]
        assert truth and sum(1 for _ in reader.messages(connections=truth)) == len(record.commands) + 1


def test_cli_evaluate_writes_a_bag_per_run(tmp_path, capsys):
    require("rosbags")
    from navlearn.ros.bag import read_episode_bag

    bags = tmp_path / "bags"
    args = ["evaluate", "local", "--suite", "static", "--runs", "2", "--out", str(tmp_path / "eval"), "--json"]
    assert main([*args, "--bags", str(bags)]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in bags.iterdir())
    assert [n.rsplit("_", 1)[0] for n in names] == ["dwa_static_0", "dwa_static_1"]  # and the runs' fingerprint
    runs = [json.loads(line) for line in (tmp_path / "eval" / "runs.jsonl").read_text().splitlines()]
    for run in runs:
        episode = read_episode_bag(run["bag"])
        assert episode.meta["seed"] == run["seed"] and episode.meta["outcome"] == run["outcome"]
        assert np.allclose(episode.poses, run["trajectory"]["poses"], atol=1e-5)
    other = ["evaluate", "local", "--suite", "static", "--runs", "2", "--out", str(tmp_path / "e2"), "--json"]
    assert main([*other, "--bags", str(bags), "--realism", "realistic"]) == 0  # overwrote the ideal runs' bags
    capsys.readouterr()
    assert len(list(bags.iterdir())) == 4 and set(names) < {p.name for p in bags.iterdir()}


def test_a_bag_whose_chunks_unpack_past_the_bound_is_refused_before_the_reader_unpacks_them(tmp_path, capsys):
    """rosbags unpacks a chunk whole whatever it declares (a crafted 66 KB bag took 4.4 GB):
    `navlearn.ros.mcap_bounds` unpacks each first, with a cap, and reads the declared size too."""
    require("rosbags")
    from navlearn.ros import mcap_bounds

    out = tmp_path / "ep"
    assert main(["simulate", "--scenario", "static", "--bag", str(out), "--json"]) == 0
    capsys.readouterr()
    (mcap,) = out.glob("*.mcap")
    mcap_bounds.check_chunks(mcap)  # navlearn's own bag passes
    with pytest.raises(InputError, match="a chunk unpacks to over"):
        mcap_bounds.check_chunks(mcap, limit=1000)  # its chunks declare more: refused by the declaration
    data = bytearray(mcap.read_bytes())
    at = len(mcap_bounds.MAGIC)
    while data[at] != mcap_bounds.CHUNK:  # to the first chunk record: opcode, length, content
        at += 9 + int.from_bytes(data[at + 1 : at + 9], "little")
    data[at + 9 + 16 : at + 9 + 24] = (10).to_bytes(8, "little")  # it now claims 10 bytes unpacked
    mcap.write_bytes(bytes(data))
    with pytest.raises(InputError, match="a chunk unpacks to over"):
        mcap_bounds.check_chunks(mcap, limit=1000)  # refused by what it unpacks to
    from backports import zstd  # rosbags' own zstd (compression.zstd from Python 3.14)

    packed = zstd.compress(bytes(100_000))  # as a crafted bag's chunk: 100 kB of zeros in a few bytes
    u64 = lambda n: n.to_bytes(8, "little")  # noqa: E731
    chunk = u64(0) + u64(1) + u64(10) + bytes(4) + (4).to_bytes(4, "little") + b"zstd" + u64(len(packed)) + packed
    crafted = tmp_path / "crafted.mcap"
    crafted.write_bytes(mcap_bounds.MAGIC + bytes([mcap_bounds.CHUNK]) + u64(len(chunk)) + chunk)
    mcap_bounds.check_chunks(crafted, limit=200_000)
    with pytest.raises(InputError, match="a chunk unpacks to over"):
        mcap_bounds.check_chunks(crafted, limit=50_000)  # it claims 10 bytes, it unpacks to 100 kB


def test_a_barn_runs_bag_ends_where_barn_ends_the_run(tmp_path, capsys, external_data):  # type: ignore[no-untyped-def]
    """At its first state within 1 m of the goal, as its runs.jsonl row: the bag held the
    simulated episode to the local planner's 0.15 m (40 commands more on world 3)."""
    require("rosbags")
    from navlearn.ros.bag import read_episode_bag

    barn = ["--suite", "barn", "--barn-dir", str(external_data / "barn"), "--worlds", "3", "--runs", "1"]
    args = ["evaluate", "local", *barn, "--out", str(tmp_path / "eval"), "--json", "--bags", str(tmp_path / "bags")]
    assert main(args) == 0
    capsys.readouterr()
    (run,) = [json.loads(line) for line in (tmp_path / "eval" / "runs.jsonl").read_text().splitlines()]
    episode = read_episode_bag(run["bag"])
    assert episode.meta["outcome"] == run["outcome"] == "success"
    assert np.allclose(episode.poses, run["trajectory"]["poses"], atol=1e-5)
