"""The shared geometric helpers: lengths along polylines, a route's point and normal, frames."""

import numpy as np
import pytest

from navlearn.geometry import arc_lengths, polyline_length, route_point, to_robot_frame

L_SHAPE = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])


def test_lengths_along_a_polyline() -> None:
    assert arc_lengths(L_SHAPE).tolist() == [0.0, 3.0, 7.0]
    assert polyline_length(L_SHAPE) == 7.0
    assert polyline_length(L_SHAPE[:1]) == 0.0 and arc_lengths(L_SHAPE[:1]).tolist() == [0.0]


def test_route_point_gives_the_point_and_its_left_normal() -> None:
    route = np.column_stack([np.linspace(0.0, 10.0, 11), np.zeros(11)])  # along +x
    point, normal = route_point(route, 0.5)
    assert point.tolist() == [5.0, 0.0] and normal == pytest.approx([0.0, 1.0])
    end, _ = route_point(route, 1.0)
    assert end.tolist() == [10.0, 0.0]


def test_to_robot_frame_puts_x_forward_and_y_left() -> None:
    pose = np.array([1.0, 2.0, np.pi / 2])  # facing +y
    ahead_and_left = to_robot_frame(np.array([[1.0, 3.0], [0.0, 2.0]]), pose)
    assert np.allclose(ahead_and_left, [[1.0, 0.0], [0.0, 1.0]], atol=1e-12)
