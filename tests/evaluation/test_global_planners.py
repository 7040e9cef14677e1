import json

import numpy as np
import pytest
import torch

from navlearn.cli.main import main
from navlearn.errors import ConfigError
from navlearn.evaluation.global_planners import evaluate_global, sample_pairs
from navlearn.maps import Costmap, GridMap, generate_map
from navlearn.planning import AStarPlanner
from navlearn.planning.neural.encoding import EncodingConfig
from navlearn.planning.neural.model import ModelConfig, build_model
from navlearn.planning.neural.planner import NeuralPlanner


def test_pairs_are_far_apart_on_one_connected_region():
    cm = Costmap.from_grid(generate_map("obstacle_rich", 4), robot_radius=0.105)
    pairs = sample_pairs(cm, 10, np.random.default_rng(0), 2.0)
    planner = AStarPlanner()
    for a, b in pairs:
        assert np.hypot(*(a - b)) * cm.resolution >= 2.0 and planner.plan_cells(cm, a, b).ok
    with pytest.raises(ConfigError, match="no traversable"):
        sample_pairs(Costmap.from_grid(GridMap(np.full((5, 5), 100, np.int8), 0.05)), 1, np.random.default_rng(0))


def test_paired_summary_counts_fallbacks_separately():
    torch.manual_seed(0)
    cms = [Costmap.from_grid(generate_map("open", 1), robot_radius=0.105)]
    neural = NeuralPlanner(
        build_model(ModelConfig(variant="fast", size=32, width=8)), EncodingConfig(size=32), fallback=True
    )
    out = evaluate_global(cms, {"astar": AStarPlanner(), "neural": neural}, pairs=6, seed=1)
    assert out["astar"] == pytest.approx(
        {**out["astar"], "success_rate": 1.0, "fallback_rate": 0.0, "path_length_ratio": 1.0}
    )
    n = out["neural"]
    assert n["pairs"] == 6 and n["success_rate"] + n["fallback_rate"] == pytest.approx(1.0)  # fallback always solves


def test_cli_json_keys(capsys):  # type: ignore[no-untyped-def]
    assert (
        main(
            ["evaluate", "global", "--family", "open", "--n-maps", "1", "--pairs", "3", "--planner", "astar", "--json"]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert set(out["planners"]["astar"]) == {
        "pairs",
        "success_rate",
        "fallback_rate",
        "path_length_ratio",
        "runtime_ms_median",
    }
    assert main(["evaluate", "global", "--family", "open", "--planner", "dijkstra"]) == 2
    assert "unknown planner" in capsys.readouterr().err
