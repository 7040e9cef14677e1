import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navlearn.errors import ConfigError
from navlearn.maps import Costmap, GridMap
from navlearn.maps.costmap import GrowingCostmap, static_costs
from tests.reference.inflation_reference import reference_inflation


@settings(max_examples=40, deadline=None)
@given(
    st.integers(2, 14),
    st.integers(2, 14),
    st.integers(0, 2**31 - 1),
    st.sampled_from([0.05, 0.1]),
    st.sampled_from([0.0, 0.105, 0.25]),
    st.sampled_from([0.2, 0.55]),
    st.sampled_from([1.0, 3.0, 10.0]),
)
def test_inflation_matches_brute_force(rows, cols, seed, res, radius, inflation, scaling):
    rng = np.random.default_rng(seed)
    data = rng.choice([0, 0, 0, 0, 100, -1], size=(rows, cols)).astype(np.int8)
    cm = Costmap.from_grid(
        GridMap(data, res), robot_radius=radius, inflation_radius=inflation, cost_scaling_factor=scaling
    )
    static = static_costs(data, track_unknown=True, trinary=True, lethal_threshold=100)
    expected = reference_inflation(static, res, radius, inflation, scaling)
    assert np.array_equal(cm.data, expected)


def test_nav2_values_on_a_single_obstacle():
    data = np.zeros((41, 41), np.int8)
    data[20, 20] = 100
    cm = Costmap.from_grid(GridMap(data, 0.05), robot_radius=0.105, inflation_radius=0.55, cost_scaling_factor=3.0)
    row = cm.data[20, 20:]
    assert row[0] == 254 and row[1] == 253 and row[2] == 253  # 0.05 and 0.10 m <= 0.105 m
    assert row[3] == int(np.floor(252 * np.exp(-3.0 * (0.15 - 0.105))))
    assert (np.diff(row[3:12].astype(int)) <= 0).all()
    assert row[11] > 0 and row[12] == 0  # 0.55 m is the last inflated distance


def test_unknown_kept_unless_inscribed_and_untracked_unknown_is_free():
    data = np.full((5, 9), -1, np.int8)
    data[2, 0] = 100
    cm = Costmap.from_grid(GridMap(data, 0.05), robot_radius=0.105)
    assert cm.data[2, 1] == 253 and cm.data[2, 4] == 255
    free = Costmap.from_grid(GridMap(data, 0.05), robot_radius=0.105, track_unknown=False)
    assert free.data[2, 4] > 0 and free.data[2, 4] < 253


def test_scale_mode_static_costs():
    data = np.array([[0, 50, 99, 100, -1]], np.int8)
    costs = static_costs(data, track_unknown=True, trinary=False, lethal_threshold=100)
    assert costs.tolist() == [[0, 127, 251, 254, 255]]


def test_bad_radius_is_named():
    with pytest.raises(ConfigError, match="robot_radius"):
        Costmap.from_grid(GridMap(np.zeros((3, 3), np.int8), 0.05), robot_radius=-0.1)


def test_a_growing_costmap_is_the_costmap_of_the_grown_map():
    rng = np.random.default_rng(0)
    data = np.where(rng.random((60, 80)) < 0.02, 100, 0).astype(np.int8)
    data[rng.random(data.shape) < 0.02] = -1
    grid = GridMap(data, 0.05, (-1.0, 2.0, 0.0))
    for radius, inflation, scaling in ((0.105, 0.55, 3.0), (0.25, 0.3, 10.0), (0.25, 0.1, 3.0), (0.25, 0.0, 3.0)):
        growing, grown = GrowingCostmap(grid, radius, inflation, scaling), data.copy()
        for k in range(12):
            n = int(rng.integers(1, 30))
            rows, cols = rng.integers(0, 60, n), rng.integers(0, 80, n)
            if k % 3 == 0:  # a wall along a row, clipped at the edge
                rows[:], cols = rows[0], np.minimum(cols[0] + np.arange(n), 79)
            growing.add(rows, cols)
            grown[rows, cols] = 100
            expected = Costmap.from_grid(GridMap(grown.copy(), 0.05, (-1.0, 2.0, 0.0)), radius, inflation, scaling)
            assert np.array_equal(growing.costmap().data, expected.data)
    growing.add(np.zeros(0, np.int64), np.zeros(0, np.int64))  # nothing added: no change
    assert np.array_equal(growing.costmap().data, expected.data)


def test_a_growing_costmap_with_an_inflation_wider_than_the_map_stays_map_sized_and_exact():
    data = np.zeros((20, 30), np.int8)
    data[5, 5] = 100
    growing = GrowingCostmap(GridMap(data, 0.05), 0.105, 1000.0, 3.0)  # its stamp was 40003^2 cells
    assert growing.stamp.shape == (61, 61)
    growing.add(np.array([15, 0]), np.array([25, 29]))
    grown = data.copy()
    grown[[15, 0], [25, 29]] = 100
    assert np.array_equal(growing.costmap().data, Costmap.from_grid(GridMap(grown, 0.05), 0.105, 1000.0, 3.0).data)
