"""The ROS 1 navigation node: rospy subscribers and publishers around the navigation loop (`core.node_navigator`).

In: the map (nav_msgs/OccupancyGrid), odometry (nav_msgs/Odometry), the scan
(sensor_msgs/LaserScan) and goals (geometry_msgs/PoseStamped, RViz's "2D Nav Goal", or move_base's
action, move_base_msgs/MoveBaseAction: `navlearn.ros.action`). Out: cmd_vel
(geometry_msgs/Twist) at `rate` Hz while a goal is active, and one zero command on becoming idle
(then nothing, so teleoperation can drive), the plan (nav_msgs/Path, latched) and the DWA
candidates (visualization_msgs/MarkerArray: valid rollouts from green to red by cost, invalid red,
the chosen one blue).
The pose is the odometry's (which must then be in frame_id), or tf's frame_id -> base_frame with
`pose_source` "tf" (a transform older than odom_timeout is not taken: a localiser that stopped
stops the robot). On shutdown (Ctrl-C, SIGTERM) the node sends one zero command.
Parameters are `NodeConfig`'s fields as private parameters (`~rate`, `~local_planner`, ...);
topics can be remapped the ROS way (`scan:=/base_scan`). A scan in another frame than base_frame
is moved onto it through tf (`convert.scan_in_frame`: the lidar's mount), a goal in another frame
than frame_id into frame_id (tf's latest transform, as move_base takes it); a map must be in
frame_id. Message ages are measured on the ROS clock (so the node follows /clock when
/use_sim_time is set), from arrival and from the header's stamp: a scan or odometry stamped
older than its timeout or over FUTURE_STAMP_S ahead is ignored.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

import numpy as np
import rospy
from geometry_msgs.msg import Point, PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from sensor_msgs.msg import LaserScan
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from navlearn.control.dwa import DWACycle
from navlearn.errors import ConfigError, NavlearnError
from navlearn.maps.grid import OCCUPIED
from navlearn.navigation import GoalDecision, Step
from navlearn.ros import convert
from navlearn.ros.config import NodeConfig
from navlearn.ros.core import check_node_files, node_navigator
from navlearn.ros.live import candidate_colours

NODE_NAME = "navlearn_navigator"
FUTURE_STAMP_S = 0.5
"""How far ahead of this node's clock a message may be stamped [s] (clocks a little apart)."""
OTHER_CLOCK_S = 86_400.0
"""A stamp this far [s] from this node's clock is on another clock (simulated time against the
wall clock: a node started before /use_sim_time was set), whose age cannot be judged: such a
message is judged by its arrival alone, as every message was before stamps were read."""


def config_from_params(overrides: dict[str, Any]) -> NodeConfig:
    """NodeConfig from `overrides` (the command line), else the private parameters, else the
    defaults."""
    defaults = NodeConfig()
    values: dict[str, Any] = {}
    for name in NodeConfig.field_names():
        value = overrides.get(name)
        if value is None:
            value = rospy.get_param(f"~{name}", getattr(defaults, name))
        default = getattr(defaults, name)
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(default, bool) and not isinstance(value, bool) and value in (0, 1):
            value = bool(value)  # `_name:=1` reaches rosparam as an int
        values[name] = value
    return NodeConfig(**values)


def twist(command: np.ndarray) -> Twist:
    """geometry_msgs/Twist of [v, w]."""
    msg = Twist()
    msg.linear.x, msg.angular.z = float(command[0]), float(command[1])
    return msg


def path_msg(path: np.ndarray, frame_id: str, stamp: rospy.Time) -> Path:
    """nav_msgs/Path of (N, 2) xy [m]."""
    msg = Path()
    msg.header.frame_id, msg.header.stamp = frame_id, stamp
    for x, y in path:
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def candidate_markers(cycle: DWACycle, frame_id: str, stamp: rospy.Time) -> MarkerArray:
    """The cycle's rollouts as line lists: valid (green to red by cost, one colour per point),
    invalid (red), the chosen (blue)."""
    valid, chosen = cycle.valid, np.zeros(len(cycle.valid), bool)
    if cycle.index >= 0:
        chosen[cycle.index] = True
    by_cost = candidate_colours(cycle)
    out = MarkerArray()
    for ns, mask, rgba, width in (
        ("valid", valid & ~chosen, (0.1, 0.8, 0.2, 0.6), 0.01),
        ("invalid", ~valid, (0.9, 0.1, 0.1, 0.4), 0.01),
        ("chosen", chosen, (0.1, 0.3, 1.0, 1.0), 0.03),
    ):
        marker = Marker()
        marker.header.frame_id, marker.header.stamp = frame_id, stamp
        marker.ns, marker.id, marker.type = ns, 0, Marker.LINE_LIST
        marker.action = Marker.ADD if mask.any() else Marker.DELETE
        marker.pose.orientation.w = 1.0
        marker.scale.x = width
        marker.color = ColorRGBA(*rgba)
        marker.points = [
            Point(float(x), float(y), 0.0)
            for x, y in convert.candidate_segments(cycle.trajectories, mask).reshape(-1, 2)
        ]
        if ns == "valid":  # 2 (T - 1) points per rollout
            per_point = np.repeat(by_cost[mask], 2 * (cycle.trajectories.shape[1] - 1), axis=0)
            marker.colors = [ColorRGBA(*map(float, c)) for c in per_point]
        out.markers.append(marker)
    return out


class NavigationNode:
    """The rospy node (see the module docstring)."""

    def __init__(self, config: NodeConfig) -> None:
        self.config = config
        self.navigator = node_navigator(config)
        self._lock = threading.Lock()
        self._last_reason = ""
        self._stopped = False  # shut down: no command but the last zero
        self._period = 1.0 / config.rate
        self.cmd_pub = rospy.Publisher(config.cmd_vel_topic, Twist, queue_size=1)
        self.plan_pub = rospy.Publisher(config.plan_topic, Path, queue_size=1, latch=True)
        self.marker_pub = rospy.Publisher(config.markers_topic, MarkerArray, queue_size=1)
        self._tf: Any = None  # tf: the pose (pose_source tf) and the lidar's mount on the base
        self._tf_errors: tuple[type[Exception], ...] = ()
        try:
            import tf2_ros
        except ImportError:
            if config.pose_source == "tf":
                raise ConfigError("pose_source 'tf' needs tf2_ros (Debian: apt-get install python3-tf2-ros)") from None
        else:
            self._tf = tf2_ros.Buffer()
            self._tf_listener = tf2_ros.TransformListener(self._tf)
            self._tf_errors = (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException)
        self._goal_serial = 0  # counts the goals handed to the navigator, and their cancels
        self._pose: np.ndarray | None = None  # the latest pose taken (x [m], y [m], yaw [rad])
        self._action = self._goal_action(config.action_topic) if config.action_topic else None
        self._subs = [  # last: a message may come at once, and its callback needs all of the above
            rospy.Subscriber(config.map_topic, OccupancyGrid, self._on_map, queue_size=1),
            rospy.Subscriber(config.odom_topic, Odometry, self._on_odom, queue_size=1),
            rospy.Subscriber(config.scan_topic, LaserScan, self._on_scan, queue_size=1),
            rospy.Subscriber(config.goal_topic, PoseStamped, self._on_goal, queue_size=1),
        ]
        if self._action is not None:
            self._action.start()
        # reset: when ROS time jumps back (a bag played again), the timer starts over instead of
        # raising in its thread, which would end the ticks with the last command left standing
        self._timer = rospy.Timer(rospy.Duration(1.0 / config.rate), self._tick, reset=True)
        rospy.on_shutdown(self._on_shutdown)
        rospy.loginfo(
            "navlearn navigator: global %s, local %s, robot %s, %.1f Hz",
            config.global_planner,
            config.local_planner,
            config.robot,
            config.rate,
        )

    def _goal_action(self, name: str) -> Any:
        """The move_base action server (`navlearn.ros.action`), or None without actionlib."""
        try:
            from navlearn.ros.action import GoalAction
        except ImportError as exc:
            rospy.logwarn(
                "no %s action server: %s (Debian: apt-get install python3-actionlib python3-move-base-msgs)", name, exc
            )
            return None
        return GoalAction(name, self._take_action_goal, self._cancel_goal)

    @staticmethod
    def _now() -> float:
        return rospy.get_rostime().to_sec()

    def _on_map(self, msg: OccupancyGrid) -> None:
        frame = msg.header.frame_id.lstrip("/")
        if frame and frame != self.config.frame_id:  # its cells would be taken as the planning frame's
            rospy.logerr("map ignored: it is in frame %r, this node plans in %r", frame, self.config.frame_id)
            return
        try:
            grid = convert.grid_from_msg(msg, name=self.config.map_topic)
        except NavlearnError as exc:
            rospy.logerr("map ignored: %s", exc)
            return
        prepared = self.navigator.prepare_map(grid)  # its costmaps built while the tick goes on
        with self._lock:
            self.navigator.set_map(prepared)
        rospy.loginfo("map %dx%d cells at %.3f m", grid.shape[1], grid.shape[0], grid.resolution)

    def _on_odom(self, msg: Odometry) -> None:
        pose, velocity = convert.odometry_from_msg(msg)
        if self._stale(msg.header.stamp.to_sec(), self.config.odom_timeout, "odometry"):
            return
        if self.config.pose_source == "odom":
            frame = msg.header.frame_id.lstrip("/")
            if frame and frame != self.config.frame_id:  # the pose would be taken as one in frame_id
                rospy.logwarn_throttle(
                    2.0,
                    "odometry ignored: its pose is in frame %r, this node plans in %r (pose_source tf takes the "
                    "pose from a localiser's tf)",
                    frame,
                    self.config.frame_id,
                )
                return
        else:
            frames = (self.config.frame_id, self.config.base_frame)
            try:
                transform = self._tf.lookup_transform(*frames, rospy.Time(0))
            except self._tf_errors as exc:  # no pose: the odometry goes stale and the robot stops
                rospy.logwarn_throttle(2.0, "no tf %s -> %s: %s", *frames, exc)
                return
            stamp = transform.header.stamp.to_sec()  # 0: a chain of static transforms only
            if stamp > 0 and self._now() - stamp > self.config.odom_timeout:  # the latest, however old
                rospy.logwarn_throttle(2.0, "tf %s -> %s is %.1f s old: pose not updated", *frames, self._now() - stamp)
                return
            pose = convert.pose_from_transform(transform.transform)
        with self._lock:
            problem = self.navigator.update_odometry(pose, velocity, self._now())
            grid = self.navigator.grid
            if not problem:
                self._pose = pose
        if problem:
            rospy.logwarn_throttle(2.0, problem)
        elif grid is not None and (where := _pose_problem(grid, pose)):  # each kind and metre once in 5 s
            rospy.logwarn_throttle_identical(
                5.0, f"robot pose near ({pose[0]:.0f}, {pose[1]:.0f}) m is {where} (localisation lost?)"
            )

    def _on_scan(self, msg: LaserScan) -> None:
        if self._stale(msg.header.stamp.to_sec(), self.config.scan_timeout, "scan"):
            return
        frame = msg.header.frame_id.lstrip("/")
        scan = convert.scan_from_msg(msg)
        if frame and frame != self.config.base_frame:  # the planner reads scans from the robot's centre
            frames = (self.config.base_frame, frame)
            if self._tf is None:
                rospy.logwarn_throttle(2.0, "scan ignored: frame %r needs tf2_ros to be seen from %r", frame, frames[0])
                return
            try:
                mount = self._tf.lookup_transform(*frames, rospy.Time(0))  # the lidar's mount: static
            except self._tf_errors as exc:
                rospy.logwarn_throttle(2.0, "scan ignored: no tf %s -> %s: %s", *frames, exc)
                return
            scan = convert.scan_in_frame(scan, mount.transform)
        with self._lock:
            problem = self.navigator.update_scan(scan, self._now())
        if problem:
            rospy.logwarn_throttle(2.0, problem)

    def _stale(self, stamp: float, timeout: float, what: str) -> bool:
        """Whether a message stamped `stamp` [s] is older than `timeout` [s] or stamped more than
        FUTURE_STAMP_S ahead (a lagging driver, a relay, a host whose clock is not synchronised; a
        stamp of 0, never set, counts as now; one on another clock, OTHER_CLOCK_S away, is taken
        with a throttled warning), said in a throttled warning."""
        if stamp == 0.0:
            return False
        age = self._now() - stamp
        if -FUTURE_STAMP_S <= age <= timeout:
            return False
        if abs(age) > OTHER_CLOCK_S:
            clock = f"{age:.0f} s from this node's; /use_sim_time?"
            rospy.logwarn_throttle(30.0, f"{what} stamped on another clock ({clock}): taken on arrival")
            return False
        when = f"{age:.2f} s old" if age > 0 else f"stamped {-age:.2f} s ahead of this node's clock"
        rospy.logwarn_throttle(2.0, f"{what} ignored: {when} (timeout {timeout:g} s)")
        return True

    def _on_goal(self, msg: PoseStamped) -> None:
        decision, serial = self._take_goal(msg)
        if self._action is not None:  # as move_base: a goal on the topic preempts the action's
            self._action.replaced(serial, f"preempted by a goal on {self.config.goal_topic}")
        self._report(decision)

    def _take_goal(self, msg: PoseStamped, fresh: bool = False) -> tuple[GoalDecision, int]:
        """Hand the goal `msg` to the navigator (`fresh`: planned anew even if it is the goal in
        force): its decision and the goal's serial number (`_goal_serial`)."""
        frame = msg.header.frame_id.lstrip("/")
        position = msg.pose.position
        goal: tuple[float, float] | str = (position.x, position.y)
        if frame and frame != self.config.frame_id:  # moved into frame_id by tf, as move_base does
            goal = self._goal_in_planning_frame(np.array([position.x, position.y, position.z]), frame)
        with self._lock:  # a new goal replaces the old one, valid or not
            self._goal_serial += 1
            if isinstance(goal, str) or fresh:
                self.navigator.drop_goal()
            if isinstance(goal, str):
                decision = GoalDecision("rejected", goal)
            else:
                decision = self.navigator.set_goal(goal, self._now())
            return decision, self._goal_serial

    def _take_action_goal(self, target: PoseStamped) -> tuple[GoalDecision, int]:
        decision, serial = self._take_goal(target, fresh=True)
        self._report(decision)
        return decision, serial

    def _cancel_goal(self) -> None:
        with self._lock:
            self._goal_serial += 1
            self.navigator.drop_goal()
        rospy.loginfo("goal canceled")
        self._clear_plan()

    def _goal_in_planning_frame(self, point: np.ndarray, frame: str) -> tuple[float, float] | str:
        """The goal `point` (x, y, z) [m] of `frame` in frame_id through tf's latest transform
        (the goal as it stands now, as move_base takes it), or why it cannot be."""
        where = f"goal in frame {frame!r}; this node plans in {self.config.frame_id!r}"
        if self._tf is None:
            return f"{where}, and moving it there needs tf2_ros (Debian: apt-get install python3-tf2-ros)"
        try:
            transform = self._tf.lookup_transform(self.config.frame_id, frame, rospy.Time(0))
            x, y = convert.point_in_frame(point, transform.transform)
        except self._tf_errors as exc:
            return f"{where}, and tf has no {self.config.frame_id} -> {frame}: {exc}"
        except NavlearnError as exc:
            return f"{where}: {exc}"
        return float(x), float(y)

    def _report(self, decision: GoalDecision) -> None:
        if decision.status == "unchanged":  # the same goal again (a goal re-sent at a rate): no word
            rospy.logdebug(decision.reason)
            return
        if decision.status == "rejected":
            rospy.logwarn("goal rejected: %s", decision.reason)
        else:
            rospy.loginfo(decision.reason)
        if decision.status in ("rejected", "planning"):  # the previous goal's path is gone
            self._clear_plan()
        if decision.path is not None:
            self.plan_pub.publish(path_msg(decision.path, self.config.frame_id, rospy.get_rostime()))

    def _clear_plan(self) -> None:
        """Publish an empty plan: the previous goal's path is gone."""
        self.plan_pub.publish(path_msg(np.zeros((0, 2)), self.config.frame_id, rospy.get_rostime()))

    def _on_shutdown(self) -> None:
        """One zero command as the node stops (Ctrl-C, SIGTERM): a base without a command
        watchdog would keep the last one; no tick's command after it."""
        self._timer.shutdown()
        if self._action is not None:
            self._action.shutdown()
        with self._lock:  # a tick within its cycle sends its command first
            self._stopped = True
            try:
                self.cmd_pub.publish(twist(np.zeros(2)))
            except rospy.ROSException:  # its publisher already unregistered (a node torn down before)
                return
        rospy.rostime.wallsleep(0.2)  # for the publisher's thread to send it before rospy closes the topic

    def _send(self, command: np.ndarray) -> None:
        with self._lock:
            if not self._stopped:
                self.cmd_pub.publish(twist(command))

    def _tick(self, _event: Any) -> None:
        began = self._now()
        try:
            with self._lock:
                step = self.navigator.step(self._now())
                serial, pose = self._goal_serial, self._pose
        except Exception as exc:  # an exception would end rospy's Timer thread: the robot would drive on
            rospy.logerr_throttle(2.0, "navigator cycle failed, zero command sent: %s: %s", type(exc).__name__, exc)
            self._send(np.zeros(2))
            self._last_reason = "error"
            return
        if step.reason != "idle" or self._last_reason != "idle":  # idle: one zero, then quiet (teleop may drive)
            self._send(step.command)
        if (took := self._now() - began) > self._period:  # ROS time: a simulation run faster than the host keeps up
            rospy.logwarn_throttle(
                10.0,
                "a navigator cycle took %.3f s, more than the period %.3f s (rate %g Hz): commands come late",
                took,
                self._period,
                self.config.rate,
            )
        self._publish_extras(step)
        if self._action is not None:
            self._action.after_step(serial, step, pose, self.config.frame_id)
        if step.reason != self._last_reason:
            log = rospy.logwarn if step.reason.startswith(("stale", "no_valid")) else rospy.loginfo
            log("navigator: %s", step.reason.replace("_", " "))
            self._last_reason = step.reason

    def _publish_extras(self, step: Step) -> None:
        if step.goal is not None:
            self._report(step.goal)
        stamp = rospy.get_rostime()
        if step.new_plan is not None and step.goal is None:
            self.plan_pub.publish(path_msg(step.new_plan, self.config.frame_id, stamp))
        if step.cycle is not None and self.marker_pub.get_num_connections():
            self.marker_pub.publish(candidate_markers(step.cycle, self.config.frame_id, stamp))


def _pose_problem(grid: Any, pose: np.ndarray) -> str:
    """Where a pose [m] is impossible on the known map ("off the map", "in a wall"), or ""."""
    cells, inside = grid.world_to_cell(np.asarray(pose[:2], dtype=np.float64))
    if not inside[0]:
        return "off the map"
    return "in a wall of the map" if grid.data[cells[0, 0], cells[0, 1]] >= OCCUPIED else ""


def start_node(name: str, argv: list[str]) -> list[str]:
    """`rospy.init_node`, which waits for the master; Ctrl-C while it waits is a KeyboardInterrupt
    (the CLI's "interrupted", exit 130), not rospy's ROSInitException. Returns the list that
    rospy's reason for its shutdown will be appended to, for `raise_if_interrupted` (registered
    first, so that a Ctrl-C at any later point counts)."""
    reasons: list[str] = []
    rospy.core.add_preshutdown_hook(reasons.append)
    try:
        rospy.init_node(name, argv=argv)
    except rospy.ROSInitException:
        if rospy.is_shutdown():  # rospy's SIGINT handler shut it down while it waited
            raise KeyboardInterrupt from None
        raise
    return reasons


def raise_if_interrupted(reasons: list[str]) -> None:
    """KeyboardInterrupt (the CLI's "interrupted", exit 130, or "terminated", 143) when rospy
    shut down for Ctrl-C or SIGTERM: its signal handler's reason (it calls the CLI's SIGTERM
    handler and swallows the interrupt that raises), or `rospy.spin`'s own for a
    KeyboardInterrupt it caught."""
    signals = [f"signal-{int(signal.SIGINT)}"], [f"signal-{int(signal.SIGTERM)}"]
    if reasons[:1] in (*signals, ["keyboard interrupt"]):
        raise KeyboardInterrupt


def run(overrides: dict[str, Any], argv: list[str]) -> None:
    """Start the node (remapping arguments in `argv`) and spin until shutdown."""
    # bad options and files fail before connecting to the master; the rate against the robot's dt
    # only when both are options (either may come from a ROS parameter: node_navigator checks then)
    check_node_files(NodeConfig(**overrides), rate={"rate", "robot"} <= overrides.keys())
    reasons = start_node(NODE_NAME, argv)
    try:
        config = config_from_params(overrides)
        NavigationNode(config)
    except NavlearnError as exc:
        rospy.logfatal("navlearn navigator: %s", exc)
        raise ConfigError(str(exc)) from None
    rospy.spin()
    raise_if_interrupted(reasons)
