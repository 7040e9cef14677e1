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
  sensor_msgs/msg/LaserScan (base_link) at every cycle, and the final state after the last command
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
from navlearn.errors import ConfigError, InputError
from navlearn.maps import GridMap
from navlearn.ros import convert
from navlearn.sim.episode import EpisodeRecord
from navlearn.sim.scenarios import Scenario

MAP, GOAL, PLAN, ODOM, TF, SCAN, CMD_VEL, EPISODE = (
    "/map",
    "/goal_pose",
    "/plan",
    "/odom",
    "/tf",
    "/scan",
    "/cmd_vel",
    "/navlearn/episode",
)
MSGTYPES = {
    MAP: "nav_msgs/msg/OccupancyGrid",
    GOAL: "geometry_msgs/msg/PoseStamped",
    PLAN: "nav_msgs/msg/Path",
    ODOM: "nav_msgs/msg/Odometry",
    TF: "tf2_msgs/msg/TFMessage",
    SCAN: "sensor_msgs/msg/LaserScan",
    CMD_VEL: "geometry_msgs/msg/Twist",
    EPISODE: "std_msgs/msg/String",
}


def _rosbags() -> Any:
    """The typestore of ROS 2 Humble (rosbags is an optional dependency)."""
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ConfigError("ROS 2 bags need the rosbags library: pip install 'navlearn[ros]'") from None
    return get_typestore(Stores.ROS2_HUMBLE)


class _Messages:
    """Builders of ROS 2 messages from the typestore's classes."""

    def __init__(self, typestore: Any, frame_id: str, base_frame: str) -> None:
        self.t = typestore.types
        self.frame_id, self.base_frame = frame_id, base_frame

    def time(self, ns: int) -> Any:
        return self.t["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def header(self, ns: int, frame_id: str | None = None) -> Any:
        return self.t["std_msgs/msg/Header"](stamp=self.time(ns), frame_id=frame_id or self.frame_id)

    def pose(self, x: float, y: float, yaw: float = 0.0) -> Any:
        qx, qy, qz, qw = convert.quaternion_from_yaw(yaw)
        return self.t["geometry_msgs/msg/Pose"](
            position=self.t["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0),
            orientation=self.t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
        )

    def vector(self, x: float, y: float = 0.0, z: float = 0.0) -> Any:
        return self.t["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def twist(self, v: float, w: float) -> Any:
        return self.t["geometry_msgs/msg/Twist"](linear=self.vector(v), angular=self.vector(0.0, 0.0, w))

    def grid(self, grid: GridMap, ns: int) -> Any:
        info = self.t["nav_msgs/msg/MapMetaData"](
            map_load_time=self.time(ns),
            resolution=float(grid.resolution),
            width=grid.shape[1],
            height=grid.shape[0],
            origin=self.pose(*grid.origin),
        )
        return self.t["nav_msgs/msg/OccupancyGrid"](header=self.header(ns), info=info, data=grid.data.ravel().copy())

    def pose_stamped(self, x: float, y: float, ns: int) -> Any:
        return self.t["geometry_msgs/msg/PoseStamped"](header=self.header(ns), pose=self.pose(x, y))

    def path(self, path: NDArray[np.float64], ns: int) -> Any:
        return self.t["nav_msgs/msg/Path"](header=self.header(ns), poses=[self.pose_stamped(x, y, ns) for x, y in path])

    def odometry(self, pose: NDArray[np.float64], velocity: NDArray[np.float64], ns: int) -> Any:
        t = self.t
        return t["nav_msgs/msg/Odometry"](
            header=self.header(ns),
            child_frame_id=self.base_frame,
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=self.pose(*pose), covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](
                twist=self.twist(velocity[0], velocity[1]), covariance=np.zeros(36)
            ),
        )

    def tf(self, pose: NDArray[np.float64], ns: int) -> Any:
        t = self.t
        p = self.pose(*pose)
        transform = t["geometry_msgs/msg/Transform"](
            translation=self.vector(p.position.x, p.position.y), rotation=p.orientation
        )
        stamped = t["geometry_msgs/msg/TransformStamped"](
            header=self.header(ns), child_frame_id=self.base_frame, transform=transform
        )
        return t["tf2_msgs/msg/TFMessage"](transforms=[stamped])

    def scan(self, ranges: NDArray[np.float64], angles: NDArray[np.float64], lidar: Any, dt: float, ns: int) -> Any:
        angle_min, angle_max, increment = convert.scan_geometry(angles)
        return self.t["sensor_msgs/msg/LaserScan"](
            header=self.header(ns, self.base_frame),
            angle_min=angle_min,
            angle_max=angle_max,
            angle_increment=increment,
            time_increment=0.0,
            scan_time=float(dt),
            range_min=float(lidar.range_min),
            range_max=float(lidar.range_max),
            ranges=np.asarray(ranges, dtype=np.float32),
            intensities=np.zeros(0, np.float32),
        )


def _ns(seconds: float) -> int:
    return int(round(seconds * 1e9))


def write_episode_bag(
    path: str | Path, record: EpisodeRecord, scenario: Scenario, frame_id: str = "map", base_frame: str = "base_link"
) -> Path:
    """Write an episode run with `keep_scans` as a ROS 2 bag folder (MCAP) at `path` (which must
    not exist); written beside it and renamed when complete."""
    if record.scans is None or record.lidar is None:
        raise InputError("the episode has no scans: run it with run_episode(..., keep_scans=True)")
    typestore = _rosbags()
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer

    msgs = _Messages(typestore, frame_id, base_frame)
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
    with atomic_directory(path) as tmp, Writer(tmp, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {
            topic: writer.add_connection(
                topic, msgtype, typestore=typestore, offered_qos_profiles=[latched] if topic in (MAP, EPISODE) else []
            )
            for topic, msgtype in MSGTYPES.items()
        }

        def write(topic: str, ns: int, msg: Any) -> None:
            writer.write(conns[topic], ns, typestore.serialize_cdr(msg, MSGTYPES[topic]))

        write(EPISODE, 0, typestore.types["std_msgs/msg/String"](data=json.dumps(meta)))
        write(MAP, 0, msgs.grid(scenario.grid, 0))
        write(GOAL, 0, msgs.pose_stamped(record.goal[0], record.goal[1], 0))
        plans = dict(record.plans)
        for i in range(n + 1):
            ns = _ns(i * record.dt)
            pose, velocity = (
                (record.poses[i], record.velocities[i]) if i < n else (record.final_pose, record.final_velocity)
            )
            if i in plans:
                write(PLAN, ns, msgs.path(plans[i], ns))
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
    typestore = _rosbags()
    from rosbags.rosbag2 import Reader, ReaderError

    if not Path(path).is_dir():
        raise InputError(f"{path}: not a ROS 2 bag folder")
    out = BagEpisode()
    odom_t, poses, vels, scan_t, cmd_t, cmds = [], [], [], [], [], []
    try:
        with Reader(path) as reader:
            wanted = [c for c in reader.connections if c.topic in MSGTYPES and c.msgtype == MSGTYPES[c.topic]]
            for conn, ns, raw in reader.messages(connections=wanted):
                msg = typestore.deserialize_cdr(raw, conn.msgtype)
                t = ns * 1e-9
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
                    out.meta = json.loads(msg.data)
    except ReaderError as exc:
        raise InputError(f"{path}: cannot read the bag ({type(exc).__name__}: {exc})") from None
    out.odom_times, out.poses, out.velocities = (
        np.array(odom_t),
        np.array(poses).reshape(-1, 3),
        np.array(vels).reshape(-1, 2),
    )
    out.scan_times, out.cmd_times, out.commands = np.array(scan_t), np.array(cmd_t), np.array(cmds).reshape(-1, 2)
    return out
