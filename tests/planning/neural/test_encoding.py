import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navlearn.errors import ConfigError
from navlearn.maps import Costmap, GridMap, generate_map
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.planning.neural.encoding import (
    EncodingConfig,
    Window,
    coarse_costs,
    encode,
    make_window,
    map_window,
    static_channels,
    to_fine_path,
)


def _costmap(occupied: np.ndarray, res: float = 0.05) -> Costmap:
    return Costmap.from_grid(GridMap.from_occupancy(occupied, res), robot_radius=0.0, inflation_radius=0.1)


def test_k1_is_exact_and_window_covers_start_goal_with_margin():
    rng = np.random.default_rng(0)
    cm = _costmap(rng.random((40, 50)) < 0.1)
    cfg = EncodingConfig(size=64, margin_m=0.2)
    w = make_window(cm.shape, (5, 7), (30, 40), cm.resolution, cfg)
    assert w.k == 1
    static = static_channels(coarse_costs(cm, w))
    assert static.shape == (3, 64, 64)
    (i0, j0), (i1, j1) = w.to_coarse([(5, 7), (30, 40)])
    assert i0 >= 4 and j0 >= 4 and i1 < 60 and j1 < 60  # a 0.2 m = 4-cell margin
    rows, cols = slice(-w.r0, -w.r0 + 40), slice(-w.c0, -w.c0 + 50)
    assert np.array_equal(static[0][rows, cols], cm.data >= 253)
    assert np.allclose(static[1][rows, cols], np.where(cm.data >= 253, 1.0, cm.data / 252))
    assert static[0][: -w.r0].all() and static[2][: -w.r0].all()  # off the map: blocked and unknown
    x = encode(static, (i0, j0), (i1, j1))
    assert x.shape == (5, 64, 64) and x[3].sum() == 1 and x[3][i0, j0] == 1 and x[4][i1, j1] == 1


@pytest.mark.parametrize(("shape", "size", "k"), [((300, 100), 64, 5), ((64, 64), 64, 1), ((65, 10), 64, 2)])
def test_the_map_window_covers_the_whole_grid_centred(shape: tuple[int, int], size: int, k: int):
    w = map_window(shape, size)
    assert (w.k, w.size) == (k, size)
    corners = w.to_coarse([(0, 0), (shape[0] - 1, shape[1] - 1)])
    assert (corners >= 0).all() and (corners < size).all()
    margins = np.array([-w.r0, -w.c0]), size * k - np.array(shape) + np.array([w.r0, w.c0])
    assert (np.abs(margins[0] - margins[1]) <= 1).all()  # off-map margins split evenly


def test_thin_walls_survive_downsampling():
    occ = np.zeros((300, 300), bool)
    occ[:, 150] = True  # a one-cell wall
    occ[140:160, 150] = False  # a 20-cell door
    cm = _costmap(occ)
    w = make_window(cm.shape, (10, 10), (290, 290), cm.resolution, EncodingConfig(size=64, margin_m=0.0))
    assert w.k == 5
    blocked = static_channels(coarse_costs(cm, w))[0]
    col = w.to_coarse([(0, 150)])[0, 1]
    door = w.to_coarse([(140, 150), (159, 150)])[:, 0]
    wall_rows = [i for i in range(64) if 0 <= w.r0 + i * 5 < 300 and not door[0] <= i <= door[1]]
    assert blocked[wall_rows, col].all()
    assert not blocked[door[0] + 1 : door[1], col].all()  # the door (20 >= 2k - 1 = 9 cells) stays open


def _block_max_numpy(costs: np.ndarray, w: Window) -> np.ndarray:
    """The resampling rule in numpy: the window padded with unknown (255), then k x k block maxima."""
    side = w.size * w.k
    padded = np.full((side, side), 255, np.uint8)
    rows, cols = costs.shape
    r_lo, r_hi, c_lo, c_hi = max(w.r0, 0), min(w.r0 + side, rows), max(w.c0, 0), min(w.c0 + side, cols)
    if r_lo < r_hi and c_lo < c_hi:
        padded[r_lo - w.r0 : r_hi - w.r0, c_lo - w.c0 : c_hi - w.c0] = costs[r_lo:r_hi, c_lo:c_hi]
    return padded.reshape(w.size, w.k, w.size, w.k).max(axis=(1, 3))


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 8), st.sampled_from([8, 24, 64]), st.booleans())
def test_coarse_costs_are_the_block_maxima_with_unknown_off_the_map(seed, k, size, traversable):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    rows, cols = (int(v) for v in rng.integers(1, 200, 2))
    data = rng.integers(0, 253 if traversable else 256, (rows, cols)).astype(np.uint8)
    cm = Costmap(data, 0.05)
    w = Window(int(rng.integers(-300, 200)), int(rng.integers(-300, 200)), k, size)
    got = coarse_costs(cm, w)
    assert got.dtype == np.uint8 and np.array_equal(got, _block_max_numpy(data, w))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(["open", "obstacle_rich"]), st.sampled_from([24, 48]))
def test_coarse_expert_paths_map_back_to_collision_free_fine_paths(seed, family, size):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    grid = generate_map(family, seed % 50)
    cm = Costmap.from_grid(grid, robot_radius=0.105)
    free = np.argwhere(cm.data < 253)
    start, goal = free[rng.integers(len(free), size=2)]
    w = make_window(cm.shape, start, goal, cm.resolution, EncodingConfig(size=size, margin_m=0.5))
    coarse = Costmap(coarse_costs(cm, w), cm.resolution * w.k)
    s, g = w.to_coarse([start, goal])
    result = AStarPlanner(AStarConfig(allow_corner_cutting=False)).plan_cells(coarse, s, g)
    if not result.ok:
        return  # blocked at this resolution (start or goal block not fully free, or a closed gap)
    fine = to_fine_path(w, result.cells, start, goal)
    assert tuple(fine[0]) == tuple(start) and tuple(fine[-1]) == tuple(goal)
    assert (np.abs(np.diff(fine, axis=0)).max(axis=1) == 1).all()
    assert (cm.data[fine[:, 0], fine[:, 1]] < 253).all()
    for (r0, c0), (r1, c1) in zip(fine[:-1], fine[1:], strict=True):
        if r0 != r1 and c0 != c1:
            assert cm.data[r1, c0] < 253 and cm.data[r0, c1] < 253


def test_config_validation():
    with pytest.raises(ConfigError, match="size"):
        EncodingConfig(size=2)
