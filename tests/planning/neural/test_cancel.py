"""Cancelling a neural planner's query (`NeuralPlanner.cancel`, which the navigation loop calls
when it drops a running re-plan): the query answers CANCELED, never the A* fallback's path, and
the next query plans as usual. The cancel is made from inside the query, just before an encoder
pass, so the test depends on no thread's timing."""

import numpy as np
import pytest

from navlearn.maps import Costmap, GridMap
from navlearn.planning import PlanStatus
from navlearn.planning.neural.deploy import OnnxFastNet
from navlearn.planning.neural.planner import NeuralPlanner, shipped_model_path


@pytest.mark.parametrize("backend", ["onnx", "torch"])
def test_a_cancelled_query_answers_canceled_and_the_next_plans(backend: str) -> None:
    pytest.importorskip("onnxruntime")
    model = shipped_model_path().with_suffix(".onnx" if backend == "onnx" else ".pt")
    planner = NeuralPlanner.from_checkpoint(str(model), fallback=True, tries=2)
    assert isinstance(planner.model, OnnxFastNet) == (backend == "onnx")
    occupied = np.zeros((80, 80), bool)
    occupied[40, 10:] = True  # a wall with a gap at its left end
    costmap = Costmap.from_grid(GridMap.from_occupancy(occupied, 0.05), robot_radius=0.105)
    start, goal = (3.0, 0.5), (3.0, 3.5)
    passes = []
    original = planner.model.rollout_arrays

    def cancelling(*args):  # type: ignore[no-untyped-def]
        passes.append(args[0].shape[-1])
        planner.cancel()  # as another thread would, while this query runs
        return original(*args)

    planner.model.rollout_arrays = cancelling  # type: ignore[method-assign]
    result = planner.plan(costmap, start, goal)
    assert result.status is PlanStatus.CANCELED and not result.fallback and result.message == "query cancelled"
    assert len(passes) == 1  # stopped within or right after its first pass
    planner.model.rollout_arrays = original  # type: ignore[method-assign]
    again = planner.plan(costmap, start, goal)
    assert again.status is PlanStatus.OK and not again.fallback


def test_an_onnx_pass_stops_once_terminated_until_armed_again() -> None:
    pytest.importorskip("onnxruntime")
    from navlearn.planning.base import QueryCancelled

    model = OnnxFastNet(shipped_model_path().with_suffix(".onnx"))
    static, goal = np.zeros((3, 64, 64), np.float32), np.zeros((64, 64), np.float32)
    model.terminate()
    with pytest.raises(QueryCancelled):
        model.rollout_arrays(static, goal)
    model.arm()
    assert model.rollout_arrays(static, goal)[0].shape == (model.config.width, 64, 64)


def test_a_planner_still_pickles_for_worker_processes() -> None:
    import pickle

    planner = NeuralPlanner.from_checkpoint(None)
    planner.cancel()
    copy = pickle.loads(pickle.dumps(planner))  # Ray and process pools ship planners so
    assert not copy._token.cancelled and copy._token is not planner._token


def test_a_cancel_during_the_a_star_fallback_answers_canceled() -> None:
    planner = NeuralPlanner.from_checkpoint(None, fallback=True, max_size=16)
    occupied = np.zeros((80, 80), bool)
    occupied[40, 1:] = True  # a wall with a one-cell gap: closed in every window of side 16
    costmap = GridMap.from_occupancy(occupied, 0.05)
    original = planner._astar.plan_cells

    def cancelled_while_running(*args):  # type: ignore[no-untyped-def]
        planner.cancel()  # as another thread would, while the fallback runs
        return original(*args)

    assert planner.plan_cells(costmap, (10, 10), (70, 10)).fallback  # the rollout fails here
    planner._astar.plan_cells = cancelled_while_running  # type: ignore[method-assign]
    result = planner.plan_cells(costmap, (10, 10), (70, 10))
    assert result.status is PlanStatus.CANCELED and not result.fallback


@pytest.mark.parametrize("backend", ["onnx", "torch"])
def test_a_query_whose_token_was_cancelled_before_it_began_answers_canceled(backend: str) -> None:
    from navlearn.planning.base import CancelToken

    pytest.importorskip("onnxruntime")
    model = shipped_model_path().with_suffix(".onnx" if backend == "onnx" else ".pt")
    planner = NeuralPlanner.from_checkpoint(str(model), fallback=True)
    costmap = GridMap.from_occupancy(np.zeros((80, 80), bool), 0.05)
    token = CancelToken()
    token.cancel()  # the navigation loop dropped the job after the worker took it, before it began
    result = planner.plan_cells(costmap, (10, 10), (70, 70), token)
    assert result.status is PlanStatus.CANCELED and not result.fallback
    assert planner.plan_cells(costmap, (10, 10), (70, 70)).status is PlanStatus.OK  # a new query, a new token
