"""The node's ROS-free logic: staleness, goal validation, command safety, planner factories."""

from __future__ import annotations

import subprocess
import sys
import time
from importlib.resources import files
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from navlearn.cli.main import main
from navlearn.control.base import Command, Scan
from navlearn.control.kinematics import TURTLEBOT3_BURGER, robot_profile
from navlearn.errors import ConfigError, InputError, NavlearnError, PluginError
from navlearn.navigation import Navigator
from navlearn.navigation.navigator import GoalDecision
from navlearn.registry import make_global_planner, make_local_planner
from navlearn.ros import convert
from navlearn.ros.config import NodeConfig
from navlearn.ros.core import check_node_files, node_navigator
from navlearn.sim.episode import SimulatedRobot
from navlearn.sim.scenarios import load_scenario


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("static")


def ready(scenario, **config) -> tuple[Navigator, SimulatedRobot]:
    """A navigator with the scenario's map, odometry and a scan at t = 0; its re-plans in the
    cycle unless `background_replans` is given (so that the runs do not depend on the host)."""
    nav = node_navigator(NodeConfig(**{"background_replans": False, **config}))
    robot = SimulatedRobot(scenario, freeze_on_collision=True)
    nav.set_map(scenario.grid)
    nav.update_odometry(robot.pose, robot.velocity, 0.0)
    nav.update_scan(robot.scan(), 0.0)
    return nav, robot


def decided(nav: Navigator, decision: GoalDecision | None, now: float) -> GoalDecision:
    """The goal's decision once its first plan, in the node's worker thread, is done (cycles at
    `now`, at most 10 s of waiting)."""
    for _ in range(1000):
        assert decision is not None
        if decision.status != "planning":
            return decision
        time.sleep(0.01)
        decision = nav.step(now).goal or decision
    raise AssertionError("the goal's first plan never came")


def test_a_goal_waits_for_map_and_odometry_then_drives(scenario):
    nav = node_navigator()
    assert nav.set_goal(scenario.goal, 0.0).status == "waiting"
    assert nav.step(0.0).reason == "idle"
    nav.set_map(scenario.grid)
    robot = SimulatedRobot(scenario, freeze_on_collision=True)
    nav.update_odometry(robot.pose, robot.velocity, 0.1)
    nav.update_scan(robot.scan(), 0.1)
    step = nav.step(0.1)
    for _ in range(1000):  # the first plan runs in the node's worker thread: at most 10 s here
        if step.reason != "planning":
            break
        time.sleep(0.01)
        step = nav.step(0.1)
    assert step.goal is not None and step.goal.status == "accepted"
    assert step.reason == "drive" and step.new_plan is not None and np.allclose(step.new_plan[-1], scenario.goal)
    assert step.cycle is not None and step.cycle.valid.any()


def test_the_navigator_drives_the_simulated_robot_to_the_goal(scenario):
    nav, robot = ready(scenario)
    assert nav.set_goal(scenario.goal, 0.0).status == "accepted"
    reasons = []
    for _ in range(400):
        step = nav.step(robot.time)
        reasons.append(step.reason)
        if step.reason == "goal_reached":
            break
        robot.step(step.command)
        nav.update_odometry(robot.pose, robot.velocity, robot.time)
        nav.update_scan(robot.scan(), robot.time)
    assert reasons[-1] == "goal_reached" and not robot.collided and robot.goal_distance() <= 0.15
    assert set(reasons[:-1]) == {"drive"}
    assert nav.step(robot.time).reason == "idle"


@pytest.mark.parametrize(("which", "reason"), [("scan", "stale_scan"), ("odom", "stale_odom")])
def test_stale_inputs_stop_the_robot(scenario, which, reason):
    nav, robot = ready(scenario, scan_timeout=0.5, odom_timeout=0.5)
    nav.set_goal(scenario.goal, 0.0)
    assert nav.step(0.5).reason == "drive"  # exactly the timeout: still fresh
    if which == "scan":
        nav.update_odometry(robot.pose, robot.velocity, 0.6)
    else:
        nav.update_scan(robot.scan(), 0.6)
    step = nav.step(0.6)
    assert step.reason == reason and np.array_equal(step.command, [0.0, 0.0])


def test_bad_goals_are_rejected_with_reasons(scenario):
    nav, _ = ready(scenario)
    grid = scenario.grid
    wall = grid.cell_to_world(np.argwhere(grid.data == 100)[:1])[0]
    occ = grid.data == 100
    beside = np.argwhere((grid.data[:, 1:] == 0) & occ[:, :-1])[0] + (0, 1)  # a free cell right of a wall
    near_wall = grid.cell_to_world(beside[None])[0]
    for goal, words in (
        (wall, "lies in a wall"),
        (near_wall, "within the robot's radius of one"),
        ((-50.0, 3.0), "lies off the map"),
        ((np.nan, 1.0), "finite"),
    ):
        decision = nav.set_goal(goal, 0.0)
        assert decision.status == "rejected" and words in decision.reason, decision.reason
    assert nav.step(0.0).reason == "idle"


def test_an_unreachable_goal_is_rejected(scenario):
    # a free pocket walled off from the start: the goal cell is fine, A* finds no path
    data = np.zeros((40, 40), np.int8)
    data[:, 20] = 100
    from navlearn.maps import GridMap

    nav = node_navigator()
    nav.set_map(GridMap(data, 0.05))
    nav.update_odometry((0.5, 1.0, 0.0), (0.0, 0.0), 0.0)
    decision = decided(nav, nav.set_goal((1.5, 1.0), 0.0), 0.0)
    assert decision.status == "rejected" and decision.reason.startswith("no path to goal (1.50, 1.00): NO_PATH")
    assert nav.goal is None


class Wild:
    """A local planner that returns whatever it is told."""

    def __init__(self, command: tuple[float, float]) -> None:
        self.command = command

    def set_plan(self, path, goal_xy) -> None:
        pass

    def compute(self, state, scan) -> Command:
        return Command(*self.command)

    def goal_reached(self, state) -> bool:
        return False


@pytest.mark.parametrize(
    ("raw", "safe"),
    [
        ((5.0, -9.0), (0.22, -2.84)),
        ((-1.0, 9.0), (0.0, 2.84)),
        ((0.1, -0.5), (0.1, -0.5)),
    ],
)
def test_commands_are_clipped_to_the_limits(scenario, raw, safe):
    nav, _ = ready(scenario)
    nav.set_goal(scenario.goal, 0.0)
    nav.local = Wild(raw)
    step = nav.step(0.1)
    assert step.reason == "drive" and np.allclose(step.command, safe)


@pytest.mark.parametrize("raw", [(np.nan, 1.0), (5.0, -np.inf)])
def test_a_non_finite_command_is_the_planners_error(scenario, raw):
    """A NaN or inf command raises (it became a stop, or half of one: NaN v and w 1.0 turned on
    the spot); the ROS node sends a zero command for a cycle that raises."""
    nav, _ = ready(scenario)
    nav.set_goal(scenario.goal, 0.0)
    nav.local = Wild(raw)
    with pytest.raises(PluginError, match="Wild.compute returned Command"):
        nav.step(0.1)


def test_no_valid_candidate_stops_instead_of_recovering(scenario):
    nav, robot = ready(scenario)
    nav.set_goal(scenario.goal, 0.0)
    # a wall of returns all around, closer than the robot's radius: every candidate collides
    ranges = np.full(len(robot.world.lidar.angles), 0.05)
    nav.update_scan(Scan(ranges, robot.world.lidar.angles), 0.1)
    step = nav.step(0.1)
    assert step.reason == "no_valid_candidate" and np.array_equal(step.command, [0.0, 0.0])
    assert step.cycle is not None and step.cycle.mode == "recovery"  # DWA alone would have turned


def test_planner_factories():
    assert make_local_planner("dwa", TURTLEBOT3_BURGER).profile is TURTLEBOT3_BURGER
    assert node_navigator(NodeConfig(local_planner="learned")).local.profile is TURTLEBOT3_BURGER  # shipped PPO
    with pytest.raises(ConfigError, match="needs a model file"):
        make_local_planner("learned", TURTLEBOT3_BURGER)
    with pytest.raises(NavlearnError, match="nonexistent"):
        make_local_planner("learned", TURTLEBOT3_BURGER, model="/nonexistent/model.pt")
    with pytest.raises(ConfigError, match="unknown local planner 'pid'"):
        make_local_planner("pid", TURTLEBOT3_BURGER)
    with pytest.raises(NavlearnError, match="model file not found: /nonexistent/model.pt"):
        make_global_planner("neural", "/nonexistent/model.pt")
    assert node_navigator(NodeConfig(global_planner="neural")).global_planner.fallback  # shipped, A* behind it
    bounded = node_navigator(NodeConfig(global_planner="neural", global_max_window=256)).global_planner
    assert bounded.sizes == (64, 128, 192, 256)  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match="largest window side is for the neural global planners, not 'astar'"):
        node_navigator(NodeConfig(global_max_window=256))
    for bad in (0, 2048):
        with pytest.raises(ConfigError, match="global_max_window must be an integer 1..1024"):
            NodeConfig(global_max_window=bad)
    for field, value, kind in [
        ("global_max_window", 256.0, "an integer"),
        ("rate", "fast", "a number"),
        ("rate", True, "a number"),
        ("global_planner", 3, "a string"),
    ]:
        with pytest.raises(ConfigError, match=f"NodeConfig.{field} must be {kind}, got {value!r}"):
            NodeConfig(**{field: value})
    assert node_navigator().background_replans  # the tick never waits for a goal's plan or a re-plan
    assert not node_navigator(NodeConfig(background_replans=False)).background_replans
    with pytest.raises(ConfigError, match="NodeConfig.background_replans must be true or false, got 'no'"):
        NodeConfig(background_replans="no")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="unknown local planner 'pid'; available: dwa, teacher, bc, ppo, learned"):
        NodeConfig(local_planner="pid")
    with pytest.raises(ConfigError, match="rate must be > 0"):
        NodeConfig(rate=0.0)


def test_a_rate_other_than_the_robots_and_bad_files_are_refused_before_the_master(tmp_path):
    """At --rate 20 the Burger (dt 0.1 s) accelerated at twice acc_v; a missing model file was
    named only once a ROS master answered."""
    with pytest.raises(ConfigError, match=r"rate 20 Hz is not the robot profile's 1 / dt = 10 Hz"):
        check_node_files(NodeConfig(rate=20.0))
    with pytest.raises(ConfigError, match=r"set rate 10 or a profile with dt 0.05"):
        node_navigator(NodeConfig(rate=20.0))
    fast = tmp_path / "fast.yaml"
    fast.write_text("radius: 0.2\nv_max: 0.4\nw_max: 2.0\nacc_v: 1.0\nacc_w: 2.0\ndt: 0.05\n")
    check_node_files(NodeConfig(rate=20.0, robot=str(fast)))  # its own period
    check_node_files(NodeConfig(robot=str(fast)), rate=False)  # the rate may be a ROS parameter yet
    with pytest.raises(InputError, match="model file not found: nope.pt"):
        check_node_files(NodeConfig(local_planner="learned", local_model="nope.pt"))
    with pytest.raises(ConfigError, match="no such file"):
        check_node_files(NodeConfig(dwa_config=str(tmp_path / "dwa.yaml")))


def test_robot_profiles_by_name_or_yaml(tmp_path):
    assert robot_profile("jackal").name == "jackal"
    (tmp_path / "bot.yaml").write_text("name: bot\nradius: 0.2\nv_max: 0.4\nw_max: 2.0\nacc_v: 1.0\nacc_w: 2.0\n")
    assert robot_profile(str(tmp_path / "bot.yaml")).v_max == 0.4
    with pytest.raises(ConfigError, match="unknown robot profile 'r2d2'"):
        robot_profile("r2d2")


def test_message_conversions():
    for yaw in (0.0, 1.0, -2.5, np.pi):
        x, y, z, w = convert.quaternion_from_yaw(yaw)
        assert np.isclose(np.cos(convert.yaw_from_quaternion(SimpleNamespace(x=x, y=y, z=z, w=w)) - yaw), 1.0)
    msg = SimpleNamespace(
        ranges=[0.5, np.inf, np.nan, 0.05, -np.inf, 9.0, 3.5],
        angle_min=-1.0,
        angle_increment=0.5,
        range_min=0.12,
        range_max=3.5,
    )
    scan = convert.scan_from_msg(msg)
    assert np.array_equal(scan.ranges, [0.5, np.inf, np.nan, np.inf, 0.12, np.inf, 3.5], equal_nan=True)
    assert np.allclose(scan.angles, -1.0 + 0.5 * np.arange(7)) and scan.range_max == 3.5
    pose = SimpleNamespace(
        position=SimpleNamespace(x=1.0, y=2.0), orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0)
    )
    info = SimpleNamespace(width=3, height=2, resolution=0.1, origin=pose)
    grid = convert.grid_from_msg(SimpleNamespace(info=info, data=[0, 100, -1, 0, 0, 100]))
    assert grid.shape == (2, 3) and grid.data[0, 1] == 100 and grid.data[1, 2] == 100 and grid.origin == (1.0, 2.0, 0.0)
    with pytest.raises(Exception, match="width x height"):
        convert.grid_from_msg(SimpleNamespace(info=info, data=[0, 0]))
    assert convert.scan_geometry(np.array([0.0, 0.5, 1.0])) == (0.0, 1.0, 0.5)
    traj = np.zeros((3, 4, 3))
    traj[:, :, 0] = np.arange(4)
    segments = convert.candidate_segments(traj, np.array([True, False, True]))
    assert segments.shape == (6, 2, 2) and np.array_equal(segments[0], [[0.0, 0.0], [1.0, 0.0]])


def test_the_ros_modules_import_without_rospy_rosbags_or_torch():
    code = (
        "import sys, navlearn.cli.main, navlearn.ros.core, navlearn.ros.convert, navlearn.ros.bag, "
        "navlearn.ros.replay; bad = [m for m in ('rospy', 'rosbags', 'torch') if m in sys.modules]; assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_the_nodes_switches_parse_as_true_or_false(capsys):
    from navlearn.cli.ros import boolean

    assert [boolean(t) for t in ("false", "True", "0", "on", " OFF ")] == [False, True, False, True, False]
    with pytest.raises(SystemExit):  # bool("false") would have been True
        main(["ros", "navigate", "--background-replans", "maybe"])
    assert "--background-replans: must be true or false, got 'maybe'" in capsys.readouterr().err


def test_ros_commands_say_what_to_install_without_rospy(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "rospy", None)  # import rospy raises ImportError
    assert main(["ros", "navigate"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(
        "navlearn: error: ROS 1's rospy is not importable: install it (Debian: apt-get install ros-core"
    )
    assert "\n" not in err


def test_the_shipped_rviz_configs_show_the_node_and_bag_topics():
    from navlearn.ros.bag import MSGTYPES

    root = files("navlearn") / "data" / "ros"
    live = yaml.safe_load((root / "navlearn.rviz").read_text())["Visualization Manager"]
    topics = {d["Name"]: d.get("Topic", d.get("Marker Topic")) for d in live["Displays"]}
    cfg = NodeConfig()
    assert topics["Map"] == f"/{cfg.map_topic}" and topics["Scan"] == f"/{cfg.scan_topic}"
    assert topics["Plan"] == "/navlearn_navigator/plan" and cfg.plan_topic == "~plan"
    assert topics["DWA candidates"] == "/navlearn_navigator/candidates" and cfg.markers_topic == "~candidates"
    assert {"Class": "rviz/SetGoal", "Topic": f"/{cfg.goal_topic}"} in live["Tools"]
    assert live["Global Options"]["Fixed Frame"] == cfg.frame_id
    played = yaml.safe_load((root / "navlearn_bag.rviz").read_text())["Visualization Manager"]
    shown = {d["Topic"]["Value"] for d in played["Displays"] if "Topic" in d}
    assert shown == {"/map", "/scan", "/plan", "/goal_pose", "/odom"} and shown <= set(MSGTYPES)


def test_a_new_map_replans_at_once_and_periodic_replans_follow_the_period(scenario):
    def step(nav, robot, t):  # fresh odometry and scan at t
        nav.update_odometry(robot.pose, robot.velocity, t)
        nav.update_scan(robot.scan(), t)
        return nav.step(t)

    nav, robot = ready(scenario, replan_period=0.0)
    nav.set_goal(scenario.goal, 0.0)
    assert step(nav, robot, 0.1).new_plan is None and step(nav, robot, 5.0).new_plan is None  # never, by the period
    first = nav.path
    nav.set_map(scenario.grid)
    replanned = step(nav, robot, 5.1).new_plan
    assert replanned is not None and nav.path is replanned and nav.path is not first
    assert step(nav, robot, 5.2).new_plan is None
    nav, robot = ready(scenario, replan_period=1.0)  # in the cycle: at the period
    nav.set_goal(scenario.goal, 0.0)
    replanned = [step(nav, robot, t).new_plan is not None for t in (0.5, 0.99, 1.0, 1.5, 2.0)]
    assert replanned == [False, False, True, False, True]
    nav, robot = ready(scenario, replan_period=1.0, background_replans=True)  # the node's: once it is ready
    assert decided(nav, nav.set_goal(scenario.goal, 0.0), 0.0).status == "accepted"
    assert step(nav, robot, 1.0).new_plan is None
    nav._replan.answer.result(10.0)  # type: ignore[union-attr]
    assert step(nav, robot, 1.1).new_plan is not None and nav.replans == 1


def test_the_neural_global_planner_plans_the_goal(scenario, tmp_path):
    from navlearn.planning.neural.model import ModelConfig, build_model, save_model
    from navlearn.planning.neural.planner import NeuralPlanner

    config = ModelConfig(variant="fast", size=32, width=8)
    save_model(tmp_path / "m.pt", build_model(config), config)
    nav, _ = ready(scenario, global_planner="neural", global_model=str(tmp_path / "m.pt"))
    assert isinstance(nav.global_planner, NeuralPlanner) and nav.global_planner.fallback  # untrained: A* steps in
    decision = nav.set_goal(scenario.goal, 0.0)
    assert decision.status == "accepted" and np.allclose(decision.path[-1], scenario.goal)


@pytest.mark.parametrize(
    ("ranges", "angles", "range_max", "needle"),
    [
        ([], [], 3.5, "at least one beam"),
        ([1.0, 1.0], [0.0], 3.5, "got (2,) ranges and (1,) angles"),
        ([1.0, 1.0], [0.0, np.nan], 3.5, "beam angles must be finite"),
        ([1.0], [0.0], np.inf, "range_max must be a finite number > 0, got inf"),
        ([1.0], [0.0], 0.0, "range_max must be a finite number > 0"),
        ([1.0], [0.0], None, "range_max must be a finite number > 0, got None"),
        (["a"], [0.0], 3.5, "ranges and angles must be arrays of numbers"),
    ],
)
def test_bad_scans_are_ignored_and_the_robot_stops(scenario, ranges, angles, range_max, needle):
    nav, robot = ready(scenario)
    nav.set_goal(scenario.goal, 0.0)
    nav.update_odometry(robot.pose, robot.velocity, 0.8)
    problem = nav.update_scan(Scan(np.array(ranges), np.array(angles), range_max), 0.8)
    assert needle in problem
    assert nav.step(0.8).reason == "stale_scan"  # the last good scan (t = 0) is too old: stop


@pytest.mark.parametrize(
    ("pose", "velocity"),
    [((np.nan, 0.0, 0.0), (0.0, 0.0)), ((0.0, 0.0, 0.0), (np.inf, 0.0)), ((0.0, 0.0), (0.0, 0.0)), ("abc", (0.0, 0.0))],
)
def test_bad_odometry_is_ignored_and_the_robot_stops(scenario, pose, velocity):
    nav, robot = ready(scenario)
    nav.set_goal(scenario.goal, 0.0)
    nav.update_scan(robot.scan(), 0.8)
    assert "odometry ignored" in nav.update_odometry(pose, velocity, 0.8)
    step = nav.step(0.8)
    assert step.reason == "stale_odom" and np.array_equal(step.command, [0.0, 0.0])


def test_nan_ranges_are_no_returns_and_commands_stay_finite(scenario):
    nav, robot = ready(scenario)
    nav.set_goal(scenario.goal, 0.0)
    scan = robot.scan()
    ranges = scan.ranges.copy()
    ranges[::3] = np.nan
    assert nav.update_scan(Scan(ranges, scan.angles, scan.range_max), 0.1) == ""
    step = nav.step(0.1)
    assert step.reason == "drive" and np.isfinite(step.command).all()


def test_a_scan_of_nothing_but_nan_is_no_clear_view(scenario):
    nav, robot = ready(scenario)
    nav.set_goal(scenario.goal, 0.0)
    scan = robot.scan()
    assert nav.update_scan(scan, 0.1) == "" and nav.step(0.1).reason == "drive"
    blind = Scan(np.full_like(scan.ranges, np.nan), scan.angles, scan.range_max)  # a blinded or failing lidar
    assert nav.update_scan(blind, 0.2).startswith("scan ignored: every range is NaN")
    nav.update_odometry(robot.pose, [0.0, 0.0], 1.0)
    step = nav.step(1.0)  # its last good scan has gone stale: the robot stops, not drives blind
    assert step.reason == "stale_scan" and np.array_equal(step.command, [0.0, 0.0])


@pytest.mark.parametrize("background", [False, True])
def test_the_same_goal_sent_again_keeps_its_path(scenario, background: bool):
    nav, robot = ready(scenario, background_replans=background)
    first = nav.set_goal(scenario.goal, 0.0)
    assert first.status == ("planning" if background else "accepted")
    assert nav.set_goal(np.add(scenario.goal, 0.005), 0.05).status == "unchanged"  # while it is planned, too
    if background:
        nav._replan.answer.exception(10.0)  # type: ignore[union-attr]
        assert nav.step(0.1).goal.status == "accepted"  # type: ignore[union-attr]
    path = nav.path
    assert path is not None and nav.set_goal(scenario.goal, 0.2).status == "unchanged" and nav.path is path
    step = nav.step(0.2)
    assert step.reason == "drive"  # not "planning": no zero command for a goal re-sent at 10 Hz
    other = nav.set_goal(np.add(scenario.goal, (0.0, -0.3)), 0.3)
    assert other.status == ("planning" if background else "accepted") and nav.path is not path


def test_the_goal_reached_sent_again_there_is_unchanged(scenario):
    nav, robot = ready(scenario)
    near = robot.pose[:2] + [0.1, 0.0]  # within the DWA's 0.15 m goal tolerance of the robot
    assert nav.set_goal(near, 0.0).status == "accepted"
    assert nav.step(0.0).reason == "goal_reached"
    assert nav.set_goal(near, 0.1).status == "unchanged"  # not a new 0.1 m path to creep along
    assert nav.step(0.1).reason == "idle"
    assert nav.set_goal(scenario.goal, 0.2).status == "accepted"


def test_topic_names_and_remappings_that_ros_refuses_are_refused_before_the_node_starts(capsys):  # type: ignore[no-untyped-def]
    """An empty --scan-topic and `a:=b:=c` were rospy tracebacks; 'bad topic!' left a node
    running without scans (a fuzz run's findings)."""
    from navlearn.cli.main import main

    for bad in ("", "bad topic!", "1scan"):
        with pytest.raises(ConfigError, match="NodeConfig.scan_topic must be a ROS topic name"):
            NodeConfig(scan_topic=bad)
    assert NodeConfig(scan_topic="/base_scan", plan_topic="~plan").scan_topic == "/base_scan"
    assert NodeConfig(action_topic="").action_topic == ""  # no action server (move_base beside the node)
    assert main(["ros", "navigate", "a:=b:=c"]) == 2
    assert "ROS remappings look like NAME:=VALUE" in capsys.readouterr().err


def _transform(x: float, y: float, roll: float, yaw: float) -> SimpleNamespace:
    """A geometry_msgs/Transform-like mount: translation (x, y, 0.2), rotation roll then yaw."""
    cr, sr, cy, sy = np.cos(roll / 2), np.sin(roll / 2), np.cos(yaw / 2), np.sin(yaw / 2)
    q = SimpleNamespace(x=sr * cy, y=sr * sy, z=cr * sy, w=cr * cy)  # yaw about z after roll about x
    return SimpleNamespace(translation=SimpleNamespace(x=x, y=y, z=0.2), rotation=q)


@pytest.mark.parametrize(("roll", "yaw"), [(0.0, 0.0), (0.0, np.pi), (np.pi, 0.0), (np.pi, 0.7)])
def test_a_scan_in_a_mounted_lidars_frame_is_seen_from_the_base(roll: float, yaw: float):
    """The node took scans only in base_frame (a real robot's are in its laser frame: it never
    drove, and the workaround, base_frame: laser, drove a rolled laser's robot away from its goal;
    a ROS review's finding). Each return lands where the mount puts it; a no-return keeps its
    direction."""
    angles = np.linspace(-np.pi, np.pi, 8, endpoint=False)
    ranges = np.array([1.0, 2.0, np.inf, 0.5, 1.5, np.nan, 3.0, 0.25])
    mount = _transform(0.1, -0.05, roll, yaw)
    seen = convert.scan_in_frame(Scan(ranges, angles, 3.5), mount)
    flip = -1.0 if roll else 1.0  # an upside-down laser sweeps the other way
    base_angle = yaw + flip * angles
    for i in np.flatnonzero(np.isfinite(ranges)):
        expected = np.array([0.1, -0.05]) + ranges[i] * np.array([np.cos(base_angle[i]), np.sin(base_angle[i])])
        got = seen.ranges[i] * np.array([np.cos(seen.angles[i]), np.sin(seen.angles[i])])
        assert np.allclose(got, expected), i
    for i in np.flatnonzero(~np.isfinite(ranges)):
        assert np.isnan(seen.ranges[i]) == np.isnan(ranges[i]) and not np.isfinite(seen.ranges[i])
        assert np.isclose(np.cos(seen.angles[i] - base_angle[i]), 1.0)
    assert seen.range_max == pytest.approx(3.5 + np.hypot(0.1, 0.05))
    same = convert.scan_in_frame(Scan(ranges, angles, 3.5), _transform(0.0, 0.0, 0.0, 0.0))
    assert np.array_equal(same.ranges[np.isfinite(ranges)], ranges[np.isfinite(ranges)])


@pytest.mark.parametrize(("roll", "yaw"), [(0.0, 0.0), (0.0, 0.7), (np.pi, -1.2)])
def test_a_point_of_a_child_frame_lands_where_its_transform_puts_it(roll: float, yaw: float):
    """A goal in another frame (odom, base_link) is moved into the planning frame: rotated, then
    offset by the child's position; a rolled frame mirrors y."""
    transform = _transform(2.0, -1.0, roll, yaw)
    flip = -1.0 if roll else 1.0
    x, y = 0.5, 0.25
    expected = np.array([2.0, -1.0]) + [
        np.cos(yaw) * x - np.sin(yaw) * flip * y,
        np.sin(yaw) * x + np.cos(yaw) * flip * y,
    ]
    assert np.allclose(convert.point_in_frame(np.array([x, y, 0.0]), transform), expected)
    zero = SimpleNamespace(translation=transform.translation, rotation=SimpleNamespace(x=0, y=0, z=0, w=0))
    with pytest.raises(InputError, match="zero quaternion"):
        convert.point_in_frame(np.zeros(3), zero)


def test_a_topic_goal_preempts_only_an_action_goal_older_than_itself():
    """The topic's goal was handed to the navigator, then the action goal in force preempted: an
    action goal taken in between was preempted while the robot drove to it, with no handle left
    to cancel it (a review's finding)."""
    from tests.ros.conftest import require

    require("actionlib")
    import threading

    from navlearn.ros.action import GoalAction

    class Handle:
        ended: list[str] = []

        def set_canceled(self, text: str) -> None:
            self.ended.append(text)

    action = GoalAction.__new__(GoalAction)  # its server and callbacks are the live tests'
    action._server = SimpleNamespace(lock=threading.RLock())
    action._active, action._serial = Handle(), 7
    action.replaced(6, "by an older topic goal")  # the action goal came after the topic's
    assert action._active is not None and Handle.ended == []
    action.replaced(8, "by a newer topic goal")
    assert action._active is None and Handle.ended == ["by a newer topic goal"]
