"""Suite tables state what they measure, and only what applies to the suite."""

import json

from navlearn.evaluation import global_planners
from navlearn.evaluation.records import METRICS
from navlearn.evaluation.report import IDEAL_ZERO, mean_std, metric_definitions, summary_table, table_metrics


def summary(**values: float) -> dict:
    """One controller's summary: every metric 0.5 +- 0.1 unless given (then +- 0) over 3 runs."""
    means = {m.key: values.get(m.key, 0.5) for m in METRICS}
    return {"dwa": {"runs": 3, **means, "std": {k: 0.0 if k in values else 0.1 for k in means}}}


def rows(table: str) -> dict[str, str]:
    """Metric label -> the first controller's cell of a summary table."""
    body = [line.strip("| ").split(" | ") for line in table.splitlines()[4:]]
    return {cells[0]: cells[1] for cells in body}


def test_every_table_row_and_column_has_a_definition():
    assert list(metric_definitions("static", "barn")) == [m.label for m in table_metrics("static", "barn")]
    header = global_planners.results_table("t", {}).splitlines()[2]
    assert list(global_planners.METRIC_DEFINITIONS) == [c.strip() for c in header.strip("|").split("|")][1:]


def test_only_the_barn_suite_shows_the_barn_score():
    for suite in ("static", "obstacle", "random", "maps"):
        assert "Score (BARN formula)" not in rows(summary_table(suite, summary())), suite
        assert "Score (BARN formula)" not in metric_definitions(suite)
    assert rows(summary_table("barn", summary()))["Score (BARN formula)"] == "0.50 +- 0.10 (3)"


def test_mean_and_std_are_printed_to_the_same_decimals():
    assert mean_std(8.1, 0.0366) == "8.100 +- 0.037"  # was "8.1 +- 0.0366"
    assert mean_std(26.46, 1.593) == "26.5 +- 1.6" and mean_std(1234.5, 250.0) == "1234 +- 250"
    assert mean_std(0.0114, 0.0) == "0.0114 +- 0" and mean_std(0.5, 1e-7) == "0.5 +- 1e-07"
    assert mean_std(0.32, 5.6e-17) == "0.32 +- 0"  # ten equal clearances, summed in floating point


def test_a_metric_zero_by_construction_says_so_instead_of_zero_plus_minus_zero():
    table = rows(summary_table("static", summary(command_rmse_v=0.0, command_rmse_w=0.02, collision_rate=0.0)))
    assert table["Command-to-odometry RMSE, v (m/s)"] == f"{IDEAL_ZERO} (3)"
    assert table["Command-to-odometry RMSE, w (rad/s)"] == "0.02 +- 0 (3)"  # not zero: measured
    assert table["Collision rate (%)"] == "0 +- 0 (3)"  # zero by outcome, not by construction


def test_a_suite_whose_first_run_found_no_path_still_writes_its_figures(tmp_path, capsys):  # type: ignore[no-untyped-def]
    from navlearn.cli.main import main

    # the Jackal does not fit the obstacle scenario's passages: A* finds no path, a measured outcome
    args = ["evaluate", "local", "--suite", "obstacle", "--runs", "1", "--robot", "jackal", "--out", str(tmp_path)]
    assert main(args) == 0
    run = json.loads((tmp_path / "runs.json").read_text())[0]
    assert run["outcome"] == "no_path" and "not reachable" in run["no_path_reason"]  # it was in simulate's only
    assert json.loads((tmp_path / "summary.json").read_text())["controllers"]["dwa"]["no_path_rate"] == 1.0
    assert "| No-path rate (%) | 100 +- 0 (1) |" in (tmp_path / "table.md").read_text()
    assert (tmp_path / "tracking_error.png").is_file() and (tmp_path / "trajectories.png").is_file()
