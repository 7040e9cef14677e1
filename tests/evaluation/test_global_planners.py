import json

import numpy as np
import pytest
import torch

from navlearn.cli.main import main
from navlearn.errors import ConfigError
from navlearn.evaluation.global_planners import (
    PairRecord,
    evaluate_global,
    run_pairs,
    sample_pairs,
    summarise,
    write_global_outputs,
)
from navlearn.maps import Costmap, GridMap, generate_map
from navlearn.planning import AStarConfig, AStarPlanner, PlanResult, PlanStatus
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


def test_lengths_are_also_compared_with_the_shortest_path():
    """The A* expert is cost-aware, so "Length / A*" is against a path up to a few % longer than the
    shortest; "Length / shortest" is against the 8-connected optimum (MovingAI's, on its maps)."""
    cm = Costmap.from_grid(generate_map("obstacle_rich", 4), robot_radius=0.105)
    records = run_pairs([cm], {"astar": AStarPlanner()}, pairs=8, seed=3)
    octile = AStarPlanner(AStarConfig(cost_weight=0.0, turn_weight=0.0))
    for r in records:
        assert r.shortest_m > 0 and r.shortest_m == pytest.approx(octile.plan_cells(cm, r.start, r.goal).length_m)
        assert r.expert.length_m >= r.shortest_m - 1e-9
    summary = summarise(records)["astar"]
    assert summary["shortest_length_ratio"] > 1.0 and summary["path_length_ratio"] == pytest.approx(1.0)
    open_map = Costmap.from_grid(GridMap(np.zeros((30, 30), np.int8), 0.1), robot_radius=0.0)
    (record,) = run_pairs([open_map], {"astar": AStarPlanner()}, pairs=1, seed=0)
    dr, dc = np.abs(np.asarray(record.start) - np.asarray(record.goal))
    assert record.shortest_m == pytest.approx(0.1 * (max(dr, dc) + (np.sqrt(2) - 1) * min(dr, dc)))  # octile


def test_paired_summary_counts_fallbacks_separately():
    torch.manual_seed(0)
    cms = [Costmap.from_grid(generate_map("open", 1), robot_radius=0.105)]
    neural = NeuralPlanner(
        build_model(ModelConfig(variant="fast", size=32, width=8)), EncodingConfig(size=32), fallback=True
    )
    out = evaluate_global(cms, {"astar": AStarPlanner(), "neural": neural}, pairs=6, seed=1)
    a = out["astar"]
    assert (a["success_rate"], a["fallback_rate"], a["path_length_ratio"]) == pytest.approx((1.0, 0.0, 1.0))
    assert a["path_length_ratio_interval"] == [1.0, 1.0]  # A* against itself: no spread
    assert a["success_interval"] == pytest.approx([0.6097, 1.0], abs=1e-4)  # 6 / 6, Wilson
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
    assert set(out["planners"]["astar"]) >= {
        "pairs",
        "success_rate",
        "fallback_rate",
        "path_length_ratio",
        "runtime_ms_median",
    }
    assert main(["evaluate", "global", "--family", "open", "--planner", "dijkstra"]) == 2
    assert "unknown global planner 'dijkstra'; available: astar, neural" in capsys.readouterr().err


def _result(length: float, runtime: float, ok: bool = True, fallback: bool = False) -> PlanResult:
    status = PlanStatus.OK if ok else PlanStatus.NO_PATH
    return PlanResult(status, length_m=length, runtime_s=runtime, fallback=fallback)


def test_win_rates_count_wins_ties_and_losses_over_pairs_both_solved():
    expert = _result(10.0, 0.002)
    rows = [  # neural: shorter by 5 % and faster; within 1 % (tie) and slower; longer; failed; fallback
        (_result(9.5, 0.001), True),
        (_result(10.05, 0.003), True),
        (_result(11.0, 0.003), True),
        (_result(0.0, 0.003, ok=False), False),
        (_result(10.0, 0.004, fallback=True), False),
    ]
    records = [PairRecord(0, (0, 0), (1, 1), expert, {"astar": expert, "neural": r}) for r, _ in rows]
    s = summarise(records)["neural"]
    assert s["compared_pairs"] == 3 and s["success_rate"] == pytest.approx(3 / 5)
    assert s["fallback_rate"] == pytest.approx(1 / 5)
    assert (s["length_win_rate"], s["length_tie_rate"], s["length_loss_rate"]) == pytest.approx((1 / 3, 1 / 3, 1 / 3))
    assert s["runtime_win_rate"] == pytest.approx(1 / 3)
    assert s["path_length_ratio"] == pytest.approx((0.95 + 1.005 + 1.1) / 3)
    assert "length_win_rate" not in summarise(records)["astar"]


def test_outputs_hold_the_tables_and_two_example_figures(tmp_path):  # type: ignore[no-untyped-def]
    cms = [Costmap.from_grid(generate_map("open", 2), robot_radius=0.105)]
    planners = {"astar": AStarPlanner(), "neural": AStarPlanner(AStarConfig(cost_weight=0.0))}
    records = run_pairs(cms, planners, pairs=4, seed=0)
    written = write_global_outputs(tmp_path, "test", cms, records)
    names = {p.name for p in written}
    assert {"summary.json", "results.md", "examples.md", "example_1.png", "example_2.png"} <= names
    assert "| neural | 4 |" in (tmp_path / "results.md").read_text()
    assert (tmp_path / "examples.md").read_text().count("\n| ") == 3  # header + 2 examples
    astar_only = run_pairs(cms, {"astar": AStarPlanner()}, pairs=4, seed=0)
    write_global_outputs(tmp_path, "again", cms, astar_only)  # no examples: the earlier figures go
    assert not list(tmp_path.glob("example_*.png")) and (tmp_path / "summary.json").is_file()


class Interrupted:
    """A* that is interrupted (Ctrl-C) on the map `on`."""

    def __init__(self, on: Costmap) -> None:
        self.astar, self.on = AStarPlanner(), on

    def plan_cells(self, costmap, start, goal):  # type: ignore[no-untyped-def]
        if costmap is self.on:
            raise KeyboardInterrupt
        return self.astar.plan_cells(costmap, start, goal)

    def plan(self, costmap, start, goal):  # type: ignore[no-untyped-def]
        return self.astar.plan(costmap, start, goal)


def test_an_interrupted_run_keeps_its_finished_maps_and_resumes(tmp_path):  # type: ignore[no-untyped-def]
    cms = [Costmap.from_grid(generate_map("open", seed), robot_radius=0.105) for seed in (2, 3)]
    cache = (tmp_path / "pairs.jsonl", "planners")
    with pytest.raises(KeyboardInterrupt):
        run_pairs(cms, {"neural": Interrupted(cms[1])}, pairs=3, seed=0, cache=cache)
    assert len(cache[0].read_text().splitlines()) == 1  # the first map's records
    whole = run_pairs(cms, {"neural": AStarPlanner()}, pairs=3, seed=0)
    resumed = run_pairs(cms, {"neural": Interrupted(cms[0])}, pairs=3, seed=0, cache=cache)  # map 0 not planned
    for a, b in zip(whole, resumed, strict=True):
        assert a.map_index == b.map_index and np.array_equal(a.start, b.start) and np.array_equal(a.goal, b.goal)
        for x, y in [(a.expert, b.expert), *((a.results[k], b.results[k]) for k in a.results)]:
            assert x.status == y.status and np.array_equal(x.cells, y.cells) and x.cost == y.cost
    assert len(cache[0].read_text().splitlines()) == 2
    run_pairs(cms, {"neural": AStarPlanner()}, pairs=3, seed=1, cache=cache)  # other pairs: both maps planned
    run_pairs(cms, {"neural": AStarPlanner()}, pairs=3, seed=0, cache=(cache[0], "other planners"))
    assert len(cache[0].read_text().splitlines()) == 6


def test_cli_reuses_the_maps_planned_with_the_same_options(tmp_path, capsys):  # type: ignore[no-untyped-def]
    from navlearn.cli.main import main

    args = ["evaluate", "global", "--maps", "turtlebot3_world", "--pairs", "2", "--out", str(tmp_path), "--json"]
    assert main([*args, "--planner", "astar,neural"]) == 0
    first = capsys.readouterr()
    assert main([*args, "--planner", "astar,neural"]) == 0
    second = capsys.readouterr()
    assert "1 of 1 maps are already in" in second.err and second.out == first.out  # runtimes too: reused
    assert main([*args, "--planner", "astar,neural", "--tries", "1"]) == 0  # another planner: planned
    assert "already in" not in capsys.readouterr().err
    from navlearn.planning.neural.planner import shipped_model_path

    model = str(shipped_model_path().with_suffix(".onnx"))  # --model is the neural planner's, A* beside it
    assert main([*args, "--model", model]) == 0 and "astar" in json.loads(capsys.readouterr().out)["planners"]


def test_runtimes_are_measured_around_each_call_not_taken_from_the_planner():
    class Boastful(AStarPlanner):
        """A* that says it took no time at all."""

        def plan_cells(self, costmap, start, goal):  # type: ignore[no-untyped-def]
            from dataclasses import replace

            return replace(super().plan_cells(costmap, start, goal), runtime_s=0.0)

    cm = Costmap.from_grid(generate_map("obstacle_rich", 4), robot_radius=0.105)
    records = run_pairs([cm], {"boastful": Boastful()}, pairs=4, seed=3)
    assert all(r.results["boastful"].runtime_s > 0 and r.expert.runtime_s > 0 for r in records)
