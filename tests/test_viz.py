"""Figures draw a map where its cells lie in the world, its yaw included, so world paths land on it."""

from pathlib import Path

import numpy as np
import pytest

from navlearn.maps import Costmap, GridMap
from navlearn.viz import draw_costmap, new_figure, save_plan_figure, world_bounds


@pytest.mark.parametrize("yaw", [0.0, 0.6, -2.0])
def test_a_cell_is_drawn_where_the_map_puts_it_in_the_world(tmp_path: Path, yaw: float):
    data = np.zeros((20, 30), np.int8)
    costmap = Costmap.from_grid(GridMap(data, 0.05, (1.0, -2.0, yaw)), robot_radius=0.1)
    fig, ax, _ = new_figure(tmp_path / "f.png", (4, 4))
    draw_costmap(ax, costmap)
    image = ax.get_images()[0]
    r, c = 17, 4
    in_image = (1.0 + (c + 0.5) * 0.05, -2.0 + (r + 0.5) * 0.05)  # the cell's centre in the image's extent
    drawn = ax.transData.inverted().transform(image.get_transform().transform(in_image))
    assert np.allclose(drawn, costmap.cell_to_world([(r, c)])[0])
    x0, x1, y0, y1 = (*ax.get_xlim(), *ax.get_ylim())
    corners = costmap.cell_to_world([(0, 0), (0, 29), (19, 0), (19, 29)])
    assert (corners[:, 0] > x0).all() and (corners[:, 0] < x1).all() and (corners[:, 1] > y0).all()
    assert (corners[:, 1] < y1).all()
    assert save_plan_figure(tmp_path / "plan.png", costmap, start_xy=corners[0], goal_xy=corners[3]).is_file()


def test_the_world_box_of_a_turned_map_holds_its_corners():
    grid = GridMap(np.zeros((50, 100), np.int8), 0.1, (2.0, 1.0, np.pi / 2))  # 10 x 5 m, turned 90 degrees
    lo, hi = world_bounds(grid)
    assert np.allclose(lo, [-3.0, 1.0]) and np.allclose(hi, [2.0, 11.0])  # the animation's box was [0, 0]-[-1.7, 5]
