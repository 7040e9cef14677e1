"""The shipped neural planner after its conversion to the weights-only checkpoint format: the
same plans as the model it was converted from (stored in tests/data), in torch and in the
shipped ONNX file. Re-recorded once, on purpose, for issue 15's second round: `open_ends` (the
goal's coarse block on office_cluttered (161, 176) -> (123, 193) is opened) changed that one
plan, same length in cells; the other 11 are unchanged. These are the plans without `refine` (its
default; the refactor around it changed none), and with it every plan is the same or cheaper
under the expert's cost (`AStarConfig.path_cost`)."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from navlearn.maps import Costmap, resolve_map
from navlearn.planning import AStarConfig
from navlearn.planning.neural.model import FORMAT
from navlearn.planning.neural.planner import NeuralPlanner, shipped_model_path

EXPECTED = Path(__file__).resolve().parents[2] / "data" / "neural_global_expected_plans.json"


def test_the_shipped_checkpoint_is_plain_data_of_the_current_format():
    payload = torch.load(shipped_model_path(), weights_only=True)
    assert payload["format"] == FORMAT and set(payload) == {"format", "model_config", "state_dict", "metrics"}
    assert type(payload["state_dict"]) is dict


@pytest.mark.parametrize("backend", ["torch", "onnx"])
def test_the_shipped_model_gives_the_plans_recorded_before_the_conversion(backend: str):
    expected = json.loads(EXPECTED.read_text())
    planner = NeuralPlanner.from_checkpoint(backend=backend)
    costmaps = {name: Costmap.from_grid(resolve_map(name), robot_radius=0.105) for name in {e["map"] for e in expected}}
    assert len(expected) == 12
    for e in expected:
        result = planner.plan_cells(costmaps[e["map"]], tuple(e["start"]), tuple(e["goal"]))
        assert result.status.name == e["status"], e
        assert np.array_equal(result.cells, np.array(e["cells"]).reshape(-1, 2)), (e["map"], e["start"], e["goal"])


def test_refinement_keeps_every_recorded_plan_or_a_cheaper_one():
    expected = json.loads(EXPECTED.read_text())
    planner = NeuralPlanner.from_checkpoint(refine=True)
    costmaps = {name: Costmap.from_grid(resolve_map(name), robot_radius=0.105) for name in {e["map"] for e in expected}}
    for e in expected:
        result = planner.plan_cells(costmaps[e["map"]], tuple(e["start"]), tuple(e["goal"]))
        assert result.status.name == e["status"], e
        if result.ok:
            costs = costmaps[e["map"]].data
            recorded = AStarConfig().path_cost(costs, np.array(e["cells"]).reshape(-1, 2))
            assert AStarConfig().path_cost(costs, result.cells) <= recorded + 1e-9, e


def test_both_directions_keep_every_recorded_plan_or_a_cheaper_one_from_the_start():
    expected = json.loads(EXPECTED.read_text())
    planner = NeuralPlanner.from_checkpoint(bidirectional=True)
    costmaps = {name: Costmap.from_grid(resolve_map(name), robot_radius=0.105) for name in {e["map"] for e in expected}}
    cheaper = 0
    for e in expected:
        result = planner.plan_cells(costmaps[e["map"]], tuple(e["start"]), tuple(e["goal"]))
        assert result.status.name == e["status"] or (e["status"] != "OK" and result.ok), e
        if result.ok:
            assert tuple(result.cells[0]) == tuple(e["start"]) and tuple(result.cells[-1]) == tuple(e["goal"])
            assert np.allclose(result.path, costmaps[e["map"]].cell_to_world(result.cells))
            costs = costmaps[e["map"]].data
            new = AStarConfig().path_cost(costs, result.cells)
            if e["status"] == "OK":
                recorded = AStarConfig().path_cost(costs, np.array(e["cells"]).reshape(-1, 2))
                assert new <= recorded + 1e-9, e
                cheaper += new < recorded - 1e-9
    assert cheaper >= 1  # the path from the goal won somewhere
