import dataclasses
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.errors import ConfigError, InputError, MapFormatError
from navlearn.evaluation.records import METRICS, Outcome, RunResult, aggregate
from navlearn.evaluation.runner import build_trials, run_suite

JSON_KEYS = {
    "runs",
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "score_mean",
    "spl_mean",
    "path_length_m",
    "time_to_goal_s",
    "final_goal_error_m",
    "avg_speed_mps",
    "rms_jerk_linear",
    "rms_jerk_angular",
    "tracking_rmse_m",
    "min_clearance_m",
}


def test_trials_are_paired_across_controllers():
    trials = build_trials("random", ["dwa", "other"], runs=3, seed=5)
    by = {c: [(t.key, t.seed) for t in trials if t.controller == c] for c in ("dwa", "other")}
    assert by["dwa"] == by["other"] == [("random:open:5", 5), ("random:obstacle_rich:6", 6), ("random:open:7", 7)]


def test_suite_resumes_from_the_records_written(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    trials = build_trials("static", ["dwa"], runs=3)
    first = run_suite(trials[:2], tmp_path, progress=False)
    with open(tmp_path / "runs.jsonl", "a") as fh:
        fh.write('{"id": "torn')  # an interrupted write
    lines_before = (tmp_path / "runs.jsonl").read_text().count("\n")
    results = run_suite(trials, tmp_path)
    assert f"2 of 3 runs are already in {tmp_path / 'runs.jsonl'}: reused" in capsys.readouterr().err
    assert [r.id for r in results] == [t.id for t in trials]
    assert results[:2] == first
    assert (tmp_path / "runs.jsonl").read_text().count("\n") == lines_before + 1


def _run(**fields: object) -> RunResult:
    """A RunResult with neutral values for the fields a test does not set."""
    base: dict[str, object] = dict(
        id="x", suite="static", key="static", seed=0, controller="dwa", planners="dwa", scenario="static",
        outcome=Outcome.SUCCESS, time_s=1.0, path_length_m=1.0, goal_error_m=0.0, reference_length_m=1.0,
        min_clearance_m=None, tracking_rmse_m=None, rms_jerk_linear=0.0, rms_jerk_angular=0.0, avg_speed_mps=0.0,
        mean_abs_speed_mps=0.0, mean_cross_track_m=None, command_rmse_v=0.0, command_rmse_w=0.0, recovery_cycles=0,
        replans=0, shortest_length_m=1.0, spl=1.0, score=0.0, shield_acts=0, global_plan_ms=1.0,
    )  # fmt: skip
    return RunResult(**(base | fields))  # type: ignore[arg-type]


def test_aggregate_means_over_runs_and_successes():
    rows = [
        _run(outcome=Outcome.SUCCESS, score=0.2, spl=0.9, path_length_m=5.0, time_s=20.0, goal_error_m=0.1,
             avg_speed_mps=0.2, rms_jerk_linear=1.0, rms_jerk_angular=2.0, tracking_rmse_m=0.05, min_clearance_m=0.1,
             mean_cross_track_m=0.04, command_rmse_v=0.01, command_rmse_w=0.1),
        _run(outcome=Outcome.COLLISION, score=0.0, spl=0.0, path_length_m=2.0, time_s=9.0, goal_error_m=3.0,
             avg_speed_mps=0.1, rms_jerk_linear=3.0, rms_jerk_angular=4.0, tracking_rmse_m=0.15,
             min_clearance_m=-0.01, mean_cross_track_m=0.1, command_rmse_v=0.03, command_rmse_w=0.3),
    ]  # fmt: skip
    s = aggregate(rows)["dwa"]
    assert s["runs"] == 2 and s["success_rate"] == 0.5 and s["collision_rate"] == 0.5
    assert s["path_length_m"] == 5.0 and s["time_to_goal_s"] == 20.0  # successful runs only
    assert s["final_goal_error_m"] == pytest.approx(1.55) and s["tracking_rmse_m"] == pytest.approx(0.1)
    assert s["mean_cross_track_m"] == pytest.approx(0.07) and s["command_rmse_w"] == pytest.approx(0.2)
    assert {m.key for m in METRICS} | {"runs", "std", "counts", "worst", "global_planner", "local_planner"} == set(s)
    assert s["worst"] == {"min_clearance_m": -0.01, "min_people_distance_m": None}  # the run closest to a wall
    assert s["counts"]["path_length_m"] == 1 and s["counts"]["final_goal_error_m"] == 2  # what each mean is over


def test_tables_say_how_sure_a_success_rate_is():
    """A 10-point gap was shown as '1.11x' or '90 +- 30 (10)', with nothing to say it is one run:
    now k / n with its Wilson interval, and the paired runs against the first planner with the
    exact McNemar test."""
    from navlearn.evaluation.report import summary_table

    rows = []
    for seed in range(10):
        rows.append(_run(seed=seed, planners="dwa", outcome=Outcome.SUCCESS if seed else Outcome.TIMEOUT))
        rows.append(_run(seed=seed, planners="ppo", controller="ppo", outcome=Outcome.SUCCESS))
    summary = aggregate(rows)
    assert "paired_success" not in summary["dwa"]
    paired = summary["ppo"]["paired_success"]
    assert (paired["versus"], paired["pairs"], paired["only_this"], paired["only_versus"]) == ("dwa", 10, 1, 0)
    assert paired["p_value"] == pytest.approx(1.0)  # one differing pair: no evidence
    table = summary_table("static", summary)
    assert "| Successes, k / n [95 % interval, %] | 9 / 10 [60, 98] | 10 / 10 [72, 100] |" in table
    assert "| Paired runs only it / only dwa succeeded in (exact McNemar p) | - | 1 / 0 (p 1) |" in table
    assert "| Min. clearance, worst run (m) | n/a | n/a |" in table  # no run measured one


def test_run_results_round_trip_through_json():
    run = _run(barn_success=False, outcome=Outcome.TIMEOUT, trajectory={"poses": [[0.0, 0.0, 0.0]], "dt": 0.1})
    row = json.loads(json.dumps(run.to_dict()))
    assert row["outcome"] == "timeout" and "bag" not in row
    assert RunResult.from_dict(row) == run and not run.succeeded


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("time_s", "abc", "time_s must be float, got 'abc'"),
        ("time_s", [1], "time_s must be float, got [1]"),
        ("seed", 1.5, "seed must be int, got 1.5"),
        ("trajectory", 5, "trajectory must be dict"),
        ("barn_success", "yes", "barn_success must be bool | None, got 'yes'"),
        ("outcome", "crashed", "'crashed' is not a valid Outcome"),
        ("min_clearance_m", float("nan"), "min_clearance_m is NaN"),
    ],
)
def test_an_edited_run_row_is_refused_naming_the_field(field, value, message):  # type: ignore[no-untyped-def]
    row = json.loads(json.dumps(_run(outcome=Outcome.TIMEOUT).to_dict())) | {field: value}
    with pytest.raises(InputError, match=re.escape(message)):
        RunResult.from_dict(row)


def test_cli_json_keys_and_barn_suite(tmp_path: Path, capsys, external_data):  # type: ignore[no-untyped-def]
    code = main(
        [
            "evaluate",
            "local",
            "--suite",
            "barn",
            "--barn-dir",
            str(external_data / "barn"),
            "--worlds",
            "3,9",
            "--runs",
            "1",
            "--out",
            str(tmp_path),
            "--json",
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["suite"] == "barn" and set(out["controllers"]["dwa"]) >= JSON_KEYS
    assert out["controllers"]["dwa"]["runs"] == 2 and 0 < out["controllers"]["dwa"]["score_mean"] <= 0.5
    for name in (
        "runs.csv",
        "runs.json",
        "summary.json",
        "table.md",
        "trajectories.png",
        "velocity_linear.png",
        "velocity_angular.png",
        "tracking_error.png",
    ):
        assert (tmp_path / name).is_file(), name


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--suite", "barn"], "needs --barn-dir"),
        (["--suite", "maps"], "needs --maps"),
        (["--suite", "static", "--runs", "0"], "--runs must be 1..100000, got 0"),
        (["--suite", "static", "--controller", "magic"], "unknown local planner 'magic'; available: dwa"),
        (["--suite", "static", "--global-planner", "magic"], "unknown global planner 'magic'; available: astar"),
        (["--suite", "barn", "--barn-dir", "{barn}", "--worlds", "1,2"], "no BARN world(s) [1, 2]"),
        (["--suite", "barn", "--barn-dir", "{barn}", "--worlds", "a"], "--worlds must be"),
    ],
)
def test_cli_bad_input(tmp_path: Path, capsys, external_data, args, needle):  # type: ignore[no-untyped-def]
    args = [a.format(barn=external_data / "barn") for a in args]
    assert main(["evaluate", "local", *args, "--out", str(tmp_path)]) == 2
    assert needle in capsys.readouterr().err


def test_a_barn_folder_without_reference_paths_is_refused_before_any_run(tmp_path: Path, capsys, external_data):  # type: ignore[no-untyped-def]
    """It failed once every run had been simulated, at the first score."""
    (tmp_path / "barn" / "grid_files").mkdir(parents=True)
    grid = external_data / "barn" / "grid_files" / "grid_3.npy"
    (tmp_path / "barn" / "grid_files" / "grid_3.npy").write_bytes(grid.read_bytes())
    args = ["evaluate", "local", "--suite", "barn", "--barn-dir", str(tmp_path / "barn"), "--out", str(tmp_path / "o")]
    assert main(args) == 2
    assert "no reference path" in capsys.readouterr().err and not (tmp_path / "o" / "runs.jsonl").exists()


@pytest.mark.parametrize(
    ("cells", "message"),
    [
        (np.full((5, 2), np.nan), "whole cell indices"),
        (np.array([[1.5, 2.0], [3.0, 4.0]]), "whole cell indices"),
        (np.array([[1000, 2000], [1001, 2001]]), "must lie in its 30 x 30 grid"),
        (np.array([[-1, 3], [2, 3]]), "must lie in its 30 x 30 grid"),
    ],
)
def test_a_barn_reference_path_off_its_grid_is_refused(tmp_path: Path, external_data, cells, message):  # type: ignore[no-untyped-def]
    """An all-NaN or off-grid path file gave BARN's best score, 0.5 (a fuzz run's finding)."""
    from navlearn.evaluation.suites import barn_reference_length

    for folder in ("grid_files", "path_files"):
        (tmp_path / folder).mkdir()
    (tmp_path / "grid_files" / "grid_3.npy").write_bytes((external_data / "barn/grid_files/grid_3.npy").read_bytes())
    np.save(tmp_path / "path_files" / "path_3.npy", cells)
    with pytest.raises(MapFormatError, match=message):
        barn_reference_length(tmp_path / "grid_files" / "grid_3.npy")


def test_a_learned_dwa_onnx_file_where_its_pt_is_needed_says_so(tmp_path: Path):
    from navlearn.control.learned.model import load_model
    from navlearn.errors import InputError

    (tmp_path / "m.onnx").write_bytes(b"an ONNX selector")
    with pytest.raises(InputError, match="this needs the .pt model file it was exported from"):
        load_model(tmp_path / "m.onnx")


def test_unknown_suite_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown evaluation suite .mars.; available: static, obstacle"):
        build_trials("mars", ["dwa"], 1)


def test_a_config_file_shapes_the_runs_changes_their_ids_and_is_written_beside_them(tmp_path: Path, capsys):
    config = tmp_path / "episode.yaml"
    config.write_text(
        "navigation:\n  replan_period: 0.0\n  costmap:\n    inflation_radius: 0.4\n"
        "dwa:\n  critic_settings:\n    speed:\n      weight: 0.2\n"
    )
    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(tmp_path / "e"), "--json"]
    assert main([*args, "--config", str(config)]) == 0
    capsys.readouterr()
    written = (tmp_path / "e" / "config.yaml").read_text()
    assert "inflation_radius: 0.4" in written and "weight: 0.2" in written and "replan_period: 0.0" in written
    from navlearn.config import load_yaml
    from navlearn.sim.episode import EpisodeConfig

    default = build_trials("static", ["dwa"], 1)[0]
    custom = build_trials("static", ["dwa"], 1, config=load_yaml(EpisodeConfig, config))[0]
    assert custom.config.navigation.costmap.inflation_radius == 0.4 and custom.id != default.id
    row = json.loads((tmp_path / "e" / "runs.jsonl").read_text().splitlines()[0])
    assert row["id"] == custom.id and row["replans"] == 0


def test_an_unknown_config_section_is_named(tmp_path: Path, capsys):
    config = tmp_path / "episode.yaml"
    config.write_text("navigation:\n  costmap:\n    inflation: 0.4\n")
    assert main(["evaluate", "local", "--suite", "static", "--config", str(config), "--out", str(tmp_path)]) == 2
    assert "CostmapConfig: unknown field(s) ['inflation']" in capsys.readouterr().err


def test_a_model_file_named_as_the_planner_gives_its_contents_to_the_run_id(tmp_path: Path):
    from navlearn.control.learned.selector import shipped_model_path as local_model
    from navlearn.planning.neural.planner import shipped_model_path as global_model

    swap, global_swap = tmp_path / "swap.pt", tmp_path / "global.pt"

    def ids() -> list[str]:
        return [t.id for t in build_trials("static", [str(swap)], 1, 0, global_planners=[str(global_swap)])]

    shutil.copy(local_model("bc"), swap)
    shutil.copy(global_model(), global_swap)
    first = ids()
    shutil.copy(local_model("ppo"), swap)  # another model under the same name: its runs are not reused
    second = ids()
    global_swap.write_bytes(global_swap.read_bytes() + b"\0")
    third = ids()
    assert len({*first, *second, *third}) == 3
    unused = tmp_path / "unused.pt"  # --global-model beside a planner named by its file: the file is planned with
    shutil.copy(global_model(), unused)
    with_unused = build_trials(
        "static", [str(swap)], 1, 0, global_planners=[str(global_swap)], global_models={str(global_swap): str(unused)}
    )
    assert [t.id for t in with_unused] == third


def test_a_map_without_room_for_the_robot_is_refused_before_any_run(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """It was '1 of 1 tasks failed' after the runs were started, naming every run."""
    import numpy as np

    from navlearn.maps import GridMap
    from navlearn.maps.io import write_map_server

    data = np.full((20, 20), 100, np.int8)
    data[10, 10] = 0  # one free cell
    map_file = write_map_server(GridMap(data, 0.05), tmp_path / "one.yaml")
    args = ["evaluate", "local", "--suite", "maps", "--maps", str(map_file), "--runs", "2"]
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "has no room for a 0.105 m robot" in err and "tasks failed" not in err, err


def test_the_scenarios_suite_runs_a_users_scenario_files(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """Paired seeded runs of scenario files (their start, goal, obstacles, movers); an edited file
    is run again on resume (its digest is in the key), a goal in a wall is refused before any run."""
    mine = tmp_path / "mine.yaml"
    text = "map: office_open\nstart: [5.675, 8.925, 0.0]\ngoal: [3.325, 6.725]\nname: mine\n"  # not static's heading
    mine.write_text(text)
    args = ["evaluate", "local", "--suite", "scenarios", "--scenarios", str(mine), "static", "--runs", "2", "--json"]
    assert main([*args, "--out", str(tmp_path / "o")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["controllers"]["dwa"]["runs"] == 4 and summary["controllers"]["dwa"]["success_rate"] == 1.0
    runs = json.loads((tmp_path / "o" / "runs.json").read_text())
    assert {r["scenario"] for r in runs} == {"mine", "static"} and {r["seed"] for r in runs} == {0, 1}
    before = {r["key"] for r in runs}
    mine.write_text(text.replace("goal: [3.325, 6.725]", "goal: [3.325, 6.8]"))
    assert main([*args, "--out", str(tmp_path / "o")]) == 0
    capsys.readouterr()
    after = {r["key"] for r in json.loads((tmp_path / "o" / "runs.json").read_text())}
    assert len(after - before) == 1 and "scenarios:static@" in " ".join(after & before)
    mine.write_text(text.replace("goal: [3.325, 6.725]", "goal: [4.225, 1.075]"))  # in a wall
    assert main([*args, "--out", str(tmp_path / "p")]) == 2
    assert "mine.yaml: scenario 'mine': the goal (4.225, 1.075) lies inside a wall" in capsys.readouterr().err
    assert main(["evaluate", "local", "--suite", "static", "--scenarios", str(mine)]) == 2
    assert "--scenarios is for the scenarios suite" in capsys.readouterr().err


def test_a_scenarios_key_changes_with_the_robot_file_the_scenario_names(tmp_path: Path) -> None:
    from navlearn.evaluation.suites import ScenariosSuite, SuiteOptions

    (tmp_path / "bot.yaml").write_text("radius: 0.105\nv_max: 0.22\nw_max: 2.84\nacc_v: 2.5\nacc_w: 3.2\n")
    scenario = tmp_path / "s.yaml"
    scenario.write_text("map: office_open\nstart: [5.675, 8.925, -0.1974]\ngoal: [3.325, 6.725]\nrobot: bot.yaml\n")
    options = SuiteOptions(scenarios=(str(scenario),))
    before = ScenariosSuite().keys(1, 0, options)
    (tmp_path / "bot.yaml").write_text(
        "radius: 0.105\nv_max: 0.3\nw_max: 2.84\nacc_v: 2.5\nacc_w: 3.2\n"
    )  # the scenario file itself unchanged
    assert ScenariosSuite().keys(1, 0, options) != before
    with pytest.raises(ConfigError, match="s.yaml: the scenario, its map or its robot changed while the suite ran"):
        ScenariosSuite().scenario(before[0][0])  # a run of the old key would drive the new robot under it


def test_a_resumed_folder_runs_again_a_run_whose_map_file_changed(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """The maps suite's key names the file, not its contents: after the map was edited the old
    runs were reused and paired with new ones (an evaluation audit's finding). Each run keeps its
    scenario's digest, and a run whose key makes another scenario now runs again."""
    from navlearn.maps import resolve_map
    from navlearn.maps.io import write_map_server

    grid = resolve_map("turtlebot3_world")
    map_file = write_map_server(grid, tmp_path / "edited.yaml")
    trials = build_trials("maps", ["dwa"], runs=1, maps=[str(map_file)])
    first = run_suite(trials, tmp_path / "o", progress=False)
    again = run_suite(trials, tmp_path / "o", progress=False)  # unchanged: reused
    assert again == first and "1 of 1 runs are already in" in capsys.readouterr().err
    text = map_file.read_text()
    map_file.write_text(text.replace(f"resolution: {grid.resolution}", "resolution: 0.06"))
    assert map_file.read_text() != text
    edited = run_suite(trials, tmp_path / "o", progress=False)
    err = capsys.readouterr().err
    assert "0 of 1 runs are already in" in err and "1 whose key now makes another scenario run again" in err
    assert edited[0].scenario_sha != first[0].scenario_sha
    assert len((tmp_path / "o" / "runs.jsonl").read_text().splitlines()) == 1  # the old row replaced


@pytest.mark.parametrize(("option", "value"), [("--maps", "turtlebot3_world"), ("--scenarios", "static")])
def test_a_map_or_scenario_named_twice_is_refused(option: str, value: str, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """Each of its runs counted twice in the means and the paired tests (an evaluation audit's finding)."""
    suite = option.removeprefix("--")
    args = ["evaluate", "local", "--suite", suite, option, value, value, "--out", str(tmp_path)]
    assert main(args) == 2
    assert "twice: each run would count twice in the means" in capsys.readouterr().err


def test_a_scenario_named_by_name_and_by_file_is_refused(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """`--scenarios static <its file>` or a copy of a file made two keys of one scenario."""
    from importlib.resources import files

    copy = tmp_path / "copy.yaml"
    copy.write_text((files("navlearn") / "data" / "scenarios" / "static.yaml").read_text())
    args = ["evaluate", "local", "--suite", "scenarios", "--scenarios", "static", str(copy)]
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    assert f"--scenarios names one scenario twice (static and {copy})" in capsys.readouterr().err


def test_time_and_length_are_compared_run_by_run_on_the_runs_both_succeeded_in():
    """The table compared each planner's mean over its own successes, which need not be the same
    runs, and gave no interval (an evaluation audit's finding: a paired difference twice the gap
    of the means). The difference row pairs runs by scenario and seed."""
    from navlearn.evaluation.report import summary_table

    runs = [
        _run(id=f"a{i}", planners="a", key=f"k{i}", seed=i, time_s=10.0 + i, path_length_m=5.0) for i in range(4)
    ] + [
        _run(id=f"b{i}", planners="b", key=f"k{i}", seed=i, time_s=12.0 + i, path_length_m=5.0,
             outcome=Outcome.SUCCESS if i < 3 else Outcome.TIMEOUT)
        for i in range(4)
    ]  # fmt: skip
    summary = aggregate(runs)
    time = summary["b"]["paired_difference"]["time_to_goal_s"]
    assert time["pairs"] == 3 and time["mean"] == pytest.approx(2.0) and time["low"] == time["high"] == 2.0
    assert summary["b"]["paired_difference"]["path_length_m"]["mean"] == 0.0
    noisy = [*runs[:4], *(dataclasses.replace(r, time_s=r.time_s + 0.1 * i) for i, r in enumerate(runs[4:]))]
    spread = aggregate(noisy)["b"]["paired_difference"]["time_to_goal_s"]
    assert (
        spread["low"] < spread["mean"] < spread["high"]
        and spread == aggregate(noisy)["b"]["paired_difference"]["time_to_goal_s"]
    )  # seeded: the same interval every time
    table = summary_table("static", summary)
    row = "| Time to goal, difference to a on runs both succeeded in [95 % interval] (s) | - | +2 [+2, +2] (3) |"
    assert row in table
