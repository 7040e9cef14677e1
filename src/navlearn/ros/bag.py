"""ROS 2 bags (MCAP storage) of episodes, written and read with the `rosbags` library (pure Python,
no ROS installation), with ROS 2 Humble's standard message types from its typestore, so the bags
open in Foxglove and play into RViz2 with `ros2 bag play`. The metadata is rosbag2's format
version 8, whose QoS profiles (integer enums in a string) Humble's rosbag2 reads as well as newer
releases do.

Topics (bag time = simulated time, starting at 0):
- /map nav_msgs/msg/OccupancyGrid (the known map, once, transient-local like map_server's)
- /goal_pose geometry_msgs/msg/PoseStamped (the goal, once; RViz2's goal topic)
- /plan nav_msgs/msg/Path (the reference path at t = 0 and each re-plan at its cycle)
- /odom nav_msgs/msg/Odometry, /tf tf2_msgs/msg/TFMessage (map -> base_link), /scan
  sensor_msgs/msg/LaserScan (base_link) at every cycle, and the final state after the last command;
  the pose is what the navigator was given: under a realism profile other than ideal the
  localised odometry's estimate (as a robot's odometry and localiser publish it), the true pose
  then on /ground_truth nav_msgs/msg/Odometry (as Gazebo's p3d plugin gives it), the final state
  on it alone (the estimate after the last command is not recorded)
- /cmd_vel geometry_msgs/msg/Twist: the command chosen on that cycle's odometry and scan
- /navlearn/episode std_msgs/msg/String: JSON {scenario, controller, seed, robot, outcome, dt}
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navlearn.atomic import atomic_directory
from navlearn.control.base import Scan
from navlearn.errors import InputError, NavlearnError, first_line
from navlearn.maps import GridMap
from navlearn.ros import convert
from navlearn.ros.mcap_bounds import check_chunks
from navlearn.ros.ros2 import CMD_VEL, EPISODE, GOAL, MAP, MSGTYPES, ODOM, PLAN, SCAN, TF, Messages, ns_of
from navlearn.ros.ros2 import typestore as ros2_typestore
from navlearn.sim.episode import EpisodeRecord
from navlearn.sim.scenarios import Scenario

GROUND_TRUTH = "/ground_truth"
"""The true pose's topic in a bag of a run whose navigator was given an estimate."""


def write_episode_bag(
    path: str | Path, record: EpisodeRecord, scenario: Scenario, frame_id: str = "map", base_frame: str = "base_link"
) -> Path:
    """Write an episode run with `keep_scans` as a ROS 2 bag folder (MCAP) at `path` (which must
    not exist); written beside it and renamed when complete."""
    if record.scans is None or record.lidar is None:
        raise InputError("the episode has no scans: run it with run_episode(..., keep_scans=True)")
    typestore = ros2_typestore()
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer

    msgs = Messages(typestore, frame_id, base_frame)
    latched = Qos(
        QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
        QosTime(0, 0), QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False,
    )  # fmt: skip
    meta = {
        "scenario": record.scenario,
        "controller": record.controller,
        "seed": record.seed,
        "robot": scenario.robot,
        "outcome": record.outcome,
        "dt": record.dt,
    }
    angles = record.lidar.angles
    n = len(record.commands)
    estimated = len(record.estimates) == n > 0  # else the navigator was given the true pose
    topics = {**MSGTYPES, GROUND_TRUTH: MSGTYPES[ODOM]} if estimated else MSGTYPES
    with atomic_directory(path) as tmp, Writer(tmp, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {
            topic: writer.add_connection(
                topic, msgtype, typestore=typestore, offered_qos_profiles=[latched] if topic in (MAP, EPISODE) else []
            )
            for topic, msgtype in topics.items()
        }

        def write(topic: str, ns: int, msg: Any) -> None:
            writer.write(conns[topic], ns, typestore.serialize_cdr(msg, topics[topic]))

        write(EPISODE, 0, typestore.types["std_msgs/msg/String"](data=json.dumps(meta)))
        write(MAP, 0, msgs.grid(scenario.grid, 0))
        write(GOAL, 0, msgs.pose_stamped(record.goal[0], record.goal[1], 0))
        plans = dict(record.plans)
        for i in range(n + 1):
            ns = ns_of(i * record.dt)
            pose, velocity = (
                (record.poses[i], record.velocities[i]) if i < n else (record.final_pose, record.final_velocity)
            )
            if i in plans:
                write(PLAN, ns, msgs.path(plans[i], ns))
            if estimated:
                write(GROUND_TRUTH, ns, msgs.odometry(pose, velocity, ns))
                if i == n:
                    continue
                pose = record.estimates[i]
            write(TF, ns, msgs.tf(pose, ns))
            write(ODOM, ns, msgs.odometry(pose, velocity, ns))
            if i < n:
                write(SCAN, ns, msgs.scan(record.scans[i], angles, record.lidar, record.dt, ns))
                write(CMD_VEL, ns, msgs.twist(record.commands[i, 0], record.commands[i, 1]))
    return Path(path)


@dataclass
class BagEpisode:
    """What a bag holds, by topic, in bag time [s]."""

    meta: dict[str, Any] = field(default_factory=dict)
    grid: GridMap | None = None
    goal: NDArray[np.float64] | None = None
    plans: list[tuple[float, NDArray[np.float64]]] = field(default_factory=list)
    """(time [s], path (M, 2)) of each /plan message."""
    odom_times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    poses: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    velocities: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    scan_times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    scans: list[Scan] = field(default_factory=list)
    cmd_times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    commands: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))


def read_episode_bag(path: str | Path) -> BagEpisode:
    """Read a bag's map, goal, plans, odometry, scans and commands (any ROS 2 bag with these
    topics; missing topics stay empty)."""
    typestore = ros2_typestore()
    from rosbags.rosbag2 import Reader, ReaderError
    from rosbags.serde import SerdeError

    if not Path(path).is_dir():
        raise InputError(f"{path}: not a ROS 2 bag folder")
    if not (Path(path) / "metadata.yaml").is_file():
        raise InputError(f"{path}: not a ROS 2 bag folder (no metadata.yaml)")
    for mcap in sorted(Path(path).glob("*.mcap")):  # before the reader unpacks any chunk whole
        check_chunks(mcap)
    out = BagEpisode()
    odom_t, poses, vels, scan_t, cmd_t, cmds = [], [], [], [], [], []
    try:
        with Reader(path) as reader:
            wanted = [c for c in reader.connections if c.topic != TF and MSGTYPES.get(c.topic) == c.msgtype]
            for conn, ns, raw in reader.messages(connections=wanted):
                t = ns * 1e-9
                try:
                    msg = typestore.deserialize_cdr(raw, conn.msgtype)
                except (SerdeError, ValueError, OverflowError) as exc:
                    raise InputError(
                        f"{path}: the {conn.topic} message at {t:.3f} s cannot be read "
                        f"({type(exc).__name__}: {first_line(exc)})"
                    ) from None
                if conn.topic == ODOM:
                    pose, velocity = convert.odometry_from_msg(msg)
                    odom_t.append(t)
                    poses.append(pose)
                    vels.append(velocity)
                elif conn.topic == SCAN:
                    scan_t.append(t)
                    out.scans.append(convert.scan_from_msg(msg))
                elif conn.topic == CMD_VEL:
                    cmd_t.append(t)
                    cmds.append((msg.linear.x, msg.angular.z))
                elif conn.topic == PLAN:
                    out.plans.append((t, convert.path_from_msg(msg)))
                elif conn.topic == MAP:
                    out.grid = convert.grid_from_msg(msg, name=str(path))
                elif conn.topic == GOAL:
                    out.goal = np.array([msg.pose.position.x, msg.pose.position.y])
                elif conn.topic == EPISODE:
                    out.meta = _episode_meta(msg.data, f"{path}: the {EPISODE} message at {t:.3f} s")
    except NavlearnError:
        raise
    except (ReaderError, ValueError, OverflowError, RecursionError) as exc:  # rosbags' reader on a corrupt file
        raise InputError(f"{path}: cannot read the bag ({type(exc).__name__}: {first_line(exc)})") from None
    out.odom_times, out.poses, out.velocities = (
        np.array(odom_t),
        np.array(poses).reshape(-1, 3),
        np.array(vels).reshape(-1, 2),
    )
    out.scan_times, out.cmd_times, out.commands = np.array(scan_t), np.array(cmd_t), np.array(cmds).reshape(-1, 2)
    return out


def _episode_meta(text: str, where: str) -> dict[str, Any]:
    """The episode's JSON object; InputError naming `where` if the text is no JSON object."""
    try:
        meta = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{where} is not JSON ({first_line(exc)})") from None
    if not isinstance(meta, dict):
        raise InputError(f"{where} must be a JSON object, got {type(meta).__name__}")
    return meta
