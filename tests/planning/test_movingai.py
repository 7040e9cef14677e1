"""The external benchmark check: with no cost or turn penalty and no corner cutting, A* lengths
equal the MovingAI optimal lengths on every problem of every scenario file in tests/data/external."""

from pathlib import Path

import pytest

from navlearn.maps import load_map, read_movingai_scenarios
from navlearn.planning import AStarConfig, AStarPlanner, path_length_cells


def _scenario_files(data: Path) -> list[tuple[Path, Path]]:
    pairs = []
    for scen in sorted((data / "movingai").glob("*.scen")):
        name = scen.name.removesuffix(".scen")
        map_file = scen.with_name(name) if name.endswith(".map") else scen.with_name(name.rsplit("-", 2)[0] + ".map")
        pairs.append((map_file, scen))
    return pairs


def _tolerance(text: str) -> float:
    """One unit in the last decimal the file gives (files round or truncate), plus 1e-8 per unit
    of length: the 8-decimal files were computed with a sqrt(2) that is short by ~1e-9."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 10.0**-decimals + 1e-8 * float(text)


def test_every_scenario_file_has_its_map(external_data):
    pairs = _scenario_files(external_data)
    assert len(pairs) >= 10
    for map_file, _ in pairs:
        assert map_file.is_file(), map_file


@pytest.mark.parametrize("index", range(10))
def test_movingai_optimal_lengths(external_data, index):
    pairs = _scenario_files(external_data)
    if index >= len(pairs):
        pytest.skip("fewer scenario files")
    map_file, scen = pairs[index]
    grid = load_map(map_file)
    problems = read_movingai_scenarios(scen, grid)
    raw = [line.split()[-1] for line in scen.read_text().splitlines()[1:] if line.strip()]
    assert len(raw) == len(problems) > 0
    planner = AStarPlanner(AStarConfig(cost_weight=0.0, turn_weight=0.0, allow_corner_cutting=False))
    bad = []
    for problem, text in zip(problems, raw, strict=True):
        assert (problem.map_height, problem.map_width) == grid.shape
        result = planner.plan_cells(grid, problem.start_cell, problem.goal_cell)
        length = path_length_cells(result.cells) if result.ok else float("nan")
        if not abs(length - problem.optimal_length) <= _tolerance(text):
            bad.append((problem.start_cell, problem.goal_cell, length, problem.optimal_length))
    assert not bad, f"{len(bad)} of {len(problems)} problems differ, e.g. {bad[:3]}"
