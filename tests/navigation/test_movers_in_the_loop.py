"""The navigation loop tells a mover-aware local planner of the moving obstacles: the lidar
tracker's tracks ("lidar") or the driver's truth ("oracle"); "off" tells it of none."""

import numpy as np
import pytest

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAConfig, DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.errors import ConfigError
from navlearn.maps import GridMap
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.planning.astar import astar_planner
from navlearn.registry import make_local_planner
from navlearn.sim.lidar import Lidar, LidarConfig


def _navigator(movers: str) -> tuple[Navigator, DWAPlanner, Lidar]:
    occ = np.zeros((120, 160), bool)
    occ[0], occ[-1], occ[:, 0], occ[:, -1] = True, True, True, True
    grid = GridMap.from_occupancy(occ, 0.05)
    local = DWAPlanner()
    navigator = Navigator(astar_planner(None, False), local, TURTLEBOT3_BURGER, NavigatorConfig(movers=movers))
    navigator.set_map(grid)
    navigator.update_odometry([1.0, 3.0, 0.0], [0.0, 0.0], 0.0)
    navigator.set_goal([7.0, 3.0], 0.0)
    return navigator, local, Lidar(LidarConfig(range_max=8.0), occ, grid.spec)


@pytest.mark.parametrize("source", ["off", "lidar"])
def test_the_lidar_tracks_reach_the_local_planner(source: str):
    navigator, local, lidar = _navigator(source)
    pose = np.array([1.0, 3.0, 0.0])
    for k in range(6):
        person = np.array([5.0, 2.0 + 0.06 * k])  # walking at 0.6 m/s across the route
        ranges = lidar.scan(pose[None], None, np.array([[*person, 0.25]]))[0]
        navigator.update_odometry(pose, [0.0, 0.0], 0.1 * k)
        navigator.update_scan(Scan(ranges, lidar.angles, 8.0), 0.1 * k)
        navigator.step(0.1 * k)
    if source == "off":
        assert navigator.movers.shape == (0, 5) and local.movers.shape == (0, 5)
    else:
        assert local.movers.shape == (1, 5) and np.array_equal(local.movers, navigator.movers)
        assert local.movers[0, :2] == pytest.approx(person, abs=0.15) and local.movers[0, 3] > 0.2


def test_the_oracle_is_what_the_driver_hands_over():
    navigator, local, lidar = _navigator("oracle")
    truth = np.array([[4.0, 3.0, -0.5, 0.0, 0.25]])
    assert navigator.update_movers(truth) == ""
    assert navigator.update_movers([[np.nan, 0, 0, 0, 0.2]]).startswith("movers ignored")
    navigator.update_scan(Scan(lidar.scan(np.array([[1.0, 3.0, 0.0]]))[0], lidar.angles, 8.0), 0.0)
    navigator.step(0.0)
    assert np.array_equal(local.movers, truth)


def test_dwa_dynamic_adds_its_critic_and_bad_sources_are_named():
    planner = make_local_planner("dwa_dynamic", TURTLEBOT3_BURGER)
    assert isinstance(planner, DWAPlanner) and planner.config.critics[-1] == "dynamic"
    again = make_local_planner("dwa_dynamic", TURTLEBOT3_BURGER, planner.config)
    assert isinstance(again, DWAPlanner) and again.config.critics.count("dynamic") == 1
    assert DWAConfig().critics.count("dynamic") == 0
    with pytest.raises(ConfigError, match="NavigatorConfig.movers must be one of"):
        NavigatorConfig(movers="sonar")


def test_the_ros_node_follows_movers_with_the_lidar_tracker_when_asked():
    from navlearn.errors import ConfigError
    from navlearn.ros.config import NodeConfig
    from navlearn.ros.core import node_navigator

    assert node_navigator().config.movers == "off"
    assert node_navigator(NodeConfig(local_planner="dwa_dynamic", movers="lidar")).config.movers == "lidar"
    with pytest.raises(ConfigError, match=r"NodeConfig.movers must be one of \('off', 'lidar'\), got 'oracle'"):
        NodeConfig(movers="oracle")
