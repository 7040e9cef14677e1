"""The taut length of a grid path: the straight lines a robot drives, not the 8-connected steps."""

import numpy as np
import pytest

from navlearn.maps import Costmap
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.planning.lines import taut_length


def test_an_open_grid_pulls_taut_to_the_straight_line():
    costs = np.zeros((40, 40), np.uint8)
    result = AStarPlanner(AStarConfig(cost_weight=0.0, turn_weight=0.0)).plan_cells(
        Costmap(costs, 0.05, (0.0, 0.0, 0.0)), (0, 0), (10, 30)
    )
    assert result.cost == pytest.approx(10 * np.sqrt(2) + 20)  # 8-connected: 34.14 cells
    assert taut_length(costs, result.cells) == pytest.approx(np.hypot(10, 30))  # 31.62 cells


def test_a_wall_keeps_the_path_at_its_corner():
    costs = np.zeros((30, 30), np.uint8)
    costs[5:30, 15] = 254  # a wall from row 5 down: the path must pass above it, at (4, 15)
    cells = (
        AStarPlanner(AStarConfig(cost_weight=0.0, turn_weight=0.0))
        .plan_cells(Costmap(costs, 0.05, (0.0, 0.0, 0.0)), (20, 5), (20, 25))
        .cells
    )
    length = taut_length(costs, cells)
    lower = 2 * np.hypot(16, 10)  # two straight lines through the corner cell: the any-angle shortest
    assert lower - 1e-9 <= length <= 1.03 * lower  # greedy pulling: 2.6 % above it here
    assert length < AStarConfig(cost_weight=0.0, turn_weight=0.0).path_cost(costs, cells) - 1.0
    straight = np.array([[0, 0], [0, 1], [0, 2]])
    assert taut_length(costs, straight) == pytest.approx(2.0) and taut_length(costs, straight[:1]) == 0.0
