"""The live view (`navlearn.ros.live`) with a real Foxglove WebSocket client: advertised channels
and schemas, subscription, one decoded message of every channel; the CLI's --live; the layout."""

from __future__ import annotations

import asyncio
import base64
import json
import logging
import struct
import sys
import threading
import time
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.errors import InputError
from navlearn.sim.episode import run_episode
from navlearn.sim.scenarios import load_scenario
from tests.ros.conftest import free_port, require

SUBPROTOCOL = "foxglove.sdk.v1"
"""What foxglove-sdk's server speaks (its predecessor was foxglove.websocket.v1)."""
MESSAGE_DATA = 1
"""Opcode of a binary message-data frame: opcode, subscription id (u32), log time (u64), payload."""


@pytest.fixture(scope="module")
def live_module() -> Any:
    require("rosbags")
    require("foxglove")
    from navlearn.ros import live

    return live


def tiny_scenario():
    """The static scenario cut to five control cycles."""
    return replace(load_scenario("static"), time_limit=0.5)


async def _collect(port: int, timeout: float, until_closed: bool) -> tuple[dict[str, dict], dict[str, list[bytes]]]:
    """Connect, take the advertised channels, subscribe to all and return (channels by topic, the
    payloads by topic) once every channel sent one, or, `until_closed`, once the server closed."""
    websockets = require("websockets")
    url = f"ws://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout
    while True:  # the server may still be starting
        try:
            ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], proxy=None, max_size=None)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)
    async with ws:
        assert ws.subprotocol == SUBPROTOCOL
        channels: dict[int, dict] = {}
        while True:
            msg = json.loads(await asyncio.wait_for(ws.recv(), timeout))
            if msg["op"] == "advertise":
                channels.update({c["id"]: c for c in msg["channels"]})
                break
        subs = [{"id": i, "channelId": cid} for i, cid in enumerate(channels)]
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        topic_of = {s["id"]: channels[s["channelId"]]["topic"] for s in subs}
        got: dict[str, list[bytes]] = {}
        deadline = time.monotonic() + 3 * timeout  # a channel that never sends fails, not hangs, the test
        while until_closed or len(got) < len(channels):
            missing = sorted({c["topic"] for c in channels.values()} - set(got))
            assert time.monotonic() < deadline, f"no message on {missing} in {3 * timeout:g} s"
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout)
            except websockets.ConnectionClosed:
                break
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                (sub,) = struct.unpack_from("<I", frame, 1)
                got.setdefault(topic_of[sub], []).append(frame[13:])
    return {c["topic"]: c for c in channels.values()}, got


def collect(
    port: int, until_closed: bool = False, timeout: float = 20.0
) -> tuple[dict[str, dict], dict[str, list[bytes]]]:
    return asyncio.run(_collect(port, timeout, until_closed))


def decode(channel: dict, payload: bytes) -> Any:
    """A message by its channel's encoding: CDR with the ROS 2 typestore, protobuf with the
    descriptors the channel advertised."""
    if channel["encoding"] == "cdr":
        from navlearn.ros.ros2 import typestore

        return typestore().deserialize_cdr(payload, channel["schemaName"])
    assert channel["encoding"] == "protobuf"
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for proto in descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"])).file:
        pool.Add(proto)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"])).FromString(payload)


def stream_in_thread(live: Any, scenario: Any, **kwargs: Any) -> tuple[threading.Thread, dict[str, Any]]:
    """Run one episode streamed to `live` once a client subscribed, in a thread."""
    out: dict[str, Any] = {}

    def run() -> None:
        assert live.wait_for_client(timeout=20)
        out["record"] = run_episode(scenario, seed=0, **live.episode_hooks({"controller": "dwa", "seed": 0}), **kwargs)
        live.show_end(out["record"])

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, out


def test_a_client_gets_every_channel_with_its_schema_and_decodes_one_message_of_each(live_module):
    from navlearn.ros import ros2

    scenario = tiny_scenario()
    with live_module.LiveView(port=0) as live:
        thread, out = stream_in_thread(live, scenario)
        channels, first = collect(live.port)
        thread.join(20)
    assert set(channels) == set(live_module.ROS_TOPICS) | set(live_module.SCENE_TOPICS)
    for topic, msgtype in live_module.ROS_TOPICS.items():
        ch = channels[topic]
        assert (ch["encoding"], ch["schemaEncoding"], ch["schemaName"]) == ("cdr", "ros2msg", msgtype)
        assert ch["schema"] == ros2.typestore().generate_msgdef(msgtype, ros_version=2)[0]
    for topic in live_module.SCENE_TOPICS:
        assert (channels[topic]["encoding"], channels[topic]["schemaName"]) == ("protobuf", "foxglove.SceneUpdate")
    msgs = {topic: decode(channels[topic], payloads[0]) for topic, payloads in first.items()}
    grid = scenario.grid
    assert (msgs["/map"].info.height, msgs["/map"].info.width) == grid.shape
    np.testing.assert_array_equal(np.asarray(msgs["/map"].data).reshape(grid.shape), grid.data)
    costmap = np.asarray(msgs["/global_costmap/costmap"].data)
    assert costmap.size == grid.data.size and costmap.max() == 100 and 0 < np.mean(costmap > 0) < 1
    np.testing.assert_allclose([msgs["/goal_pose"].pose.position.x, msgs["/goal_pose"].pose.position.y], scenario.goal)
    assert len(msgs["/plan"].poses) > 2
    transform = msgs["/tf"].transforms[0]
    assert (transform.header.frame_id, transform.child_frame_id) == ("map", "base_link")
    assert (
        np.hypot(
            transform.transform.translation.x - scenario.start[0], transform.transform.translation.y - scenario.start[1]
        )
        < 0.5
    )
    assert msgs["/odom"].child_frame_id == "base_link"
    assert msgs["/scan"].header.frame_id == "base_link" and len(msgs["/scan"].ranges) > 100
    assert np.isfinite([msgs["/cmd_vel"].linear.x, msgs["/cmd_vel"].angular.z]).all()
    assert json.loads(msgs["/navlearn/episode"].data)["scenario"] == scenario.name
    (robot,) = msgs["/navlearn/footprint"].entities
    assert robot.frame_id == "base_link" and robot.cylinders[0].size.x == pytest.approx(2 * 0.105)
    (candidates,) = msgs["/navlearn/candidates"].entities
    assert candidates.frame_id == "map" and len(candidates.lines) == 63
    widths = sorted({line.thickness for line in candidates.lines})
    assert widths == pytest.approx([0.01, 0.03])  # the chosen one is highlighted
    assert sum(line.thickness > 0.02 for line in candidates.lines) == 1
    assert len({(line.color.r, line.color.g) for line in candidates.lines}) > 3  # coloured by cost


def test_streaming_does_not_change_the_episode(live_module):
    scenario = tiny_scenario()
    with live_module.LiveView(port=0) as live:
        thread, out = stream_in_thread(live, scenario)
        collect(live.port)
        thread.join(20)
    plain = run_episode(scenario, seed=0)
    np.testing.assert_array_equal(out["record"].poses, plain.poses)
    np.testing.assert_array_equal(out["record"].commands, plain.commands)


def test_candidate_colours_run_from_green_to_red_by_cost(live_module):
    from navlearn.control.dwa import DWACycle

    k = 4
    cycle = DWACycle(
        commands=np.zeros((k, 2)),
        trajectories=np.zeros((k, 3, 3)),
        raw=np.zeros((k, 4)),
        normalised=np.zeros((k, 4)),
        total=np.zeros(k),
        score=np.array([0.0, 1.0, 2.0, 9.0]),
        observed=(0, 1, 2, 3),
        valid=np.array([True, True, True, False]),
        min_clearance=np.ones(k),
        target=np.zeros(2),
    )
    rgba = live_module.candidate_colours(cycle)
    np.testing.assert_allclose(rgba[:3, :2], [[0, 1], [0.5, 0.5], [1, 0]])
    assert rgba[3, 0] == rgba[3, 1] == rgba[3, 2] and rgba[3, 3] < 0.5  # invalid: grey


def test_nav2_costs_become_the_occupancy_values_nav2_publishes(live_module):
    from navlearn.maps import Costmap

    costmap = Costmap(np.array([[0, 1, 128, 252, 253, 254, 255]], np.uint8), 0.05)
    assert live_module.costmap_grid(costmap).data.tolist() == [[0, 1, 50, 98, 99, 100, -1]]  # 1 + 97 (c - 1) // 251


def test_a_port_in_use_is_a_one_line_input_error(live_module):
    with (
        live_module.LiveView(port=0) as live,
        pytest.raises(InputError, match=f"cannot serve on 127.0.0.1:{live.port}"),
    ):
        live_module.LiveView(port=live.port)


def test_speed_paces_the_episode_to_real_time(live_module):
    scenario = tiny_scenario()
    with live_module.LiveView(port=0, speed=2.0) as live:
        live.wait_for_client = lambda timeout=None: True  # no client: time the pacing alone
        t0 = time.monotonic()
        thread, _ = stream_in_thread(live, scenario)
        thread.join(20)
    assert time.monotonic() - t0 >= 0.25  # 0.5 s of simulated time at 2x real time


def run_cli_with_a_client(args: list[str]) -> tuple[int, dict[str, dict], dict[str, list[bytes]]]:
    """`navlearn ARGS --live --live-port P` in a thread, and a client that watches until the end."""
    port, codes = free_port(), []
    argv = [*args, "--live", "--live-port", str(port)]
    thread = threading.Thread(target=lambda: codes.append(main(argv)), daemon=True)
    thread.start()
    channels, got = collect(port, until_closed=True)
    thread.join(60)
    return codes[0], channels, got


def test_simulate_live_streams_the_episode_to_a_client(live_module, capfd, caplog):
    code, channels, got = run_cli_with_a_client(["simulate", "--scenario", "static", "--json"])
    out, err = capfd.readouterr()
    assert code == 0 and json.loads(out)["outcome"] == "success"
    assert "live view on ws://127.0.0.1:" in err and "navlearn_layout.json" in err
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []  # the SDK logs there
    assert set(got) == set(channels)
    cycles = len(got["/cmd_vel"])
    assert len(got["/tf"]) == len(got["/scan"]) + 1 == cycles + 1  # and the state after the last command
    last = json.loads(decode(channels["/navlearn/episode"], got["/navlearn/episode"][-1]).data)
    assert last == {"controller": "dwa", "seed": 0, "scenario": "static", "robot": "turtlebot3_burger", "dt": 0.1,
                    "outcome": "success"}  # fmt: skip


def test_evaluate_live_streams_each_run_in_turn(live_module, tmp_path, capsys):
    args = ["evaluate", "local", "--suite", "static", "--runs", "2", "--workers", "2", "--out", str(tmp_path), "--json"]
    code, channels, got = run_cli_with_a_client(args)
    assert code == 0
    episodes = [json.loads(decode(channels["/navlearn/episode"], p).data) for p in got["/navlearn/episode"]]
    ends = [(e["seed"], e["outcome"]) for e in episodes if "outcome" in e]
    assert ends == [(0, "success"), (1, "success")]
    assert "one at a time in this process" in capsys.readouterr().err


def test_the_shipped_layout_shows_every_live_topic_and_the_bag_has_no_other(live_module):
    from navlearn.ros import ros2

    layout = json.loads(live_module.LAYOUT.read_text())
    shown = set(layout["configById"]["3D!navlearn"]["topics"])
    live_topics = set(live_module.ROS_TOPICS) | set(live_module.SCENE_TOPICS)
    assert shown <= live_topics
    assert live_topics - shown == {"/tf", "/cmd_vel", "/navlearn/episode"}  # tf is the frames; the others are plotted
    paths = [p["value"] for p in layout["configById"]["Plot!navlearn"]["paths"]]
    assert {p.split(".")[0] for p in paths} <= live_topics
    assert set(ros2.MSGTYPES) <= live_topics  # a bag's topics are all live topics, of the same types


@pytest.mark.ros
def test_ros_sim_live_streams_the_sim_and_relays_the_navigators_plan_and_candidates(live_module, launch):
    require("rospy")
    port = free_port()
    launch("sim", "--scenario", "static", "--speed", "5", "--send-goal", "--live", "--live-port", str(port))
    launch("navigate")
    # its server opens once the sim's process has started: up to 60 s, as for the other nodes
    channels, got = collect(port, timeout=60.0)
    msgs = {topic: decode(channels[topic], payloads[-1]) for topic, payloads in got.items()}
    assert len(msgs["/plan"].poses) > 2 and len(msgs["/scan"].ranges) > 100
    assert json.loads(msgs["/navlearn/episode"].data)["source"] == "navlearn_sim"
    (entity,) = msgs["/navlearn/candidates"].entities
    valid = max(entity.lines, key=lambda line: len(line.points))  # the valid rollouts' line list
    assert len(valid.colors) == len(valid.points) and len({(c.r, c.g) for c in valid.colors}) > 3  # by cost


def test_without_foxglove_sdk_live_is_one_line_naming_the_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "foxglove", None)  # import foxglove raises ImportError
    assert main(["simulate", "--scenario", "static", "--live"]) == 2
    err = capsys.readouterr().err
    assert err == "navlearn: error: --live needs the foxglove-sdk package: pip install 'navlearn[live]'\n"
