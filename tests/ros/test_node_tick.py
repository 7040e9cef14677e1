"""The node's tick, built in this test process (a rospy node on the test roscore): an exception
in the navigation cycle is logged and answered with a zero command, and the next tick drives on
(it would otherwise end rospy's Timer thread and leave the base on its last command)."""

from __future__ import annotations

import numpy as np

from tests.ros.conftest import Recorder, wait_for

NS = "/tick_test"


def test_a_failing_cycle_is_logged_and_answered_with_a_zero_command(rospy_node):
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Log

    from navlearn.navigation import Step
    from navlearn.ros.config import NodeConfig
    from navlearn.ros.node import NavigationNode

    topics = ("map", "odom", "scan", "goal", "cmd_vel", "plan", "markers")
    node = NavigationNode(NodeConfig(**{f"{t}_topic": f"{NS}/{t}" for t in topics}, action_topic=""))  # no server
    node._timer.shutdown()  # this test calls the tick itself
    cmds, logs = Recorder(rospy_node, f"{NS}/cmd_vel", Twist), Recorder(rospy_node, "/rosout", Log)
    steps = iter([RuntimeError("broken costmap"), Step(np.array([0.1, 0.2]), "drive")])

    def step(now: float) -> Step:
        out = next(steps)
        if isinstance(out, Exception):
            raise out
        return out

    try:
        wait_for(lambda: node.cmd_pub.get_num_connections() > 0, 10, "the recorder's connection")
        node.navigator.step = step  # type: ignore[method-assign]
        node._tick(None)  # raises nothing
        wait_for(lambda: len(cmds.messages()) == 1, 10, "the zero command")
        me = rospy_node.get_name()  # this process's log lines only
        errors = lambda: [m.msg for m in logs.messages() if m.level == Log.ERROR and m.name == me]  # noqa: E731
        wait_for(lambda: any("RuntimeError: broken costmap" in m for m in errors()), 10, "the error log")
        assert "zero command sent" in errors()[-1]
        node._tick(None)  # the next cycle drives on
        wait_for(lambda: len(cmds.messages()) == 2, 10, "the next command")
        first, second = cmds.messages()
        assert (first.linear.x, first.angular.z) == (0.0, 0.0) and (second.linear.x, second.angular.z) == (0.1, 0.2)
    finally:
        cmds.close()
        logs.close()
        for sub in node._subs:
            sub.unregister()
        for pub in (node.cmd_pub, node.plan_pub, node.marker_pub):
            pub.unregister()


def test_a_slow_cycle_and_an_impossible_pose_are_logged(rospy_node):
    """A cycle longer than the period (a simulation run faster than the host keeps up) and a
    pose off the map or in a wall (a localiser lost) went unsaid."""
    import time

    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Log

    from navlearn.navigation import Step
    from navlearn.ros.config import NodeConfig
    from navlearn.ros.node import NavigationNode
    from navlearn.sim.scenarios import load_scenario

    topics = ("map", "odom", "scan", "goal", "cmd_vel", "plan", "markers")
    node = NavigationNode(NodeConfig(**{f"{t}_topic": f"{NS}2/{t}" for t in topics}, action_topic=""))
    node._timer.shutdown()  # this test calls the tick itself
    logs = Recorder(rospy_node, "/rosout", Log)
    me = rospy_node.get_name()
    warnings = lambda: [m.msg for m in logs.messages() if m.level == Log.WARN and m.name == me]  # noqa: E731

    def slow_step(now: float) -> Step:
        time.sleep(0.15)  # the period is 0.1 s
        return Step(np.zeros(2), "idle")

    try:
        node.navigator.step = slow_step  # type: ignore[method-assign]
        node._tick(None)
        wait_for(lambda: any("a navigator cycle took" in m for m in warnings()), 10, "the slow-cycle warning")
        grid = load_scenario("static").grid
        node.navigator.set_map(grid)
        wall = grid.cell_to_world(np.argwhere(grid.data == 100)[:1])[0]
        for (x, y), where in (((wall[0], wall[1]), "in a wall of the map"), ((99.0, 99.0), "off the map")):
            msg = Odometry()
            msg.header.frame_id = "map"
            msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.orientation.w = x, y, 1.0
            node._on_odom(msg)
            wait_for(lambda w=where: any(w in m for m in warnings()), 10, f"the warning {where!r}")
    finally:
        logs.close()
        for sub in node._subs:
            sub.unregister()
        for pub in (node.cmd_pub, node.plan_pub, node.marker_pub):
            pub.unregister()
