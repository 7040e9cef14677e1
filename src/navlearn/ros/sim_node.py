"""The ROS sim: navlearn's simulator behind the topics a robot offers, so the navigation node runs
end to end on one machine.

Publishes the scenario's map (nav_msgs/OccupancyGrid, latched, without the unmapped obstacles),
ground-truth odometry (nav_msgs/Odometry in the map frame), the lidar scan (sensor_msgs/LaserScan
from base_link), tf map -> base_link and /clock; takes geometry_msgs/Twist on cmd_vel. Each control
period (0.1 s of simulated time, `speed` times faster than real time) it applies the latest command
(zero once it is older than `cmd_timeout`, like a base's watchdog) and publishes the new state. It
sets /use_sim_time while it runs, so nodes started after it follow its clock. A collision stops the robot and is
logged. With `send_goal` it also publishes the scenario's goal (latched). With `live` (`navlearn.ros.live`) it
streams the same state to Foxglove (the costmap: the map's at the default inflation), with the navigation
node's plan and candidates (private parameters ~plan_topic, ~candidates_topic) relayed.
"""

from __future__ import annotations

import contextlib
import threading
import time

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from navlearn.config import check_range
from navlearn.maps import Costmap, GridMap
from navlearn.ros import convert
from navlearn.ros.config import MAX_SIM_SPEED
from navlearn.ros.live import CANDIDATES, LiveView
from navlearn.ros.node import raise_if_interrupted, start_node
from navlearn.sim.episode import SimulatedRobot
from navlearn.sim.scenarios import Scenario

NODE_NAME = "navlearn_sim"
GOAL_TOLERANCE = 0.15
"""Distance to the scenario's goal that the sim logs as arrived [m] (DWA's default tolerance)."""
NAVIGATOR_TOPICS = {"plan_topic": "/navlearn_navigator/plan", "candidates_topic": "/navlearn_navigator/candidates"}
"""The navigation node's topics that the live view relays (private parameters ~plan_topic, ~candidates_topic)."""


def map_msg(grid: GridMap, frame_id: str, stamp: rospy.Time) -> OccupancyGrid:
    """nav_msgs/OccupancyGrid of a GridMap."""
    msg = OccupancyGrid()
    msg.header.frame_id, msg.header.stamp = frame_id, stamp
    msg.info.map_load_time = stamp
    msg.info.resolution = grid.resolution
    msg.info.height, msg.info.width = grid.shape
    ox, oy, yaw = grid.origin
    msg.info.origin.position.x, msg.info.origin.position.y = ox, oy
    q = convert.quaternion_from_yaw(yaw)
    o = msg.info.origin.orientation
    o.x, o.y, o.z, o.w = q
    msg.data = grid.data.ravel().tolist()
    return msg


class SimNode:
    """The rospy side of the ROS sim (see the module docstring)."""

    def __init__(
        self,
        scenario: Scenario,
        speed: float = 1.0,
        seed: int = 0,
        send_goal: bool = False,
        frame_id: str = "map",
        base_frame: str = "base_link",
        cmd_timeout: float = 0.5,
        live: LiveView | None = None,
    ) -> None:
        check_range("SimNode", "speed", speed, 0.0, MAX_SIM_SPEED, low_open=True)
        check_range("SimNode", "cmd_timeout", cmd_timeout, 0.0, low_open=True)
        self.robot = SimulatedRobot(scenario, seed, freeze_on_collision=True)
        self.speed, self.frame_id, self.base_frame = speed, frame_id, base_frame
        self.send_goal = send_goal
        self._cmd_steps = max(1, round(cmd_timeout / self.robot.profile.dt))
        self._command = np.zeros(2)
        self._command_step = -self._cmd_steps - 1
        self._lock = threading.Lock()
        self.map_pub = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
        self.odom_pub = rospy.Publisher("odom", Odometry, queue_size=10)
        self.scan_pub = rospy.Publisher("scan", LaserScan, queue_size=10)
        self.tf_pub = rospy.Publisher("/tf", TFMessage, queue_size=10)
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.goal_pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
        self._sub = rospy.Subscriber("cmd_vel", Twist, self._on_cmd, queue_size=1)
        self.live = live
        if live is not None:
            topic = {k: rospy.get_param(f"~{k}", v) for k, v in NAVIGATOR_TOPICS.items()}
            self._relays = [
                rospy.Subscriber(topic["plan_topic"], Path, self._on_plan, queue_size=1),
                rospy.Subscriber(topic["candidates_topic"], MarkerArray, self._on_candidates, queue_size=1),
            ]

    def _on_plan(self, msg: Path) -> None:
        assert self.live is not None
        self.live.show_plan(convert.path_from_msg(msg))

    def _on_candidates(self, msg: MarkerArray) -> None:
        assert self.live is not None
        self.live.show_lines(CANDIDATES, convert.marker_lines(msg), line_list=True)

    def _on_cmd(self, msg: Twist) -> None:
        with self._lock:
            self._command = np.array([msg.linear.x, msg.angular.z], dtype=np.float64)
            self._command_step = self.robot.steps

    def _publish_state(self, command: np.ndarray | None = None) -> None:
        """The state after `command` (the one applied last; None at the start)."""
        robot, stamp = self.robot, rospy.Time.from_sec(self.robot.time)
        self.clock_pub.publish(Clock(clock=stamp))
        q = convert.quaternion_from_yaw(float(robot.pose[2]))
        odom = Odometry()
        odom.header.frame_id, odom.header.stamp, odom.child_frame_id = self.frame_id, stamp, self.base_frame
        p = odom.pose.pose
        p.position.x, p.position.y = float(robot.pose[0]), float(robot.pose[1])
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = float(robot.velocity[0]), float(robot.velocity[1])
        tf = TransformStamped()
        tf.header.frame_id, tf.header.stamp, tf.child_frame_id = self.frame_id, stamp, self.base_frame
        tf.transform.translation.x, tf.transform.translation.y = p.position.x, p.position.y
        r = tf.transform.rotation
        r.x, r.y, r.z, r.w = q
        lidar = robot.world.lidar.config
        angle_min, angle_max, increment = convert.scan_geometry(robot.world.lidar.angles)
        scan = LaserScan()
        scan.header.frame_id, scan.header.stamp = self.base_frame, stamp
        scan.angle_min, scan.angle_max, scan.angle_increment = angle_min, angle_max, increment
        scan.scan_time = robot.profile.dt
        scan.range_min, scan.range_max = lidar.range_min, lidar.range_max
        sensed = robot.scan()
        scan.ranges = sensed.ranges.tolist()
        self.tf_pub.publish(TFMessage(transforms=[tf]))
        self.odom_pub.publish(odom)
        self.scan_pub.publish(scan)
        if self.live is not None:
            self.live.show_state(robot.time, robot.state, sensed, command)

    @staticmethod
    def _release_clock() -> None:
        """Unset /use_sim_time, so that nodes started after the sim follow the wall clock again."""
        with contextlib.suppress(KeyError, OSError):  # already unset, or the master is gone
            rospy.delete_param("/use_sim_time")

    def run(self) -> None:
        """Publish the map (and goal), then step the simulation until shutdown."""
        rospy.set_param("/use_sim_time", True)
        rospy.on_shutdown(self._release_clock)
        stamp = rospy.Time.from_sec(self.robot.time)
        scenario = self.robot.scenario
        self.map_pub.publish(map_msg(scenario.grid, self.frame_id, stamp))
        if self.send_goal:
            goal = PoseStamped()
            goal.header.frame_id, goal.header.stamp = self.frame_id, stamp
            goal.pose.position.x, goal.pose.position.y = scenario.goal
            goal.pose.orientation.w = 1.0
            self.goal_pub.publish(goal)
        if self.live is not None:
            costmap = Costmap.from_grid(scenario.grid, self.robot.profile.radius)
            self.live.show_world(scenario, costmap, self.robot.world.lidar.config, {"source": NODE_NAME})
        rospy.loginfo("navlearn sim: scenario %s at %.1fx real time", scenario.name, self.speed)
        period = self.robot.profile.dt / self.speed
        next_wall = time.monotonic()
        arrived = False
        self._publish_state()
        while not rospy.is_shutdown():
            next_wall = max(next_wall + period, time.monotonic() - period)  # never catch up in a burst
            time.sleep(max(0.0, next_wall - time.monotonic()))
            with self._lock:
                fresh = self.robot.steps - self._command_step <= self._cmd_steps
                command = self._command if fresh else np.zeros(2)
            was_collided = self.robot.collided
            if self.robot.step(command) and not was_collided:
                rospy.logerr("navlearn sim: collision at (%.2f, %.2f)", *self.robot.pose[:2])
            if not arrived and self.robot.goal_distance() <= GOAL_TOLERANCE:
                rospy.loginfo("navlearn sim: robot at the goal after %.1f s", self.robot.time)
            arrived = self.robot.goal_distance() <= GOAL_TOLERANCE
            self._publish_state(command)


def run(
    scenario: Scenario, speed: float, seed: int, send_goal: bool, argv: list[str], live: LiveView | None = None
) -> None:
    """Start the ROS sim (remapping arguments in `argv`) and run until shutdown."""
    reasons = start_node(NODE_NAME, argv)
    SimNode(scenario, speed, seed, send_goal, live=live).run()
    raise_if_interrupted(reasons)
