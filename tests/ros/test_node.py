"""The navigation node and the ROS sim over real topics on a real roscore (loopback)."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.sim.scenarios import load_scenario
from tests.ros.conftest import Recorder, require, stop, wait_for

NAV = "/navlearn_navigator"


def log_text(proc) -> str:
    return Path(proc.log_path).read_text()


def rosout(rospy, recorder: Recorder, node: str, level: int | None = None, since: float = 0.0) -> list[str]:
    """The log lines of `node` (of `level`, if given) received since monotonic time `since`."""
    return [m.msg for m in recorder.messages(since) if m.name == node and (level is None or m.level == level)]


@pytest.fixture
def topics(rospy_node):
    """Recorders of cmd_vel, the plan, the markers, /rosout and odom."""
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from rosgraph_msgs.msg import Log
    from visualization_msgs.msg import MarkerArray

    rec = {
        "cmd": Recorder(rospy_node, "/cmd_vel", Twist),
        "plan": Recorder(rospy_node, f"{NAV}/plan", PathMsg),
        "markers": Recorder(rospy_node, f"{NAV}/candidates", MarkerArray),
        "rosout": Recorder(rospy_node, "/rosout", Log),
        "odom": Recorder(rospy_node, "/odom", Odometry),
    }
    yield rec
    for r in rec.values():
        r.close()


def commands(recorder: Recorder, since: float = 0.0) -> np.ndarray:
    return np.array([[m.linear.x, m.angular.z] for m in recorder.messages(since)]).reshape(-1, 2)


def quiet_for(recorder: Recorder) -> float:
    """Seconds since `recorder` last received a message (0 if it received none)."""
    with recorder.lock:
        return time.monotonic() - recorder.items[-1][0] if recorder.items else 0.0


def last_reason(recorder: Recorder) -> tuple[str, int] | None:
    """The node's last logged reason ("navigator: ..." and its level), or None: its state now."""
    logs = [m for m in recorder.messages() if m.name == NAV and m.msg.startswith("navigator: ")]
    return (logs[-1].msg, logs[-1].level) if logs else None


def assert_within_limits(cmds: np.ndarray) -> None:
    p = TURTLEBOT3_BURGER
    assert np.isfinite(cmds).all()
    assert (cmds[:, 0] >= p.v_min).all() and (cmds[:, 0] <= p.v_max + 1e-9).all()
    assert (np.abs(cmds[:, 1]) <= p.w_max + 1e-9).all()


@pytest.mark.parametrize("background", ["true", "false"])  # re-plans in a worker thread (the default) or the tick
def test_node_drives_the_ros_sim_to_the_goal(rospy_node, launch, topics, background):
    scenario = load_scenario("static")
    goal = np.array(scenario.goal)
    sim = launch("sim", "--scenario", "static", "--speed", "5", "--send-goal")
    wait_for(lambda: topics["odom"].messages(), 60, f"the sim's odometry; log:\n{log_text(sim)}")
    nav = launch("navigate", "--background-replans", background)

    def distance() -> float:
        last = topics["odom"].messages()[-1].pose.pose.position
        return float(np.hypot(last.x - goal[0], last.y - goal[1]))

    wait_for(lambda: distance() <= 0.16, 90, f"the robot at the goal; logs:\n{log_text(sim)}\n{log_text(nav)}", 0.2)
    wait_for(lambda: "navigator: goal reached" in rosout(rospy_node, topics["rosout"], NAV), 10, "goal reached")
    # The idle zero follows a tick (20 ms of wall time at --speed 5) later, or later still when the
    # node or the sim stalls: wait until /cmd_vel has been quiet for longer than such a stall.
    wait_for(lambda: quiet_for(topics["cmd"]) > 1.5, 15, "cmd_vel to fall quiet at the goal")
    cmds = commands(topics["cmd"])
    assert_within_limits(cmds)
    assert cmds[:, 0].max() > 0.15  # it drove
    # and stopped at the goal, then fell quiet. The node sends two zeros (goal reached, then idle) a
    # tick apart; /cmd_vel's publisher queue holds one, so a busy host may drop the first of them.
    assert np.allclose(cmds[-1], 0.0)
    time.sleep(0.5)
    assert len(commands(topics["cmd"])) == len(cmds)
    plans = [p for p in topics["plan"].messages() if p.poses]  # an empty one clears the plan while a goal is planned
    plan, starts = plans[-1], {(p.poses[0].pose.position.x, p.poses[0].pose.position.y) for p in plans}
    end = plan.poses[-1].pose.position
    assert plan.header.frame_id == "map" and np.hypot(end.x - goal[0], end.y - goal[1]) < 1e-6
    assert len(starts) > 2  # the periodic re-plans were published, each from where the robot was
    arrays = topics["markers"].messages()
    assert arrays and {m.ns for m in arrays[-1].markers} == {"valid", "invalid", "chosen"}
    assert not [m for m in rosout(rospy_node, topics["rosout"], "/navlearn_sim") if "collision" in m]
    assert rospy_node.get_param("/use_sim_time") is True
    stop(sim)
    assert not rospy_node.has_param("/use_sim_time")  # released for nodes on the wall clock


class FakeRobot:
    """Publishes the map, odometry (a robot standing at the static scenario's start) and lidar
    scans from this test process; the scan can be paused. With `tf`, the odometry's pose is the
    origin of an odom frame, and tf carries the pose: map -> odom (static) -> base_link."""

    def __init__(self, rospy, tf: bool = False) -> None:
        from geometry_msgs.msg import TransformStamped
        from nav_msgs.msg import OccupancyGrid, Odometry
        from sensor_msgs.msg import LaserScan
        from tf2_msgs.msg import TFMessage

        from navlearn.ros.convert import quaternion_from_yaw
        from navlearn.ros.sim_node import map_msg
        from navlearn.sim.episode import SimulatedRobot

        self.scenario = load_scenario("static")
        robot = SimulatedRobot(self.scenario)
        self.start = robot.pose
        self.pubs = [
            rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True),
            rospy.Publisher("/odom", Odometry, queue_size=1),
            rospy.Publisher("/scan", LaserScan, queue_size=1),
            rospy.Publisher("/tf", TFMessage, queue_size=1),
            rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True),
        ]
        self.pubs[0].publish(map_msg(self.scenario.grid, "map", rospy.Time.now()))
        self.odom = Odometry()
        self.odom.header.frame_id, self.odom.child_frame_id = ("odom" if tf else "map"), "base_link"
        p = self.odom.pose.pose
        p.orientation.w = 1.0
        if tf:
            static = TransformStamped()
            static.header.frame_id, static.header.stamp, static.child_frame_id = "map", rospy.Time.now(), "odom"
            static.transform.translation.x, static.transform.translation.y = robot.pose[:2]
            r = static.transform.rotation
            r.x, r.y, r.z, r.w = quaternion_from_yaw(robot.pose[2])
            self.pubs[4].publish(TFMessage(transforms=[static]))
        else:
            p.position.x, p.position.y = robot.pose[:2]
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quaternion_from_yaw(robot.pose[2])
        self.tf = tf
        self.base = TransformStamped()
        self.base.header.frame_id, self.base.child_frame_id = "odom", "base_link"
        self.base.transform.rotation.w = 1.0
        self.scan = LaserScan()
        self.scan.header.frame_id = "base_link"
        angles = robot.world.lidar.angles
        self.scan.angle_min, self.scan.angle_max = angles[0], angles[-1]
        self.scan.angle_increment = angles[1] - angles[0]
        self.scan.range_min, self.scan.range_max = 0.12, 3.5
        self.scan.ranges = robot.scan().ranges.tolist()
        self.rospy, self.tf_message = rospy, TFMessage
        self.scanning = threading.Event()
        self.scanning.set()
        self.tf_publishing = threading.Event()  # with `tf`: odom -> base_link sent (a localiser alive)
        self.tf_publishing.set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            if self.tf and self.tf_publishing.is_set():
                self.base.header.stamp = self.rospy.Time.now()
                self.pubs[3].publish(self.tf_message(transforms=[self.base]))
            self.pubs[1].publish(self.odom)
            if self.scanning.is_set():
                self.pubs[2].publish(self.scan)
            time.sleep(0.05)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        for pub in self.pubs:
            pub.unregister()


@pytest.fixture
def fake_robot(rospy_node, request):
    rospy_node.set_param("/use_sim_time", False)  # the wall clock, whatever an earlier test left
    robot = FakeRobot(rospy_node, tf=getattr(request, "param", False))
    yield robot
    robot.close()


class Goals:
    """A latched goal publisher on the node's goal topic."""

    def __init__(self, rospy) -> None:
        from geometry_msgs.msg import PoseStamped

        self.msg_type = PoseStamped
        self.pub = rospy.Publisher("/move_base_simple/goal", PoseStamped, queue_size=1, latch=True)

    def send(self, x: float, y: float, frame: str = "map") -> None:
        msg = self.msg_type()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation.w = 1.0
        self.pub.publish(msg)


@pytest.fixture
def goals(rospy_node):
    g = Goals(rospy_node)
    yield g
    g.pub.unregister()


def test_a_stale_scan_stops_the_robot(rospy_node, launch, topics, fake_robot, goals):
    nav = launch("navigate", "--scan-timeout", "0.3")
    goals.send(*fake_robot.scenario.goal)
    wait_for(lambda: (commands(topics["cmd"])[:, 0] > 0).any(), 60, f"a driving command; log:\n{log_text(nav)}")
    fake_robot.scanning.clear()
    # The node logs a reason when it changes: wait until the last one is the stale-scan warning and
    # the last command a stop. Not "a warning since the clear": a load hiccup just before it may
    # have left the node stale already, with no new warning to come.
    wait_for(
        lambda: (
            last_reason(topics["rosout"]) == ("navigator: stale scan", 4)
            and commands(topics["cmd"])[-1].tolist() == [0.0, 0.0]
        ),
        5,
        "the stale-scan warning and a stop",
    )
    warned = time.monotonic()  # the node publishes its stop before it logs the warning
    time.sleep(1.0)
    # at 10 Hz, ~7 commands; a node stalled by the host sends fewer in the second: wait for five
    wait_for(lambda: len(commands(topics["cmd"], since=warned + 0.25)) >= 5, 10, "five commands")
    later = commands(topics["cmd"], since=warned + 0.25)  # 0.25 s for a command already in flight
    assert np.all(later == 0.0), later
    fake_robot.scanning.set()  # scans again: it drives again
    resumed = time.monotonic()
    wait_for(lambda: (commands(topics["cmd"], since=resumed)[:, 0] > 0).any(), 10, "driving after the scan resumed")
    assert_within_limits(commands(topics["cmd"]))


def test_bad_goals_are_rejected_with_a_logged_reason_and_stop_the_robot(rospy_node, launch, topics, fake_robot, goals):
    grid = fake_robot.scenario.grid
    wall = grid.cell_to_world(np.argwhere(grid.data == 100)[:1])[0]
    nav = launch("navigate")
    wait_for(lambda: goals.pub.get_num_connections() > 0, 60, f"the node's goal subscriber; log:\n{log_text(nav)}")
    warnings = lambda: rosout(rospy_node, topics["rosout"], NAV, level=4)  # noqa: E731
    for (x, y, frame), reason in (
        ((*wall, "map"), "lies in a wall"),
        ((-100.0, -100.0, "map"), "lies off the map"),
        ((*fake_robot.scenario.goal, "odom"), "goal in frame 'odom'"),
    ):
        started = time.monotonic()
        goals.send(*fake_robot.scenario.goal)  # a good goal first: the robot drives
        wait_for(lambda t=started: (commands(topics["cmd"], t)[:, 0] > 0).any(), 10, "driving to a good goal")
        rejected = time.monotonic()
        goals.send(x, y, frame)  # then a bad one replaces it
        wait_for(lambda r=reason: any(r in m for m in warnings()), 10, f"rejection {reason!r}")
        wait_for(lambda t=rejected: commands(topics["cmd"], t)[-1:].tolist() == [[0.0, 0.0]], 5, "a stop")
        time.sleep(0.3)
        assert commands(topics["cmd"], rejected)[-1].tolist() == [0.0, 0.0]  # and it stays stopped (quiet)
        # the plan is cleared (on its own topic: it may arrive after the stop on a busy host)
        cleared = lambda t=rejected: (p := topics["plan"].messages(t)) and not p[-1].poses  # noqa: E731
        wait_for(cleared, 5, "the plan cleared")
    # every goal warning is a rejection with its reason (a loaded CI machine may also log a stale scan)
    about_goals = [m for m in warnings() if "goal" in m]
    assert len(about_goals) >= 3 and all(m.startswith("goal rejected: ") for m in about_goals), about_goals
    assert nav.poll() is None  # no crash


def test_navigate_exits_2_on_a_bad_configuration(rospy_node, launch):
    early = launch("navigate", "--rate", "0")  # fails before connecting to the master
    late = launch("navigate", "--global-planner", "neural", "--global-model", "/nonexistent/model.pt")
    assert early.wait(60) == 2 and late.wait(60) == 2
    assert log_text(early).strip() == "navlearn: error: NodeConfig.rate must be > 0.0, got 0.0"
    assert log_text(late).strip().endswith("navlearn: error: model file not found: /nonexistent/model.pt")


@pytest.mark.parametrize("fake_robot", [True], indirect=True)
def test_the_pose_can_come_from_tf(rospy_node, launch, topics, fake_robot, goals):
    launched = time.monotonic()  # plans from this node only (a previous test's node may still be exiting)
    nav = launch("navigate", "--pose-source", "tf")
    wait_for(lambda: goals.pub.get_num_connections() > 0, 60, "the node's goal subscriber")
    plans = send_until_planned(goals, (*fake_robot.scenario.goal, "map"), topics, launched, nav)
    first = plans[0].poses[0].pose.position
    assert np.allclose([first.x, first.y], fake_robot.start[:2], atol=1e-9)  # map -> odom -> base_link, not odom
    wait_for(lambda: (commands(topics["cmd"])[:, 0] > 0).any(), 10, "a driving command")


@pytest.mark.parametrize("fake_robot", [True], indirect=True)
def test_a_goal_in_the_odom_frame_is_moved_into_the_map_frame_through_tf(rospy_node, launch, topics, fake_robot, goals):
    """Goals were refused unless in frame_id; move_base moves them there through tf."""
    launched = time.monotonic()
    nav = launch("navigate", "--pose-source", "tf")
    wait_for(lambda: goals.pub.get_num_connections() > 0, 60, "the node's goal subscriber")
    x0, y0, yaw = fake_robot.start  # map -> odom is the start pose
    offset = np.asarray(fake_robot.scenario.goal) - (x0, y0)
    in_odom = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]]) @ offset
    plans = send_until_planned(goals, (*in_odom, "odom"), topics, launched, nav)
    end = plans[-1].poses[-1].pose.position
    assert np.allclose([end.x, end.y], fake_robot.scenario.goal, atol=1e-6)
    assert plans[-1].header.frame_id == "map"


def send_until_planned(goals: Goals, goal: tuple, topics, since: float, nav) -> list:  # type: ignore[no-untyped-def]
    """Send `goal` (x, y, frame) until the node publishes a plan after `since` (on a loaded machine
    the first tf may come late: the goal is sent again, up to six times); the plans published."""
    plans = lambda: [m for m in topics["plan"].messages(since) if m.poses]  # noqa: E731
    for _ in range(6):
        goals.send(*goal)
        try:
            wait_for(lambda: plans(), 10, "a plan")
            break
        except AssertionError:
            continue
    assert plans(), f"no plan in 60 s; log:\n{log_text(nav)}"
    return plans()


def send_until_driving(goals: Goals, fake_robot: FakeRobot, topics, nav) -> None:  # type: ignore[no-untyped-def]
    """Send the scenario's goal until the node drives (on a loaded machine the first tf may
    come late: the goal is sent again, up to six times)."""
    for _ in range(6):
        goals.send(*fake_robot.scenario.goal)
        try:
            wait_for(lambda: (commands(topics["cmd"])[:, 0] > 0).any(), 10, "a driving command")
            break
        except AssertionError:
            continue
    assert (commands(topics["cmd"])[:, 0] > 0).any(), log_text(nav)


@pytest.mark.parametrize("fake_robot", [True], indirect=True)
def test_a_tf_that_stops_stops_the_robot(rospy_node, launch, topics, fake_robot, goals):
    """The latest tf, however old, was taken: a localiser that died left the robot driving on a
    frozen pose."""
    nav = launch("navigate", "--pose-source", "tf", "--odom-timeout", "0.3")
    warnings = lambda: rosout(rospy_node, topics["rosout"], NAV, level=4)  # noqa: E731
    send_until_driving(goals, fake_robot, topics, nav)
    fake_robot.tf_publishing.clear()  # odometry goes on
    wait_for(lambda: any("tf map -> base_link is" in m and "s old" in m for m in warnings()), 10, "the old-tf warning")
    since = time.monotonic() + 0.3 + 0.7  # past the timeout and a command in flight
    time.sleep(1.7)
    wait_for(lambda: len(commands(topics["cmd"], since=since)) >= 3, 10, "commands after the tf stopped")
    assert np.all(commands(topics["cmd"], since=since) == 0.0)
    fake_robot.tf_publishing.set()
    resumed = time.monotonic()
    wait_for(lambda: (commands(topics["cmd"], since=resumed)[:, 0] > 0).any(), 10, "driving again with tf")


def test_a_node_stopped_while_driving_sends_a_zero_command_last(rospy_node, launch, topics, fake_robot, goals):
    """Ctrl-C or SIGTERM left the last driving command standing on a base without a watchdog."""
    nav = launch("navigate")
    goals.send(*fake_robot.scenario.goal)
    wait_for(lambda: (commands(topics["cmd"])[:, 0] > 0).any(), 60, f"a driving command; log:\n{log_text(nav)}")
    os.kill(nav.pid, signal.SIGTERM)
    assert nav.wait(30) == 143, log_text(nav)
    time.sleep(0.5)  # its last message's delivery
    assert commands(topics["cmd"])[-1].tolist() == [0.0, 0.0], commands(topics["cmd"])[-3:]


def test_bad_messages_never_crash_the_node_and_never_move_the_robot(rospy_node, launch, topics, fake_robot, goals):
    """An empty scan, a scan in a frame tf does not know and non-finite odometry stop the robot (the last
    good message goes stale); a NaN goal is rejected; a map whose data does not match its size is
    ignored; the node lives on and drives again on good data."""
    import copy

    from nav_msgs.msg import OccupancyGrid

    nav = launch("navigate", "--scan-timeout", "0.3", "--odom-timeout", "0.3")
    warnings = lambda: rosout(rospy_node, topics["rosout"], NAV, level=4)  # noqa: E731
    errors = lambda: rosout(rospy_node, topics["rosout"], NAV, level=8)  # noqa: E731
    goals.send(*fake_robot.scenario.goal)
    wait_for(lambda: (commands(topics["cmd"])[:, 0] > 0).any(), 60, f"a driving command; log:\n{log_text(nav)}")
    good_scan, good_odom = copy.deepcopy(fake_robot.scan), copy.deepcopy(fake_robot.odom)
    bad_scan_frame = copy.deepcopy(good_scan)
    bad_scan_frame.header.frame_id = "laser"
    empty_scan = copy.deepcopy(good_scan)
    empty_scan.ranges = []
    nan_odom = copy.deepcopy(good_odom)
    nan_odom.pose.pose.position.x = float("nan")
    odom_frame = copy.deepcopy(good_odom)  # a base's odometry, taken as a pose in map before
    odom_frame.header.frame_id = "odom"
    for attr, bad, warning in (
        ("scan", empty_scan, "scan ignored: a scan needs at least one beam"),
        ("scan", bad_scan_frame, "scan ignored: no tf base_link -> laser"),  # a frame tf does not place
        ("odom", nan_odom, "odometry ignored: pose"),
        ("odom", odom_frame, "odometry ignored: its pose is in frame 'odom', this node plans in 'map'"),
    ):
        setattr(fake_robot, attr, bad)
        wait_for(lambda w=warning: any(w in m for m in warnings()), 10, f"the warning {warning!r}")
        # past the timeout, and the last driving command's delivery (up to ~0.5 s late under load):
        # only zero commands
        since = time.monotonic() + 0.3 + 0.7
        time.sleep(1.7)
        # ~7 commands at 10 Hz; a node stalled by the host sends fewer in that window: wait for three
        wait_for(lambda s=since: len(commands(topics["cmd"], since=s)) >= 3, 10, f"commands after {warning!r}")
        later = commands(topics["cmd"], since=since)
        assert np.all(later == 0.0), (warning, later[-5:])
        setattr(fake_robot, attr, copy.deepcopy(good_scan if attr == "scan" else good_odom))
        resumed = time.monotonic()
        wait_for(lambda t=resumed: (commands(topics["cmd"], t)[:, 0] > 0).any(), 10, f"driving again after {warning!r}")
    goals.send(float("nan"), 0.0)
    wait_for(lambda: any("goal must be two finite numbers" in m for m in warnings()), 10, "the NaN goal's rejection")
    broken = OccupancyGrid()
    broken.info.width, broken.info.height, broken.info.resolution = 10, 10, 0.05
    broken.data = [0] * 7
    pub = rospy_node.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
    time.sleep(0.5)
    pub.publish(broken)
    wait_for(lambda: any("map ignored" in m for m in errors()), 10, "the broken map ignored")
    pub.unregister()
    assert nav.poll() is None  # no crash
    assert_within_limits(commands(topics["cmd"]))


@pytest.mark.parametrize(
    ("sig", "code", "word"), [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
)
def test_ctrl_c_or_sigterm_while_running_exits_130_or_143(rospy_node, launch, fake_robot, goals, sig, code, word):  # type: ignore[no-untyped-def]
    """SIGTERM (roslaunch's, docker's) exited 0 without a word: rospy swallowed the CLI's interrupt."""
    nav = launch("navigate")
    wait_for(lambda: goals.pub.get_num_connections() > 0, 60, f"the node's goal subscriber; log:\n{log_text(nav)}")
    sim = launch("sim", "--scenario", "static", "--speed", "5", "/odom:=/sim_odom", "/scan:=/sim_scan")
    wait_for(lambda: "scenario static" in log_text(sim), 60, f"the sim running; log:\n{log_text(sim)}")
    for proc, action in ((nav, "navigate"), (sim, "sim")):
        os.kill(proc.pid, sig)
        assert proc.wait(30) == code, log_text(proc)
        assert f"navlearn: {word} (ros {action})" in log_text(proc)


def test_ros_time_going_back_does_not_end_the_ticks(rospy_node, launch, topics, fake_robot, goals):
    """A bag played again jumps /clock back: rospy's Timer raised in its thread, and the node
    sent nothing more (its last command, a drive, left standing)."""
    from rosgraph_msgs.msg import Clock

    rospy_node.set_param("/use_sim_time", True)  # after fake_robot set it False; read by the node at start
    clock = rospy_node.Publisher("/clock", Clock, queue_size=1)
    sim_time, running = [100.0], threading.Event()
    running.set()

    def tick_clock() -> None:
        while running.is_set():
            sim_time[0] += 0.05
            clock.publish(Clock(clock=rospy_node.Time.from_sec(sim_time[0])))
            time.sleep(0.05)

    ticker = threading.Thread(target=tick_clock, daemon=True)
    ticker.start()
    try:
        nav = launch("navigate")
        wait_for(lambda: goals.pub.get_num_connections() > 0, 60, f"the node's goal subscriber; log:\n{log_text(nav)}")
        goals.send(*fake_robot.scenario.goal)
        wait_for(lambda: (commands(topics["cmd"])[:, 0] > 0).any(), 60, f"a driving command; log:\n{log_text(nav)}")
        sim_time[0] = 50.0  # back by 50 s
        jumped = time.monotonic()
        wait_for(
            lambda: len(commands(topics["cmd"], since=jumped + 0.5)) >= 5, 20, f"ticks after it; log:\n{log_text(nav)}"
        )
        assert "ROSTimeMovedBackwardsException" not in log_text(nav)
    finally:
        running.clear()
        ticker.join(5)
        clock.unregister()
        rospy_node.set_param("/use_sim_time", False)


def test_a_scan_in_the_lasers_own_frame_is_moved_onto_the_base_by_tf(rospy_node, launch, topics, fake_robot, goals):
    """Scans outside base_frame were ignored: on a real robot (TurtleBot3: base_scan) the node
    never drove (a ROS review's finding). Here the laser's frame sits on base_link by a static
    tf (the identity: the scan is the same), and the node drives."""
    from geometry_msgs.msg import TransformStamped

    mount = TransformStamped()
    mount.header.frame_id, mount.header.stamp, mount.child_frame_id = "base_link", rospy_node.Time.now(), "laser"
    mount.transform.rotation.w = 1.0
    fake_robot.pubs[4].publish(fake_robot.tf_message(transforms=[mount]))
    fake_robot.scan.header.frame_id = "laser"
    nav = launch("navigate")
    send_until_driving(goals, fake_robot, topics, nav)
    assert not any("scan ignored" in m for m in rosout(rospy_node, topics["rosout"], NAV))


def test_old_stamped_scans_and_a_map_in_another_frame_are_ignored(rospy_node, launch, topics, fake_robot, goals):
    """Staleness went by arrival: scans stamped 5 s ago drove the robot; a map in frame odom was
    taken as the map frame's (a ROS review's findings)."""
    from navlearn.ros.sim_node import map_msg

    nav = launch("navigate", "--scan-timeout", "0.3")
    goals.send(*fake_robot.scenario.goal)
    wait_for(lambda: (commands(topics["cmd"])[:, 0] > 0).any(), 60, f"a driving command; log:\n{log_text(nav)}")
    fake_robot.scan.header.stamp = rospy_node.Time.now() - rospy_node.Duration(5.0)  # a lagging driver
    warnings = lambda: rosout(rospy_node, topics["rosout"], NAV, level=4)  # noqa: E731
    wait_for(lambda: any(m.startswith("scan ignored: ") and "s old (timeout 0.3 s)" in m for m in warnings()), 10,
             "the old-scan warning")  # fmt: skip
    since = time.monotonic() + 1.0  # past the timeout and a command in flight
    time.sleep(1.5)
    wait_for(lambda: len(commands(topics["cmd"], since=since)) >= 3, 10, "commands after the scans went old")
    assert np.all(commands(topics["cmd"], since=since) == 0.0)
    fake_robot.scan.header.stamp = rospy_node.Time(0)  # unset: taken at arrival
    resumed = time.monotonic()
    wait_for(lambda: (commands(topics["cmd"], since=resumed)[:, 0] > 0).any(), 10, "driving again")
    fake_robot.pubs[0].publish(map_msg(fake_robot.scenario.grid, "odom", rospy_node.Time.now()))
    errors = lambda: rosout(rospy_node, topics["rosout"], NAV, level=8)  # noqa: E731
    wait_for(lambda: any("map ignored: it is in frame 'odom', this node plans in 'map'" in m for m in errors()), 10,
             "the map-frame error")  # fmt: skip


@pytest.fixture
def move_base(rospy_node):
    """A client of the node's move_base action, and the feedback it received."""
    actionlib = require("actionlib")  # Debian's python3-actionlib and python3-move-base-msgs
    require("move_base_msgs")
    from move_base_msgs.msg import MoveBaseAction

    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    client.feedback = []  # type: ignore[attr-defined]
    yield client
    client.cancel_all_goals()


def action_goal(x: float, y: float, frame: str = "map"):  # type: ignore[no-untyped-def]
    from move_base_msgs.msg import MoveBaseGoal

    goal = MoveBaseGoal()
    goal.target_pose.header.frame_id = frame
    goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = x, y
    goal.target_pose.pose.orientation.w = 1.0
    return goal


def test_the_move_base_action_rejects_cancels_and_preempts_goals(  # type: ignore[no-untyped-def]
    rospy_node, launch, topics, fake_robot, goals, move_base
):
    """Goals came only on a topic: no result, no cancel, no feedback (move_base's action)."""
    from actionlib_msgs.msg import GoalStatus

    grid = fake_robot.scenario.grid
    wall = grid.cell_to_world(np.argwhere(grid.data == 100)[:1])[0]
    nav = launch("navigate")
    assert move_base.wait_for_server(rospy_node.Duration(60)), log_text(nav)
    started = time.monotonic()
    feedback: list = []
    move_base.send_goal(action_goal(*fake_robot.scenario.goal), feedback_cb=feedback.append)
    wait_for(lambda: (commands(topics["cmd"], started)[:, 0] > 0).any(), 20, f"driving; log:\n{log_text(nav)}")
    wait_for(lambda: feedback, 5, "feedback")
    position = feedback[-1].base_position.pose.position
    assert np.allclose([position.x, position.y], fake_robot.start[:2])
    assert feedback[-1].base_position.header.frame_id == "map"
    assert move_base.get_state() == GoalStatus.ACTIVE
    move_base.cancel_goal()
    assert move_base.wait_for_result(rospy_node.Duration(10))
    canceled = time.monotonic()
    assert move_base.get_state() == GoalStatus.PREEMPTED and move_base.get_goal_status_text() == "canceled"
    wait_for(lambda: commands(topics["cmd"], canceled)[-1:].tolist() == [[0.0, 0.0]], 5, "a stop after the cancel")
    # the map and odometry are in now (a goal sent before them waits, and a wall's is then ABORTED)
    move_base.send_goal(action_goal(*wall))
    assert move_base.wait_for_result(rospy_node.Duration(10))
    assert move_base.get_state() == GoalStatus.REJECTED and "lies in a wall" in move_base.get_goal_status_text()

    started = time.monotonic()
    move_base.send_goal(action_goal(*fake_robot.scenario.goal))
    wait_for(lambda: (commands(topics["cmd"], started)[:, 0] > 0).any(), 20, "driving again")
    goals.send(*fake_robot.scenario.goal)  # a goal on the topic preempts the action's, as in move_base
    assert move_base.wait_for_result(rospy_node.Duration(10))
    assert move_base.get_state() == GoalStatus.PREEMPTED
    assert move_base.get_goal_status_text() == "preempted by a goal on move_base_simple/goal"
    assert nav.poll() is None


def test_the_move_base_action_succeeds_at_the_goal(rospy_node, launch, topics, move_base):
    from actionlib_msgs.msg import GoalStatus

    scenario = load_scenario("static")
    sim = launch("sim", "--scenario", "static", "--speed", "5")
    wait_for(lambda: topics["odom"].messages(), 60, f"the sim's odometry; log:\n{log_text(sim)}")
    nav = launch("navigate")
    assert move_base.wait_for_server(rospy_node.Duration(60)), log_text(nav)
    move_base.send_goal(action_goal(*scenario.goal))
    assert move_base.wait_for_result(rospy_node.Duration(120)), f"{log_text(sim)}\n{log_text(nav)}"
    assert move_base.get_state() == GoalStatus.SUCCEEDED and move_base.get_goal_status_text() == "goal reached"

    def distance() -> float:
        last = topics["odom"].messages()[-1].pose.pose.position
        return float(np.hypot(last.x - scenario.goal[0], last.y - scenario.goal[1]))

    # the node judged its own odometry; this process's recorder may lag behind it on a loaded host
    wait_for(lambda: distance() <= 0.16, 15, f"the recorded odometry at the goal (now {distance():.2f} m away)")
    stop(sim)
