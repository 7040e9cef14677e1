"""Clearing the re-planner's marks along the beams (`NavigatorConfig.clear_scans`): a person who
walked away leaves no mark; the map's own walls stay."""

import numpy as np

from navlearn.control.base import Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.maps import GridMap
from navlearn.maps.costmap import LETHAL
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.registry import make_global_planner


def _seen_after_two_scans(clear: bool) -> tuple[bool, bool, bool]:
    occ = np.zeros((20, 60), bool)
    occ[:, 40] = True  # a wall at x = 2.0-2.05 m
    grid = GridMap.from_occupancy(occ, 0.05)
    nav = Navigator(make_global_planner("astar"), DWAPlanner(), TURTLEBOT3_BURGER, NavigatorConfig(clear_scans=clear))
    nav.set_map(grid)
    pose = np.array([0.5, 0.5, 0.0])
    angles = np.array([0.0])
    layer = nav._layer
    assert layer is not None
    layer.mark(Scan(np.array([1.0]), angles), pose)  # someone at x = 1.5 m
    layer.mark(Scan(np.array([1.5]), angles), pose)  # gone: the beam reaches the wall
    seen = layer.seen
    cell = lambda x: grid.world_to_cell(np.array([[x, 0.5]]))[0][0]  # noqa: E731
    return bool(seen[tuple(cell(1.5))]), bool(seen[tuple(cell(2.0))]), bool(seen[tuple(cell(2.02))])


def test_beams_clear_the_marks_they_pass_and_walls_stay():
    person, wall_hit, wall = _seen_after_two_scans(clear=True)
    assert not person and wall_hit and wall
    assert _seen_after_two_scans(clear=False)[0]  # the default keeps every mark, as before


def test_the_re_planners_costmap_forgets_a_cleared_mark_without_a_new_one():
    """The second scan marks nothing new (its return is the map's wall), yet the costmap the
    re-planner plans on must lose the person it cleared."""
    occ = np.zeros((20, 60), bool)
    occ[:, 40] = True
    grid = GridMap.from_occupancy(occ, 0.05)
    nav = Navigator(make_global_planner("astar"), DWAPlanner(), TURTLEBOT3_BURGER, NavigatorConfig(clear_scans=True))
    nav.set_map(grid)
    pose, angles = np.array([0.5, 0.5, 0.0]), np.array([0.0])
    person = tuple(grid.world_to_cell(np.array([[1.5, 0.5]]))[0][0])
    nav._layer.mark(Scan(np.array([1.0]), angles), pose)
    assert nav.seen_costmap().data[person] == LETHAL
    nav._layer.mark(Scan(np.array([1.5]), angles), pose)
    assert nav.costmap is not None and np.array_equal(nav.seen_costmap().data, nav.costmap.data)  # the map's own
