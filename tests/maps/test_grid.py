import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navlearn.errors import InputError
from navlearn.maps import GridMap, GridSpec


@given(
    st.integers(1, 50),
    st.integers(1, 50),
    st.floats(0.01, 2.0),
    st.floats(-100, 100),
    st.floats(-100, 100),
    st.sampled_from([0.0, 0.3, -1.2]),
)
@settings(deadline=None)  # no time bound: a loaded CI machine can pause any example
def test_cell_centres_round_trip(rows, cols, res, ox, oy, yaw):
    spec = GridSpec(rows, cols, res, (ox, oy, yaw))
    cells = np.array([(0, 0), (rows - 1, cols - 1), (rows // 2, cols // 3)])
    back, inside = spec.world_to_cell(spec.cell_to_world(cells))
    assert inside.all()
    assert np.array_equal(back, cells)


def test_conventions_row_is_y_and_bounds_are_explicit():
    spec = GridSpec(4, 10, 0.5, (-1.0, 2.0, 0.0))
    cells, inside = spec.world_to_cell([(-1.0, 2.0), (3.9, 3.9), (-1.01, 2.0), (0.0, 4.0)])
    assert cells.tolist()[:2] == [[0, 0], [3, 9]]
    assert inside.tolist() == [True, True, False, False]
    assert cells[2].tolist() == [0, -1]  # floored, not truncated toward zero, and flagged outside
    assert np.allclose(spec.cell_to_world([(0, 0)]), [[-0.75, 2.25]])  # cell centre
    assert spec.size_m == (5.0, 2.0)


def test_yaw_rotates_about_the_origin_corner():
    spec = GridSpec(10, 10, 1.0, (0.0, 0.0, np.pi / 2))
    # the grid's +x (columns) axis points along world +y
    assert np.allclose(spec.cell_to_world([(0, 3)]), [[-0.5, 3.5]])


def test_bad_input_is_named():
    with pytest.raises(InputError, match="resolution"):
        GridSpec(3, 3, 0.0)
    with pytest.raises(InputError, match=r"grid resolution must be a number in \[0.0001, 100.0\] \[m\], got 1e-300"):
        GridSpec(3, 3, 1e-300)  # a window's cell count overflowed
    with pytest.raises(InputError, match=r"grid resolution must be a number in \[0.0001, 100.0\] \[m\], got 1e\+300"):
        GridSpec(3, 3, 1e300)  # planned, and printed a 300-digit length
    with pytest.raises(InputError, match=r"grid origin's x and y must be within \+-1e\+08 m"):
        GridSpec(3, 3, 0.05, (0.0, -3e8, 0.0))
    GridSpec(3, 3, 0.05, (5e5, 9.9e6, 0.0))  # UTM coordinates
    with pytest.raises(InputError, match="shape"):
        GridMap(np.zeros(5, np.int8), 0.05)
    with pytest.raises(InputError, match="point"):
        GridSpec(3, 3, 1.0).world_to_cell([1.0, np.nan])
    with pytest.raises(InputError, match="-1..100"):
        GridMap(np.full((2, 2), 300), 0.05)


def test_gridmap_masks_and_read_only_data():
    gm = GridMap(np.array([[0, 100], [-1, 0]], np.int8), 0.05)
    assert gm.free.tolist() == [[True, False], [False, True]]
    assert gm.occupied.tolist() == [[False, True], [False, False]]
    assert gm.unknown.tolist() == [[False, False], [True, False]]
    with pytest.raises(ValueError):
        gm.data[0, 0] = 100
