import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from navlearn.planning.base import cells_to_actions
from navlearn.planning.neural.augment import ACTION_MAPS, transform_array, transform_cells


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 7), st.integers(0, 2**31 - 1), st.integers(3, 12))
def test_symmetries_move_cells_arrays_and_actions_together(t, seed, size):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    # a random self-avoiding 8-connected walk inside the grid
    path = [rng.integers(0, size, 2)]
    for _ in range(20):
        step = path[-1] + rng.integers(-1, 2, 2)
        fresh = not any((step == p).all() for p in path)
        if fresh and (step >= 0).all() and (step < size).all():
            path.append(step)
    path = np.array(path)
    grid = np.zeros((size, size), int)
    grid[path[:, 0], path[:, 1]] = np.arange(1, len(path) + 1)
    moved_grid = transform_array(grid, t)
    moved = transform_cells(path, size, t)
    assert (moved_grid[moved[:, 0], moved[:, 1]] == np.arange(1, len(path) + 1)).all()
    if len(path) > 1:
        assert np.array_equal(cells_to_actions(moved), ACTION_MAPS[t][cells_to_actions(path)])


def test_the_eight_symmetries_are_distinct_permutations():
    assert len({tuple(m) for m in ACTION_MAPS}) == 8
    assert all(sorted(m) == list(range(8)) for m in ACTION_MAPS)
    assert list(ACTION_MAPS[0]) == list(range(8))


def test_inverse_symmetries_undo_each_transform():
    from navlearn.planning.neural.augment import INVERSE
    from navlearn.planning.neural.planner import TRY_ORDER

    cells = np.random.default_rng(0).integers(0, 16, (20, 2))
    grid = np.arange(16 * 16).reshape(16, 16)
    assert sorted(TRY_ORDER) == list(range(8))
    for t in range(8):
        back = transform_cells(transform_cells(cells, 16, t), 16, INVERSE[t])
        assert np.array_equal(back, cells)
        assert np.array_equal(transform_array(transform_array(grid, t), INVERSE[t]), grid)
