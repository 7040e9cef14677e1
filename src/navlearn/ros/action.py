"""move_base's action interface for the navigation node: a move_base_msgs/MoveBaseAction server.

One goal at a time, as move_base: a new goal (from the action or the goal topic) preempts the one
in force. A goal the navigator rejects at once (a wall, off the map, a frame tf cannot place) is
REJECTED with the reason; an accepted one is ACTIVE, with the robot's pose as feedback at every
tick, and ends SUCCEEDED when the navigator reaches it, ABORTED when the navigator drops it later
(no path once its plan is done, a new map that rules it out) or the node shuts down, PREEMPTED on
a cancel or a newer goal. The result text says why. The navigator keeps trying through stalls
(no patience timeout, unlike move_base): a client that wants one cancels.

Locks: actionlib calls `_on_goal` and `_on_cancel` holding its server's lock, and they take the
node's; the node takes the server's lock (`after_step`, `replaced`, `shutdown`) only after
releasing its own, so the two are always taken in that order.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import actionlib
import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseFeedback
from numpy.typing import NDArray

from navlearn.navigation import GoalDecision, Step
from navlearn.ros.convert import quaternion_from_yaw


def pose_msg(pose: NDArray[np.float64], frame_id: str) -> PoseStamped:
    """geometry_msgs/PoseStamped of (x [m], y [m], yaw [rad]), stamped now."""
    msg = PoseStamped()
    msg.header.frame_id, msg.header.stamp = frame_id, rospy.get_rostime()
    msg.pose.position.x, msg.pose.position.y = float(pose[0]), float(pose[1])
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = quaternion_from_yaw(float(pose[2]))
    return msg


class GoalAction:
    """The action server over the node's goals.

    `take_goal(target_pose)` hands a goal to the navigator (a fresh plan, even to the goal in
    force) and returns its decision and the serial number the node gave it; `cancel_goal()` drops
    the navigator's goal. `after_step` is told each tick's step with the serial number of the goal
    it was computed for, so a step of an older goal never ends a newer one."""

    def __init__(
        self,
        name: str,
        take_goal: Callable[[PoseStamped], tuple[GoalDecision, int]],
        cancel_goal: Callable[[], None],
    ) -> None:
        self._take_goal, self._cancel_goal = take_goal, cancel_goal
        self._active: Any = None  # the ServerGoalHandle in force
        self._serial = -1
        self._server = actionlib.ActionServer(name, MoveBaseAction, self._on_goal, self._on_cancel, auto_start=False)

    def start(self) -> None:
        self._server.start()
        # actionlib's status timer raises in its thread when ROS time jumps back (a bag played
        # again), and the status stops: one that starts over instead, as the node's tick does
        timer = getattr(self._server, "status_timer", None)
        if timer is not None:
            timer.shutdown()
            period = rospy.Duration(1.0 / self._server.status_frequency)
            self._server.status_timer = rospy.Timer(period, self._server.publish_status_async, reset=True)

    def _on_goal(self, handle: Any) -> None:
        decision, serial = self._take_goal(handle.get_goal().target_pose)
        self._end("set_canceled", "preempted by a new goal")
        if decision.status == "rejected":
            handle.set_rejected(text=decision.reason)
            return
        handle.set_accepted(text=decision.reason)
        self._active, self._serial = handle, serial

    def _on_cancel(self, handle: Any) -> None:
        if self._active is not None and handle == self._active:
            self._cancel_goal()
            self._end("set_canceled", "canceled")

    def _end(self, how: str, text: str) -> None:
        """End the goal in force, if any, by its handle's method `how` (set_succeeded, ...)."""
        if self._active is not None:
            getattr(self._active, how)(text=text)
            self._active = None

    def after_step(self, serial: int, step: Step, pose: NDArray[np.float64] | None, frame_id: str) -> None:
        """End the goal in force by a step computed for it, or publish `pose` (x [m], y [m], yaw
        [rad] in `frame_id`) as its feedback (no message at all without a goal in force)."""
        with self._server.lock:
            if self._active is None or serial != self._serial:
                return
            if step.reason == "goal_reached":
                self._end("set_succeeded", "goal reached")
            elif step.goal is not None and step.goal.status == "rejected":
                self._end("set_aborted", step.goal.reason)
            elif pose is not None:
                self._active.publish_feedback(MoveBaseFeedback(base_position=pose_msg(pose, frame_id)))

    def replaced(self, serial: int, text: str) -> None:
        """Preempt the goal in force if it is older than the goal of `serial`, which came by
        another way (an action goal taken after it is the navigator's now, and stays)."""
        with self._server.lock:
            if self._serial < serial:
                self._end("set_canceled", text)

    def shutdown(self) -> None:
        with self._server.lock:
            self._end("set_aborted", "the navigator shut down")
