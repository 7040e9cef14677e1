"""Conversions between ROS messages and navlearn's arrays.

The readers take any object with the standard message fields, so they serve ROS 1 (rospy) messages
and ROS 2 messages (the `rosbags` typestore's classes) alike; nothing here imports rospy.
Conventions: `nav_msgs/OccupancyGrid` data is row-major from the map origin with 0 free, 100
occupied and -1 unknown, as `GridMap.data`; a LaserScan's beam i points at angle_min + i *
angle_increment from the sensor's heading, and a range outside [range_min, range_max] is no
return (inf) except -inf, which REP 117 defines as "too close" and which reads range_min; NaN, REP
117's invalid reading, stays NaN (no return too, but a scan of nothing else is refused by the
navigator: a blind lidar is no clear view).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from navlearn.control.base import Scan
from navlearn.errors import InputError
from navlearn.maps import GridMap


def yaw_from_quaternion(q: Any) -> float:
    """Yaw [rad] of a quaternion (x, y, z, w fields) about +z."""
    return float(np.arctan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z)))


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by yaw [rad] about +z."""
    return (0.0, 0.0, float(np.sin(yaw / 2.0)), float(np.cos(yaw / 2.0)))


def pose2d(pose: Any) -> NDArray[np.float64]:
    """(x, y, yaw) of a geometry_msgs/Pose."""
    return np.array([pose.position.x, pose.position.y, yaw_from_quaternion(pose.orientation)])


def pose_from_transform(transform: Any) -> NDArray[np.float64]:
    """(x, y, yaw) of a geometry_msgs/Transform (the child frame's pose in the parent frame)."""
    t = transform.translation
    return np.array([t.x, t.y, yaw_from_quaternion(transform.rotation)])


def grid_from_msg(msg: Any, name: str = "map") -> GridMap:
    """nav_msgs/OccupancyGrid -> GridMap (same rows, values and origin; the origin's yaw kept)."""
    info = msg.info
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != info.width * info.height:
        raise InputError(f"OccupancyGrid has {data.size} cells, but width x height is {info.width} x {info.height}")
    return GridMap(data.reshape(info.height, info.width), float(info.resolution), tuple(pose2d(info.origin)), name)


def odometry_from_msg(msg: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """nav_msgs/Odometry -> (pose (x, y, yaw), velocity (v, w)); the twist is in the child
    (robot) frame, so v is twist.linear.x and w twist.angular.z."""
    twist = msg.twist.twist
    return pose2d(msg.pose.pose), np.array([twist.linear.x, twist.angular.z], dtype=np.float64)


def scan_from_msg(msg: Any) -> Scan:
    """sensor_msgs/LaserScan -> Scan (no-return conventions in the module docstring)."""
    raw = np.asarray(msg.ranges, dtype=np.float64)
    ranges = raw.copy()
    ranges[~((raw >= msg.range_min) & (raw <= msg.range_max) | np.isnan(raw))] = np.inf
    ranges[raw == -np.inf] = msg.range_min
    angles = msg.angle_min + msg.angle_increment * np.arange(len(raw), dtype=np.float64)
    return Scan(ranges, angles, float(msg.range_max))


def rotation_matrix(q: Any) -> NDArray[np.float64]:
    """The 3 x 3 rotation of a quaternion (x, y, z, w fields; normalised: scipy's)."""
    from scipy.spatial.transform import Rotation

    try:
        return np.asarray(Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix(), dtype=np.float64)
    except ValueError:  # scipy: "Found zero norm quaternions"
        raise InputError("a transform's rotation is the zero quaternion") from None


def scan_in_frame(scan: Scan, transform: Any) -> Scan:
    """`scan`, taken in a sensor frame, as seen from the origin of the frame `transform`
    (geometry_msgs/Transform: the sensor's pose in that frame, e.g. base_link <- laser) places it
    in: each return moved through the mount (offset, yaw, an upside-down laser's roll) onto that
    frame's x-y plane, its range and angle measured from the origin; a beam without a return keeps
    its direction. range_max grows by the mount's offset (no return lies farther)."""
    rotation = rotation_matrix(transform.rotation)
    t = np.array([transform.translation.x, transform.translation.y], dtype=np.float64)
    ranges, angles = scan.arrays()
    direction = rotation[:2, :2] @ np.stack([np.cos(angles), np.sin(angles)])  # (2, B) on the plane
    hit = np.isfinite(ranges)
    points = t[:, None] + np.where(hit, ranges, 0.0) * direction
    out_ranges = np.where(hit, np.hypot(*points), ranges)
    out_angles = np.where(hit, np.arctan2(points[1], points[0]), np.arctan2(direction[1], direction[0]))
    return Scan(out_ranges, out_angles, float(scan.range_max + np.hypot(*t)))


def point_in_frame(point: NDArray[np.float64], transform: Any) -> NDArray[np.float64]:
    """The (x, y) [m] of a point (x, y, z) [m] of a child frame in the parent frame that
    `transform` (geometry_msgs/Transform: the child's pose in the parent) places it in."""
    t = transform.translation
    moved = rotation_matrix(transform.rotation) @ np.asarray(point, dtype=np.float64) + (t.x, t.y, t.z)
    return moved[:2]


def path_from_msg(msg: Any) -> NDArray[np.float64]:
    """nav_msgs/Path -> (N, 2) xy [m]."""
    return np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses], dtype=np.float64).reshape(-1, 2)


def scan_geometry(angles: NDArray[np.float64]) -> tuple[float, float, float]:
    """(angle_min, angle_max, angle_increment) [rad] of evenly spaced beam angles (B,)."""
    a = np.asarray(angles, dtype=np.float64)
    if a.size == 0:
        raise InputError("a scan needs at least one beam")
    increment = float(a[1] - a[0]) if a.size > 1 else 0.0
    if a.size > 2 and not np.allclose(np.diff(a), increment, atol=1e-9):
        raise InputError("LaserScan beams must be evenly spaced")
    return float(a[0]), float(a[-1]), increment


def candidate_segments(trajectories: NDArray[np.float64], mask: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Line segments (M, 2, 2) xy [m] along the rollouts (K, T, 3) selected by `mask` (K,), for
    an RViz LINE_LIST marker."""
    xy = trajectories[mask][:, :, :2]
    return np.stack([xy[:, :-1], xy[:, 1:]], axis=2).reshape(-1, 2, 2)


LINE_LIST, ADD = 5, 0
"""visualization_msgs/Marker's type LINE_LIST and action ADD."""


def marker_lines(msg: Any) -> list[tuple[NDArray[np.float64], NDArray[np.float64], float]]:
    """The LINE_LIST markers (action ADD) of a visualization_msgs/MarkerArray as (points (P, 2)
    [m], RGBA (P, 4) per point or (4,) of the marker, width [m])."""
    lines = []
    for m in msg.markers:
        if m.type != LINE_LIST or m.action != ADD or not m.points:
            continue
        points = np.array([[p.x, p.y] for p in m.points], dtype=np.float64)
        colours = m.colors if len(m.colors) == len(m.points) else [m.color]
        rgba = np.array([[c.r, c.g, c.b, c.a] for c in colours], dtype=np.float64)
        lines.append((points, rgba if len(colours) > 1 else rgba[0], float(m.scale.x)))
    return lines
