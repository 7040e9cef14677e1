import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navlearn.errors import ConfigError, InputError
from navlearn.maps import Costmap, GridMap
from navlearn.planning import (
    AStarConfig,
    AStarPlanner,
    PlanStatus,
    actions_to_cells,
    cells_to_actions,
    path_length_cells,
)
from tests.reference.astar_reference import passable, path_cost, reference_cost


def _costmap(costs: np.ndarray) -> Costmap:
    return Costmap(costs.astype(np.uint8), 0.05)


@st.composite
def problems(draw):
    rows = draw(st.integers(1, 9))
    cols = draw(st.integers(1, 9))
    values = st.sampled_from([0, 0, 0, 10, 80, 200, 252, 253, 254, 255])
    costs = np.array(draw(st.lists(values, min_size=rows * cols, max_size=rows * cols)), np.uint8).reshape(rows, cols)
    start = (draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1)))
    goal = (draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1)))
    config = AStarConfig(
        cost_weight=draw(st.sampled_from([0.0, 1.0, 3.0])),
        turn_weight=draw(st.sampled_from([0.0, 0.3, 1.0, 2.5])),
        allow_corner_cutting=draw(st.booleans()),
        allow_unknown=draw(st.booleans()),
        heuristic=draw(st.sampled_from(["octile", "euclidean"])),
    )
    return costs, start, goal, config


@settings(max_examples=400, deadline=None)
@given(problems())
def test_astar_matches_reference_and_returns_valid_paths(problem):
    costs, start, goal, cfg = problem
    result = AStarPlanner(cfg).plan_cells(_costmap(costs), start, goal)
    expected = reference_cost(
        costs,
        start,
        goal,
        cfg.cost_weight,
        cfg.turn_weight,
        cfg.allow_corner_cutting,
        cfg.allow_unknown,
        cfg.unknown_cost,
    )
    if not passable(costs, *start, cfg.allow_unknown):
        assert result.status is PlanStatus.START_OCCUPIED
        return
    if not passable(costs, *goal, cfg.allow_unknown):
        assert result.status is PlanStatus.GOAL_OCCUPIED
        return
    if expected is None:
        assert result.status is PlanStatus.NO_PATH
        return
    assert result.status is PlanStatus.OK
    assert result.cost == pytest.approx(expected, abs=1e-9)
    cells = result.cells
    assert tuple(cells[0]) == start and tuple(cells[-1]) == goal
    steps = np.abs(np.diff(cells, axis=0))
    assert (steps.max(axis=1, initial=1) == 1).all(), "consecutive cells must be 8-neighbours"
    for r, c in cells:
        assert passable(costs, r, c, cfg.allow_unknown)
    for (r0, c0), (r1, c1) in zip(cells[:-1], cells[1:], strict=True):
        if r0 != r1 and c0 != c1:
            sides = [passable(costs, r1, c0, cfg.allow_unknown), passable(costs, r0, c1, cfg.allow_unknown)]
            assert all(sides) if not cfg.allow_corner_cutting else any(sides)
    assert path_cost(costs, cells, cfg.cost_weight, cfg.turn_weight, cfg.unknown_cost) == pytest.approx(
        result.cost, abs=1e-9
    )
    assert cfg.path_cost(costs, cells) == pytest.approx(result.cost, abs=1e-9)
    assert result.length_m == pytest.approx(path_length_cells(cells) * 0.05)


def test_path_cost_is_infinite_for_a_path_the_search_could_not_return():
    costs = np.zeros((3, 3), np.uint8)
    costs[0, 1] = 254
    cfg = AStarConfig(cost_weight=3.0, turn_weight=0.5)
    assert cfg.path_cost(costs, [(1, 0), (1, 1), (2, 2)]) == pytest.approx(1 + np.sqrt(2) + 0.5)
    assert cfg.path_cost(costs, [(0, 0), (0, 1)]) == np.inf  # into a wall
    assert cfg.path_cost(costs, [(0, 0), (0, 2)]) == np.inf  # a jump
    assert cfg.path_cost(costs, [(0, 0), (1, 1), (0, 2)]) == np.inf  # past the wall's corner, twice
    assert AStarConfig(allow_corner_cutting=True).path_cost(costs, [(0, 0), (1, 1)]) < np.inf
    assert cfg.path_cost(costs, [(2, 2)]) == 0.0


def test_turn_penalty_prefers_fewer_turns():
    # Open 9x9: the diagonal-free route with a single turn beats a zigzag of equal length.
    costs = np.zeros((9, 9), np.uint8)
    result = AStarPlanner(AStarConfig(cost_weight=0, turn_weight=1.0)).plan_cells(_costmap(costs), (0, 0), (4, 8))
    actions = cells_to_actions(result.cells)
    assert int((np.diff(actions) != 0).sum()) == 1
    assert result.cost == pytest.approx(4 * np.sqrt(2) + 4 + 1.0)


def test_high_cost_cells_are_avoided_when_cheaper():
    costs = np.zeros((5, 11), np.uint8)
    costs[2, 1:10] = 250  # a costly band on the straight line
    plain = AStarPlanner(AStarConfig(cost_weight=0, turn_weight=0)).plan_cells(_costmap(costs), (2, 0), (2, 10))
    aware = AStarPlanner(AStarConfig(cost_weight=3, turn_weight=0)).plan_cells(_costmap(costs), (2, 0), (2, 10))
    assert any(costs[r, c] == 250 for r, c in plain.cells)
    assert not any(costs[r, c] == 250 for r, c in aware.cells)


def test_statuses_and_messages():
    grid = np.zeros((6, 6), np.int8)
    grid[:, 3] = 100  # a wall splitting the map
    gm = GridMap(grid, 0.1)
    planner = AStarPlanner()
    assert planner.plan_cells(gm, (0, 0), (0, 5)).status is PlanStatus.NO_PATH
    r = planner.plan_cells(gm, (0, 3), (0, 0))
    assert r.status is PlanStatus.START_OCCUPIED and "start cell [0, 3]" in r.message
    assert planner.plan_cells(gm, (0, 0), (5, 3)).status is PlanStatus.GOAL_OCCUPIED
    assert planner.plan_cells(gm, (0, 0), (6, 0)).status is PlanStatus.OUT_OF_BOUNDS
    assert planner.plan_cells(gm, (-1, 0), (0, 0)).status is PlanStatus.OUT_OF_BOUNDS
    assert planner.plan(gm, (-0.01, 0.05), (0.05, 0.05)).status is PlanStatus.OUT_OF_BOUNDS
    ok = planner.plan(gm, (0.05, 0.05), (0.25, 0.55))
    assert ok.ok and np.allclose(ok.path[0], [0.05, 0.05]) and np.allclose(ok.path[-1], [0.25, 0.55])
    same = planner.plan_cells(gm, (1, 1), (1, 1))
    assert same.ok and same.cost == 0 and len(same.cells) == 1
    limited = AStarPlanner(AStarConfig(max_expansions=3)).plan_cells(
        GridMap(np.zeros((20, 20), np.int8), 0.1), (0, 0), (19, 19)
    )
    assert limited.status is PlanStatus.TIMEOUT


def test_unknown_cells_blocked_unless_allowed():
    grid = np.zeros((3, 7), np.int8)
    grid[:, 3] = -1
    gm = GridMap(grid, 0.05)
    assert AStarPlanner().plan_cells(gm, (1, 0), (1, 6)).status is PlanStatus.NO_PATH
    assert AStarPlanner(AStarConfig(allow_unknown=True)).plan_cells(gm, (1, 0), (1, 6)).ok


def test_buffers_reused_across_maps_give_fresh_results():
    rng = np.random.default_rng(3)
    planner = AStarPlanner(AStarConfig(turn_weight=0.7))
    maps = []
    for shape in [(30, 40), (60, 20), (30, 40)]:
        costs = rng.choice([0, 0, 0, 100, 254], size=shape).astype(np.uint8)
        costs[0, 0] = costs[-1, -1] = 0
        maps.append(_costmap(costs))
    for _ in range(2):
        for cm in maps:
            got = planner.plan_cells(cm, (0, 0), (cm.shape[0] - 1, cm.shape[1] - 1))
            fresh = AStarPlanner(planner.config).plan_cells(cm, (0, 0), (cm.shape[0] - 1, cm.shape[1] - 1))
            assert got.status == fresh.status and got.cost == fresh.cost
            assert np.array_equal(got.cells, fresh.cells)


@pytest.mark.parametrize("turn_weight", [0.0, 0.5])
def test_full_heap_is_grown_and_the_query_rerun(turn_weight):
    planner = AStarPlanner(AStarConfig(turn_weight=turn_weight))
    tiny = 16
    planner._heap = (np.full(tiny, np.inf), np.empty(tiny, np.int32))  # slots past the heap hold +inf
    cm = _costmap(np.zeros((40, 40), np.uint8))
    result = planner.plan_cells(cm, (0, 0), (39, 25))
    assert result.ok and planner._heap[0].size > tiny
    assert result.cost == pytest.approx(AStarPlanner(planner.config).plan_cells(cm, (0, 0), (39, 25)).cost)


def test_octile_and_euclidean_heuristics_agree_with_fewer_octile_expansions():
    rng = np.random.default_rng(0)
    costs = np.where(rng.random((60, 60)) < 0.25, 254, 0).astype(np.uint8)
    costs[0, 0] = costs[59, 59] = 0
    cm = _costmap(costs)
    a = AStarPlanner(AStarConfig(heuristic="octile")).plan_cells(cm, (0, 0), (59, 59))
    b = AStarPlanner(AStarConfig(heuristic="euclidean")).plan_cells(cm, (0, 0), (59, 59))
    assert a.status == b.status
    if a.ok:
        assert a.cost == pytest.approx(b.cost, abs=1e-9)
        assert a.expansions <= b.expansions


def test_actions_round_trip_and_bad_steps():
    cells = np.array([(0, 0), (1, 0), (2, 1), (2, 2), (1, 3), (0, 3), (-1, 2), (-1, 1), (0, 0)])
    actions = cells_to_actions(cells)
    assert actions.tolist() == [0, 1, 2, 3, 4, 5, 6, 7]
    assert np.array_equal(actions_to_cells(cells[0], actions), cells)
    with pytest.raises(InputError, match="not 8-neighbours"):
        cells_to_actions([(0, 0), (2, 0)])


def test_config_validation_names_the_field():
    with pytest.raises(ConfigError, match="cost_weight"):
        AStarConfig(cost_weight=-1)
    with pytest.raises(ConfigError, match="heuristic"):
        AStarConfig(heuristic="manhattan")
    with pytest.raises(InputError, match="start_cell"):
        AStarPlanner().plan_cells(GridMap(np.zeros((3, 3), np.int8), 1.0), (0.5, 1), (1, 1))
