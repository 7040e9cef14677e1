import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from navlearn.maps import Costmap
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.planning.base import DIRECTIONS
from navlearn.planning.neural.augment import ACTION_MAPS, remap_move_masks, transform_array, transform_cells
from navlearn.planning.neural.cost_to_go import optimal_moves, optimal_moves_turning


def _grid(seed: int, size: int = 20) -> np.ndarray:
    rng = np.random.default_rng(seed)
    coarse = rng.integers(0, 253, (size, size)).astype(np.uint8)
    coarse[rng.random((size, size)) < 0.25] = 254
    return coarse


def _query(seed: int) -> tuple[np.ndarray, np.ndarray, np.random.Generator, np.ndarray]:
    """A random grid, its free cells, a generator for the starts and a free goal."""
    coarse = _grid(seed)
    free = np.argwhere(coarse < 253)
    rng = np.random.default_rng(seed)
    return coarse, free, rng, free[rng.integers(len(free))]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_following_optimal_moves_costs_what_a_star_finds(seed: int):
    coarse, free, rng, goal = _query(seed)
    moves = optimal_moves(coarse, goal, cost_weight=3.0)
    astar = AStarPlanner(AStarConfig(cost_weight=3.0, turn_weight=0.0))
    cm = Costmap(coarse, 0.05)
    for cell in free[rng.integers(len(free), size=5)]:
        result = astar.plan_cells(cm, cell, goal)
        if tuple(cell) == tuple(goal):
            continue
        assert (moves[cell[0], cell[1]] > 0) == result.ok
        if not result.ok:
            continue
        c, cost = cell.copy(), 0.0
        while tuple(c) != tuple(goal):
            k = int(np.flatnonzero((moves[c[0], c[1]] >> np.arange(8)) & 1)[0])
            c = c + DIRECTIONS[k]
            cost += np.hypot(*DIRECTIONS[k]) * (1 + 3.0 * min(int(coarse[c[0], c[1]]), 252) / 252)
        assert abs(cost - result.cost) <= 1e-6 * result.cost


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_the_turning_masks_hold_every_a_star_move_and_cost_what_it_finds(seed: int):
    coarse, free, rng, goal = _query(seed)
    config = AStarConfig(cost_weight=3.0, turn_weight=0.5)
    masks, astar, cm = optimal_moves_turning(coarse, goal, 3.0, 0.5), AStarPlanner(config), Costmap(coarse, 0.05)
    for cell in free[rng.integers(len(free), size=5)]:
        if tuple(cell) == tuple(goal):
            continue
        result = astar.plan_cells(cm, cell, goal)
        assert (masks[8, cell[0], cell[1]] > 0) == result.ok
        if not result.ok:
            continue
        steps = np.diff(result.cells, axis=0)
        acts = [int(np.flatnonzero((d == DIRECTIONS).all(axis=1))[0]) for d in steps]
        for c, e, k in zip(result.cells[:-1], [8, *acts[:-1]], acts, strict=True):
            assert (masks[e, c[0], c[1]] >> k) & 1  # the expert's every move is marked optimal
        path, e = [cell.copy()], 8
        while tuple(path[-1]) != tuple(goal):  # any marked move, here the first, keeps the optimum
            c = path[-1]
            e = int(np.flatnonzero((masks[e, c[0], c[1]] >> np.arange(8)) & 1)[0])
            path.append(c + DIRECTIONS[e])
        assert abs(config.path_cost(coarse, path) - config.path_cost(coarse, result.cells)) <= 1e-6 * result.cost


def test_move_masks_follow_the_symmetries():
    coarse, goal = _grid(1), np.array([4, 15])
    moves = optimal_moves(coarse, goal)
    assert moves[goal[0], goal[1]] == 0 and (moves[coarse >= 253] == 0).all()
    for t in range(8):
        g = transform_cells(goal[None], 20, t)[0]
        expected = optimal_moves(transform_array(coarse, t), g)
        assert np.array_equal(remap_move_masks(transform_array(moves, t), t), expected)
    assert ACTION_MAPS.shape == (8, 8)
