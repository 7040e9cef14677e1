"""The A* planner's reused buffers and fast paths: the decrease-key heap on larger maps than the
property test draws, buffer invariants between queries (also after TIMEOUT), cell inputs and the
world path the trace kernel computes."""

import numpy as np
import pytest

from navlearn.errors import InputError
from navlearn.maps import Costmap
from navlearn.planning import AStarConfig, AStarPlanner, PlanStatus
from tests.reference.astar_reference import path_cost, reference_cost


def _random_costmap(rng: np.random.Generator, shape: tuple[int, int], origin=(0.0, 0.0, 0.0)) -> Costmap:
    costs = rng.choice([0, 0, 0, 30, 120, 200, 252, 254], size=shape).astype(np.uint8)
    costs[0, 0] = costs[-1, -1] = 0
    return Costmap(costs, 0.05, origin)


@pytest.mark.parametrize("turn_weight", [0.0, 0.6])
def test_costs_optimal_on_larger_random_maps(turn_weight):
    rng = np.random.default_rng(11)
    planner = AStarPlanner(AStarConfig(cost_weight=3.0, turn_weight=turn_weight))
    for _ in range(4):
        cm = _random_costmap(rng, (24, 31))
        free = np.argwhere(cm.data < 253)
        for _ in range(3):
            s, t = (tuple(int(v) for v in free[i]) for i in rng.integers(len(free), size=2))
            got = planner.plan_cells(cm, s, t)
            expected = reference_cost(cm.data, s, t, 3.0, turn_weight)
            if expected is None:
                assert got.status is PlanStatus.NO_PATH
                continue
            assert got.ok and got.cost == pytest.approx(expected, abs=1e-9)
            assert path_cost(cm.data, got.cells, 3.0, turn_weight) == pytest.approx(got.cost, abs=1e-9)


@pytest.mark.parametrize("turn_weight", [0.0, 0.6])
def test_buffers_restored_after_every_outcome(turn_weight):
    rng = np.random.default_rng(5)
    cm = _random_costmap(rng, (40, 40))
    walled = np.zeros((20, 20), np.uint8)
    walled[:, 10] = 254
    planners = {
        "ok": AStarPlanner(AStarConfig(turn_weight=turn_weight)),
        "timeout": AStarPlanner(AStarConfig(turn_weight=turn_weight, max_expansions=50)),
    }
    for name, planner in planners.items():
        first = planner.plan_cells(cm, (0, 0), (39, 39))
        assert first.status in (PlanStatus.OK, PlanStatus.NO_PATH, PlanStatus.TIMEOUT)
        if name == "timeout":
            assert first.status is PlanStatus.TIMEOUT
        blocked = planner.plan_cells(Costmap(walled, 0.05), (0, 0), (0, 19)).status
        assert blocked is (PlanStatus.NO_PATH if name == "ok" else PlanStatus.TIMEOUT)
        assert np.isinf(planner._g).all(), "g must be all inf between queries"
        assert (planner._pos == -1).all(), "heap slots must be all -1 between queries"
        assert np.isinf(planner._heap[0]).all(), "heap keys must be all +inf between queries"
        again = planner.plan_cells(cm, (0, 0), (39, 39))
        fresh = AStarPlanner(planner.config).plan_cells(cm, (0, 0), (39, 39))
        assert again.status == fresh.status and again.cost == fresh.cost and again.expansions == fresh.expansions
        assert np.array_equal(again.cells, fresh.cells)


def test_cell_inputs_of_any_integer_kind_give_the_same_plan():
    cm = _random_costmap(np.random.default_rng(2), (15, 15))
    planner = AStarPlanner()
    want = planner.plan_cells(cm, (0, 0), (14, 14))
    for start, goal in [
        ([0, 0], [14, 14]),
        (np.array([0, 0]), np.array([14, 14], np.int32)),
        ((np.int64(0), np.int64(0)), (14, 14)),
        ((0.0, 0.0), (14.0, 14.0)),
    ]:
        got = planner.plan_cells(cm, start, goal)
        assert got.status == want.status and got.cost == want.cost
        assert np.array_equal(got.cells, want.cells)
    out = planner.plan_cells(cm, (0, 0), (15, 3))
    assert out.status is PlanStatus.OUT_OF_BOUNDS and "goal cell [15, 3]" in out.message
    with pytest.raises(InputError, match="start_cell"):
        planner.plan_cells(cm, (True, 0.5), (1, 1))


@pytest.mark.parametrize("origin", [(0.0, 0.0, 0.0), (-3.7, 12.25, 0.0), (1.0, -2.0, 0.6)])
def test_world_path_is_the_cell_centres(origin):
    cm = _random_costmap(np.random.default_rng(8), (20, 26), origin)
    for turn_weight in (0.0, 0.5):
        result = AStarPlanner(AStarConfig(turn_weight=turn_weight)).plan_cells(cm, (0, 0), (19, 25))
        assert result.ok
        assert np.array_equal(result.path, cm.spec.cell_to_world(result.cells))
        assert result.path.dtype == np.float64 and result.cells.dtype == np.int64
