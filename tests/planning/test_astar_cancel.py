"""Cancelling an A* query from another thread (`AStarPlanner.cancel`, which the navigation loop
calls when it drops a running re-plan): the query answers CANCELED within 1024 expansions, and a
query begun after the cancel plans as usual."""

import threading
import time

import numpy as np
import pytest

from navlearn.maps import GridMap
from navlearn.planning import AStarConfig, AStarPlanner, PlanStatus
from navlearn.planning.base import Cancellable


def _serpentine(side: int) -> GridMap:
    """A side x side grid of walls every 8 columns, each open at alternate ends: the one path
    from the left to the right edge visits nearly every cell."""
    occupied = np.zeros((side, side), bool)
    for i, col in enumerate(range(4, side - 4, 8)):
        occupied[:, col] = True
        occupied[-1 if i % 2 else 0, col] = False
    return GridMap.from_occupancy(occupied, 0.05)


@pytest.mark.parametrize("turn_weight", [0.0, 0.5])
def test_a_running_query_is_cancelled_and_the_next_plans(turn_weight: float) -> None:
    planner = AStarPlanner(AStarConfig(turn_weight=turn_weight))
    assert isinstance(planner, Cancellable)
    grid = _serpentine(1200)  # ~1.4 M cells: the whole query takes 0.1-0.2 s
    assert planner.plan_cells(grid, (600, 0), (600, 2)).status is PlanStatus.OK  # prepares the grid
    answers = []
    query = threading.Thread(target=lambda: answers.append(planner.plan_cells(grid, (600, 0), (600, 1199))))
    query.start()
    while query.is_alive():  # a cancel before the query begins is cleared by it: cancel until it ends
        planner.cancel()
        time.sleep(0.001)
    (result,) = answers
    assert result.status is PlanStatus.CANCELED and result.message == "query cancelled"
    assert result.expansions % 1024 == 0 and result.expansions < 0.5 * grid.occupied.size  # read each 1024
    small = _serpentine(40)
    assert planner.plan_cells(small, (20, 0), (20, 39)).status is PlanStatus.OK
    planner.cancel()  # with no query running: the next one is not affected
    again = planner.plan_cells(small, (20, 0), (20, 39))
    assert again.status is PlanStatus.OK and again.expansions > 1024


def test_a_query_whose_token_was_cancelled_before_it_began_stops_at_its_first_check() -> None:
    from navlearn.planning.base import CancelToken

    planner = AStarPlanner()
    grid = _serpentine(200)
    token = CancelToken()
    token.cancel()  # before the query: `cancel()` would not reach it, its token does
    result = planner.plan_cells(grid, (100, 0), (100, 199), token)
    assert result.status is PlanStatus.CANCELED and result.expansions == 0  # the first check is before any
    planner.cancel()  # reaches the last query's token only
    assert planner.plan_cells(grid, (100, 0), (100, 199)).status is PlanStatus.OK


def test_a_token_calls_every_callback_though_one_raises() -> None:
    from navlearn.planning.base import CancelToken

    token, called = CancelToken(), []

    def broken() -> None:
        raise RuntimeError("broken callback")

    with (
        token.while_running(broken),
        token.while_running(lambda: called.append(1)),
        pytest.raises(RuntimeError, match="broken callback"),
    ):
        token.cancel()
    assert called == [1] and token.cancelled
