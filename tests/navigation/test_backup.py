"""The backup after a stall (`NavigatorConfig.backup_distance`, Nav2's BackUp behaviour): a
stalled robot with room behind it drives straight back, then goes on; never into an obstacle,
never when off or when the robot may not reverse."""

from dataclasses import replace

import numpy as np
import pytest

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile
from navlearn.errors import ConfigError
from navlearn.maps import GridMap
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.registry import make_global_planner

RES = 0.05
GOAL = (4.0, 1.5)
NO_RETURNS = Scan(np.full(8, np.inf), np.linspace(-np.pi, np.pi, 8, endpoint=False))


def _room(wall_behind: bool = False) -> GridMap:
    """A 5 x 3 m room; a wall at x = 2.5 m with doors at y = 1.5 m and 2.5-3 m; with
    `wall_behind`, another at x = 1.85-1.9 m, 0.2 m behind a robot at x = 2.1 m, with a door far off."""
    occ = np.zeros((60, 100), bool)
    occ[:, 50] = True
    occ[28:33, 50] = False
    occ[50:60, 50] = False
    if wall_behind:
        occ[:, 37] = True  # its face 0.2 m behind the centre: a 0.15 m backup would touch it
        occ[0:5, 37] = False
    return GridMap.from_occupancy(occ, RES)


def _navigator(grid: GridMap, config: NavigatorConfig, profile: RobotProfile = TURTLEBOT3_BURGER) -> Navigator:
    nav = Navigator(make_global_planner("astar"), DWAPlanner(profile), profile, config)
    nav.set_map(grid)
    nav.update_odometry([2.1, 1.5, 0.0], [0.0, 0.0], 0.0)
    nav.update_scan(NO_RETURNS, 0.0)
    assert nav.set_goal(GOAL, 0.0).status == "accepted"
    return nav


def _run(nav: Navigator, seconds: float, start: float = 0.0, x0: float = 2.1, follow: bool = False) -> list:
    """Steps of 0.1 s cycles from `start` [s]; the odometry stays at (x0, 1.5) m heading +x, or,
    with `follow`, moves by each command (a backup moves it back)."""
    x, steps = x0, []
    for i in range(int(round(seconds / 0.1))):
        now = start + i * 0.1
        nav.update_odometry([x, 1.5, 0.0], [0.0, 0.0], now)
        nav.update_scan(NO_RETURNS, now)
        step = nav.step(now)
        steps.append(step)
        if follow and step.reason == "backup":
            x += float(step.command[0]) * 0.1
    return steps


BACKUP = NavigatorConfig(backup_distance=0.15)


def test_a_stalled_robot_with_room_behind_backs_up_then_goes_on():
    nav = _navigator(_room(), BACKUP)
    steps = _run(nav, 20.0, follow=True)
    reasons = [s.reason for s in steps]
    first = reasons.index("backup")
    assert first == 100 and nav.stalls == 1 and nav.backups == 1  # at the 10 s stall
    backing = steps[first : first + 60]
    assert all(s.reason == "backup" and s.command.tolist() == [-0.025, 0.0] for s in backing)  # 0.15 m at 0.025 m/s
    assert steps[first + 61].reason == "drive"  # then on, along the path planned at the stall
    assert backing[0].new_plan is not None


def test_a_backup_that_does_not_move_the_robot_ends_in_its_time_and_the_check_goes_on():
    nav = _navigator(_room(), BACKUP)
    steps = _run(nav, 23.0)  # the odometry never moves
    reasons = [s.reason for s in steps]
    assert reasons[:100] == ["drive"] * 100 and reasons[100:220] == ["backup"] * 120  # 2 x 0.15 m / 0.025 m/s
    assert nav.stalls == 2 and nav.backups == 2  # still held 12 s after the first stall: a second one


def test_no_backup_into_a_wall_when_off_or_when_the_robot_may_not_reverse():
    blocked = _navigator(_room(wall_behind=True), BACKUP)
    off = _navigator(_room(), NavigatorConfig())
    forward_only = _navigator(_room(), BACKUP, replace(TURTLEBOT3_BURGER, v_reverse=0.0))
    for nav in (blocked, off, forward_only):
        steps = _run(nav, 12.0)
        assert nav.stalls == 1 and nav.backups == 0
        assert all(s.reason != "backup" and s.command[0] >= 0 for s in steps)
    assert NavigatorConfig().backup_distance == 0.0  # opt-in


def test_only_the_motors_take_reverse_commands_down_to_v_reverse():
    assert TURTLEBOT3_BURGER.clip_command([-1.0, 0.0]).tolist() == [0.0, 0.0]  # a local planner's: v_min
    for broken in ([0.1, np.nan], [np.inf, 0.5], [0.2, -np.inf]):  # drove on at 0.1 m/s before: one stops
        assert TURTLEBOT3_BURGER.clip_command(broken).tolist() == [0.0, 0.0]
    assert TURTLEBOT3_BURGER.clip_command([[0.1, np.nan], [0.1, 0.2]]).tolist() == [[0.0, 0.0], [0.1, 0.2]]
    assert TURTLEBOT3_BURGER.clip_command([-1.0, 0.0], reverse=True).tolist() == [-0.22, 0.0]
    assert replace(TURTLEBOT3_BURGER, v_reverse=0.0).clip_command([-1.0, 0.0], reverse=True).tolist() == [0.0, 0.0]


@pytest.mark.parametrize("field, value", [("backup_distance", -0.1), ("backup_distance", 2.0), ("backup_speed", 0.0)])
def test_bad_backup_settings_are_named(field: str, value: float):
    with pytest.raises(ConfigError, match=field):
        NavigatorConfig(**{field: value})


def test_the_ros_node_passes_its_backup_distance_on():
    from navlearn.ros.config import NodeConfig
    from navlearn.ros.core import node_navigator

    assert node_navigator().config.backup_distance == 0.0
    assert node_navigator(NodeConfig(backup_distance=0.15)).config.backup_distance == 0.15
    with pytest.raises(ConfigError, match="backup_distance"):
        NodeConfig(backup_distance=-1.0)
