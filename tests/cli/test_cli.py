"""The CLI as users run it: real subprocesses for the demo and error paths, main() for the rest."""

import argparse
import base64
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import navlearn
from navlearn.cli.main import build_parser, main
from navlearn.evaluation import global_planners
from navlearn.evaluation.report import IDEAL_ZERO, table_metrics
from navlearn.experiments import demo
from navlearn.maps import GridMap, load_map, write_map_server


def _run(*args: str, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "navlearn.cli.main", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess[str]]:  # type: ignore[no-untyped-def]
    """`navlearn demo` at its default path: (the folder it ran in, the process)."""
    cwd = tmp_path_factory.mktemp("demo")
    # ~100 s on an idle 2-core machine, 231 s on a slow one (BENCHMARKS.md), more with numba's first
    # compile: the timeout only catches a hang
    return cwd, _run("demo", cwd=cwd, timeout=1200)


def table_metrics_labels(suites: tuple[str, ...]) -> set[str]:
    """Labels of the rows of the tables of `suites`."""
    return {m.label for m in table_metrics(*suites)}


def test_demo_default_path_writes_the_report_with_every_table(demo_run):
    tmp_path, proc = demo_run
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "navlearn_out" / "demo"
    summary = json.loads((out / "summary.json").read_text())
    assert all(p["status"] == "OK" for p in summary["global_planners"]["demo_pair"].values())
    assert summary["global_planners"]["random_pairs"]["neural"]["success_rate"] > 0.8
    for name in ("static", "obstacle"):
        controllers = summary["local_planners"][name]
        behind_neural = [f"neural_fallback+{c}" for c in ("dwa", "bc", "ppo")]
        assert list(controllers) == ["dwa", "bc", "ppo", *behind_neural]
        assert all(c["runs"] == demo.RUNS for c in controllers.values())
        # behind A*: none collides, nearly all arrive (the stall check costs A*+DWA obstacle seed 5)
        assert all(controllers[c]["collision_rate"] == 0 for c in ("dwa", "bc", "ppo"))
        assert all(controllers[c]["success_rate"] >= 0.9 for c in ("dwa", "bc", "ppo"))
    people = summary["people"]["summary"]
    assert list(people) == list(demo.PEOPLE_CONTROLLERS)
    assert all(c["runs"] == 2 * demo.PEOPLE_RUNS and c["intrusion_s"] is not None for c in people.values())
    html = (out / "report.html").read_text()
    headline = {label for label, _, _ in demo.HEADLINE}
    rows = [m.label for m in table_metrics(*demo.SCENARIOS, demo.PEOPLE_SUITE)]
    people_rows = {m.label for m in table_metrics(demo.PEOPLE_SUITE)}
    assert headline <= set(rows) and "Personal-space intrusion (s)" in people_rows
    for label in rows:  # the scenario tables, the people's table and the definitions, + both headline tables
        expected = 1 + 2 * (label in table_metrics_labels(demo.SCENARIOS)) + (label in people_rows)
        assert html.count(f"<td>{label}</td>") == expected + 2 * (label in headline), label
    assert "Score (BARN formula)" not in html  # only the BARN suite has it
    assert html.count(f"<td>{IDEAL_ZERO} (10)</td>") == 2 * 2 * len(summary["local_planners"]["static"])
    for column in global_planners.METRIC_DEFINITIONS:
        assert html.count(f"<th>{column}</th>") == 1 and f"<td>{column}</td>" in html, column
    assert "<td>astar</td>" in html and "<td>neural</td>" in html and "Expansions / rollout steps" in html
    assert f"<td>navlearn version</td>\n<td>{navlearn.__version__}</td>" in html
    assert re.search(r"<td>git commit</td>\n<td>([0-9a-f]{40}( \(uncommitted changes\))?|unknown)</td>", html)
    assert (
        "navlearn evaluate local --suite obstacle --controller dwa,bc,ppo --global-planner astar,neural_fallback "
        "--runs 10 --seed 0" in html
    )
    sources = re.findall(r'src="([^"]+)"', html)
    assert sources and all(s.startswith(("data:image/png;base64,", "data:image/gif;base64,")) for s in sources)
    md = (out / "report.md").read_text()
    figures = re.findall(r"!\[[^]]*\]\(([^)]+)\)", md)
    assert len(figures) == len(sources) == 15  # plan, 4 per scenario table, the GIF, 4 among people and their GIF
    for rel in figures:
        data = (out / rel).read_bytes()
        assert len(data) > 10_000 and base64.b64encode(data).decode() in html, rel
    gif = Image.open(out / "obstacle_ppo.gif")
    assert gif.format == "GIF" and gif.n_frames == 120 and (out / "obstacle_ppo.gif").stat().st_size < 3_000_000
    listed = re.findall(r"^  (\S+)", proc.stdout, flags=re.M)
    assert "navlearn_out/demo/report.html" in listed and "navlearn_out/demo/obstacle_ppo.gif" in listed
    assert {"navlearn_out/demo/people_dwa_dynamic.gif", "navlearn_out/demo/dynamic/trajectories.png"} <= set(listed)
    assert all((tmp_path / f).is_file() for f in listed)
    assert "RMS jerk angular (rad/s^3)" in proc.stdout and "Length / A*" in proc.stdout


def test_the_demo_report_renders_in_a_real_browser(demo_run, tmp_path: Path):
    from tests.browser import assert_renders, open_page

    out = demo_run[0] / "navlearn_out" / "demo"
    report = open_page(out / "report.html", tmp_path / "demo_report.png")
    assert_renders(report, images=(out / "report.md").read_text().count("!["))
    assert report.title.startswith("navlearn demo")


def test_plan_json_and_plot(tmp_path: Path, capsys):
    plot = tmp_path / "p.png"
    code = main(
        ["plan", "--map", "turtlebot3_world", "--start", "-2,-0.5", "--goal", "1.9,0.6", "--plot", str(plot), "--json"]
    )
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["status"] == "OK" and 4.0 < result["length_m"] < 6.0
    assert set(result) >= {"status", "length_m", "cost", "expansions", "runtime_ms", "path"}
    assert np.allclose(result["path"][0], [-1.975, -0.475]) and plot.is_file()


def test_plan_with_the_neural_planner_in_both_directions(capsys):
    args = ["plan", "--map", "turtlebot3_world", "--start", "-2,-0.5", "--goal", "1.9,0.6", "--planner", "neural"]
    assert main([*args, "--bidirectional", "on", "--json"]) == 0
    both = json.loads(capsys.readouterr().out)
    assert main([*args, "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert both["status"] == one["status"] == "OK" and both["length_m"] <= one["length_m"] * 1.05
    assert np.allclose(both["path"][0], one["path"][0]) and np.allclose(both["path"][-1], one["path"][-1])


def test_plan_in_cells(capsys):
    assert main(["plan", "--map", "turtlebot3_world", "--cells", "--start", "190,160", "--goal", "200,230"]) == 0
    assert capsys.readouterr().out.startswith("OK:")


@pytest.fixture()
def walled_map(tmp_path: Path) -> Path:
    data = np.zeros((20, 20), np.int8)
    data[:, 10] = 100
    return write_map_server(GridMap(data, 0.1), tmp_path / "walled.yaml")


@pytest.mark.parametrize(
    ("args", "code", "needle"),
    [
        (["--map", "missing.yaml", "--start", "0,0", "--goal", "1,1"], 2, "map file not found"),
        (["--map", "turtlebot3_wrld", "--start", "0,0", "--goal", "1,1"], 2, "built-in maps: turtlebot3_world, "),
        (["--map", "{bad}", "--start", "0,0", "--goal", "1,1"], 2, "missing required field 'image'"),
        (["--map", "{walled}", "--start", "x,y", "--goal", "1,1"], 2, "--start must be two numbers"),
        (["--map", "{walled}", "--start", "-5,0.5", "--goal", "0.5,0.5"], 1, "OUT_OF_BOUNDS"),
        (["--map", "{walled}", "--start", "1.05,0.5", "--goal", "0.5,0.5"], 1, "START_OCCUPIED"),
        (["--map", "{walled}", "--start", "0.5,0.5", "--goal", "1.5,0.5"], 1, "NO_PATH"),
    ],
)
def test_bad_input_gives_one_line_and_exit_code(tmp_path: Path, walled_map: Path, args, code, needle):
    bad = tmp_path / "bad.yaml"
    bad.write_text("resolution: 0.05\norigin: [0, 0, 0]\n")
    args = [a.format(walled=walled_map, bad=bad) for a in args]
    proc = _run("plan", *args)
    assert proc.returncode == code
    assert needle in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_maps_generate_and_show(tmp_path: Path, capsys):
    assert (
        main(["maps", "generate", "--family", "obstacle_rich", "--seed", "3", "--size", "8,6", "--out", str(tmp_path)])
        == 0
    )
    gm = load_map(tmp_path / "obstacle_rich_3.yaml")
    assert gm.shape == (120, 160)
    assert main(["maps", "show", str(tmp_path / "obstacle_rich_3.yaml"), "--out", str(tmp_path / "show.png")]) == 0
    assert (tmp_path / "show.png").stat().st_size > 5_000


def test_maps_generate_draws_every_family_with_slam_artefacts(tmp_path: Path, capsys):
    for family in ("warehouse", "office", "hall", "house"):
        args = ["maps", "generate", "--family", family, "--seed", "1", "--size", "12,10", "--out", str(tmp_path)]
        assert main([*args, "--slam", "0.8"]) == 0
        grid = load_map(tmp_path / f"{family}_1.yaml")
        assert (grid.data == -1).any() and (grid.data == 100).any() and (grid.data == 0).any()
        assert grid.shape[0] >= 200 and grid.shape[1] >= 240  # the building, and an unknown border
    assert main(["maps", "generate", "--slam", "2", "--out", str(tmp_path)]) == 2
    assert "--slam must be <= 1.0, got 2.0" in capsys.readouterr().err


def test_maps_generate_keeps_an_existing_map_of_the_same_name(tmp_path: Path, capsys):
    assert main(["maps", "generate", "--seed", "3", "--size", "8,6", "--out", str(tmp_path)]) == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert main(["maps", "generate", "--seed", "3", "--size", "10,8", "--out", str(tmp_path)]) == 2
    assert "open_3.yaml already exists" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_unwritable_output_is_one_line(tmp_path: Path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = _run("maps", "generate", "--out", str(blocker / "sub"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_simulate_json_and_plot(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    assert main(["simulate", "--scenario", "static", "--seed", "1", "--json", "--plot", str(tmp_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["outcome"] == "success" and Path(summary["figure"]).is_file()
    assert Path(summary["figure"]).name == "static_dwa_1.png"
    figure = tmp_path / "figures" / "mine.png"  # a .png names the file (a folder of that name was made)
    assert main(["simulate", "--scenario", "static", "--seed", "1", "--json", "--plot", str(figure)]) == 0
    assert json.loads(capsys.readouterr().out)["figure"] == str(figure) and figure.is_file()


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (None, "unknown scenario 'nowhere'"),
        ("map: office_open\nstart: [1, 2]\ngoal: [3, 3]\n", "start must be"),
        ("map: office_open\nstart: [0.05, 0.05, 0]\ngoal: [3, 3]\n", "footprint (radius 0.105 m) overlaps a wall"),
    ],
)
def test_simulate_bad_input_is_one_line(tmp_path: Path, content, needle):  # type: ignore[no-untyped-def]
    target = "nowhere"
    if content is not None:
        target = str(tmp_path / "s.yaml")
        Path(target).write_text(content)
    proc = _run("simulate", "--scenario", target)
    assert proc.returncode == 2 and needle in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_simulate_with_a_dwa_config_file(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    good = tmp_path / "dwa.yaml"
    good.write_text("critic_settings:\n  speed: {weight: 0.2}\nhorizon: 2.0\n")
    assert main(["simulate", "--scenario", "static", "--dwa-config", str(good), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["outcome"] == "success"
    bad = tmp_path / "bad.yaml"
    bad.write_text("w_speeed: 0.2\n")
    assert main(["simulate", "--scenario", "static", "--dwa-config", str(bad)]) == 2
    assert "unknown field(s) ['w_speeed']" in capsys.readouterr().err
    bad.write_text("horizon: -1\n")
    assert main(["simulate", "--scenario", "static", "--dwa-config", str(bad)]) == 2
    assert "DWAConfig.horizon" in capsys.readouterr().err


def test_neural_pipeline_through_the_cli(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    data, run = tmp_path / "data", tmp_path / "run"
    assert main(["data", "global", "--preset", "tiny", "--out", str(data)]) == 0
    assert capsys.readouterr().out.startswith("wrote 4 shards")
    assert main(["data", "global", "--preset", "tiny", "--out", str(data)]) == 0  # says it did nothing
    assert capsys.readouterr().out.startswith("nothing to do: all 4 shards")
    (data / "val_0000.npz").write_bytes(b"damaged")
    assert main(["data", "global", "--preset", "tiny", "--out", str(data)]) == 0
    assert capsys.readouterr().out.startswith("wrote 1 missing or damaged shards; 4 shards")
    sized = tmp_path / "sized.yaml"
    sized.write_text("model: {size: 256}\n")  # not the dataset's S: it was silently replaced by it
    assert main(["train", "global", "--data", str(data), "--out", str(run), "--config", str(sized)]) == 2
    assert "sets model.size 256, but the dataset" in capsys.readouterr().err and not run.exists()
    assert main(["train", "global", "--data", str(data), "--out", str(run), "--width", "8", "--epochs", "1"]) == 0
    assert (run / "best.pt").is_file()
    capsys.readouterr()
    code = main(
        [
            "plan",
            "--map",
            "office_open",
            "--start",
            "5.675,8.925",
            "--goal",
            "3.325,6.725",
            "--planner",
            "neural",
            "--model",
            str(run / "best.pt"),
            "--fallback",
            "--json",
        ]
    )
    assert code == 0 and json.loads(capsys.readouterr().out)["status"] == "OK"
    (tmp_path / "bad.pt").write_bytes(b"nope")
    assert (
        main(
            [
                "plan",
                "--map",
                "office_open",
                "--start",
                "5.6,8.9",
                "--goal",
                "3.3,6.7",
                "--planner",
                "neural",
                "--model",
                str(tmp_path / "bad.pt"),
            ]
        )
        == 2
    )
    assert "cannot read the navlearn neural-planner checkpoint" in capsys.readouterr().err
    model = ["--model", str(run / "best.pt"), "--json"]
    assert main(["evaluate", "global", "--data", str(data), "--split", "val", "--tries", "1", *model]) == 0
    split = json.loads(capsys.readouterr().out)
    assert split["episodes"] == 4 and sum(split["statuses"].values()) == 4
    onnx = tmp_path / "model.onnx"
    assert main(["export", "onnx", "--model", str(run / "best.pt"), "--out", str(onnx)]) == 0 and onnx.is_file()
    assert main(["evaluate", "global", "--data", str(data), "--split", "val", "--model", str(onnx), "--json"]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["episodes"] == 4
    ignored_options = ((["--out", str(run / "eval")], "--out goes with --maps"), (["--planner", "astar"], "--planner"))
    for ignored, word in ignored_options:
        assert main(["evaluate", "global", "--data", str(data), *ignored]) == 2  # it was ignored, exit 0
        assert word in capsys.readouterr().err


def _subcommands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every command path of the CLI, the top level included."""
    paths = [prefix]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                paths += _subcommands(sub, (*prefix, name))
    return paths


@pytest.mark.parametrize("command", _subcommands(build_parser()), ids=" ".join)
def test_every_help_text_renders(command: tuple[str, ...], capsys):  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as exit_info:
        main([*command, "--help"])
    assert exit_info.value.code == 0
    assert "usage:" in capsys.readouterr().out


def test_ctrl_c_while_the_cli_loads_is_one_line_and_exit_130(tmp_path):  # type: ignore[no-untyped-def]
    import signal
    import time

    script = Path(sys.executable).with_name("navlearn")  # the console script, as a user runs it
    args = [str(script), "evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(tmp_path)]
    proc = subprocess.Popen(args, stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)  # within its ~1 s of imports (or later: then the command's own handler answers)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and len(err.strip().splitlines()) == 1, err
    assert err.startswith("navlearn: interrupted (")


def test_a_reader_of_stdout_that_left_ends_the_command_without_a_word() -> None:
    """`navlearn ... | head`: the BrokenPipeError of a write is no error of the user's input."""
    code = (
        "import sys; import navlearn.cli.plan as plan; from navlearn.cli.main import main\n"
        "def run(args): raise BrokenPipeError(32, 'Broken pipe')\n"
        "plan.run = run\n"
        "sys.exit(main(['plan', '--map', 'office_open', '--start', '5.6,8.9', '--goal', '3.3,6.7']))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 141 and done.stderr == "", done.stderr


def _kernel_interrupted() -> None:
    """What a Ctrl-C inside a numba kernel raises: SystemErrors around the KeyboardInterrupt."""
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("<function _numba_unpickle> returned a result with an exception set") from None
    except SystemError:  # implicitly chained, as numba's are
        raise SystemError("CPUDispatcher(<function evaluate_cycle>) returned a result with an exception set")  # noqa: B904


def test_ctrl_c_inside_a_kernel_stops_a_task_and_the_command(monkeypatch, capsys):  # type: ignore[no-untyped-def]
    """It was a task's failure (the others ran on, exit 2) or a traceback of SystemErrors."""
    import navlearn.cli.plan as plan
    from navlearn.errors import interrupted
    from navlearn.parallel.base import call

    with pytest.raises(KeyboardInterrupt):
        call(lambda _: _kernel_interrupted(), 0, None)
    assert call(lambda _: 1 / 0, 0, None).error == "ZeroDivisionError: division by zero"  # others stay failures
    assert not interrupted(ValueError("x"))
    monkeypatch.setattr(plan, "run", lambda args: _kernel_interrupted())
    assert main(["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7"]) == 130
    assert capsys.readouterr().err == "navlearn: interrupted (plan)\n"


def test_sigterm_stops_the_command_and_its_workers_as_ctrl_c_does(tmp_path):  # type: ignore[no-untyped-def]
    """What `timeout`, SLURM and `docker stop` send: the command ended with its workers still
    writing runs, and their BrokenPipeError tracebacks."""
    import signal
    import time

    script = Path(sys.executable).with_name("navlearn")
    args = [str(script), "evaluate", "local", "--suite", "random", "--runs", "60", "--workers", "2"]
    proc = subprocess.Popen([*args, "--out", str(tmp_path)], stderr=subprocess.PIPE, text=True)
    runs = tmp_path / "runs.jsonl"
    deadline = time.monotonic() + 120
    while not (runs.is_file() and runs.read_text().count("\n") >= 2) and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and err.strip().splitlines()[-1] == "navlearn: terminated (evaluate local)", err
    assert "Traceback" not in err, err
    written = runs.read_text().count("\n")
    time.sleep(3.0)
    assert runs.read_text().count("\n") == written < 60  # no worker ran on


def test_dwa_config_sets_its_fields_over_the_configs_dwa_section(tmp_path: Path) -> None:
    """--dwa-config changes what it names of --config's `dwa` section and keeps the rest (it
    replaced the whole section: a horizon set in --config was lost to a file of one weight)."""
    import argparse

    from navlearn.cli.common import episode_config_from_args
    from navlearn.control.dwa.planner import OBSERVATION_VARIANTS

    config = tmp_path / "config.yaml"
    config.write_text("dwa: {horizon: 2.0, n_v: 5}\nnavigation: {replan_period: 2.0}\n")
    dwa = tmp_path / "dwa.yaml"
    dwa.write_text("n_v: 7\nrollout_dt: 0.2\n")
    args = argparse.Namespace(config=config, movers=None, dwa_config=str(dwa))
    merged = episode_config_from_args(args)
    assert (merged.dwa.horizon, merged.dwa.n_v, merged.dwa.rollout_dt) == (2.0, 7, 0.2)
    assert merged.navigation.replan_period == 2.0
    variant = episode_config_from_args(argparse.Namespace(config=config, movers=None, dwa_config="motion"))
    assert variant.dwa.critics == OBSERVATION_VARIANTS["motion"] and variant.dwa.horizon == 2.0


def test_yaml_numbers_with_an_exponent_are_numbers(tmp_path: Path) -> None:
    """`2e-1` is a number in every navlearn YAML, as YAML 1.2 reads it (PyYAML's YAML 1.1 reads it
    as text, and the DWA config refused it: "must be a number, got '2e-1'")."""
    from navlearn.config import load_yaml, read_yaml
    from navlearn.control.dwa import DWAConfig

    path = tmp_path / "dwa.yaml"
    path.write_text("goal_tolerance: 2e-1\nhorizon: 1E+0\nn_v: 7\n")
    config = load_yaml(DWAConfig, path)
    assert (config.goal_tolerance, config.horizon, config.n_v) == (0.2, 1.0, 7)
    path.write_text("a: -3e2\nb: .5e1\nc: e5\nd: 1e\ne: '2e-1'\n")
    assert read_yaml(path) == {"a": -300.0, "b": 5.0, "c": "e5", "d": "1e", "e": "2e-1"}
    from navlearn.config import dump_yaml

    path.write_text(dump_yaml({"name": "1e5", "x": 1e-05}))  # a name of that form stays a name
    assert read_yaml(path) == {"name": "1e5", "x": 1e-05}


def test_simulate_refuses_a_figure_it_cannot_write_before_making_any_folder(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """--plot a.gif made a folder a.gif holding the PNG; a bad --realism left --plot's new folder
    behind, empty."""
    assert main(["simulate", "--scenario", "static", "--plot", str(tmp_path / "a.gif")]) == 2
    assert "a .png file or a folder" in capsys.readouterr().err and not (tmp_path / "a.gif").exists()
    folder = tmp_path / "new"
    assert (
        main(["simulate", "--scenario", "static", "--realism", str(tmp_path / "no.yaml"), "--plot", str(folder)]) == 2
    )
    assert "no.yaml: no such file" in capsys.readouterr().err and not folder.exists()
    dotted = tmp_path / "run_0.5"  # a new folder of a dotted name
    assert main(["simulate", "--scenario", "static", "--plot", str(dotted)]) == 0
    assert (dotted / "static_dwa_0.png").is_file()
    assert main(["simulate", "--scenario", "static", "--plot", str(tmp_path / "UP.PNG")]) == 0
    assert (tmp_path / "UP.PNG").is_file()


def test_plan_refuses_options_the_neural_planner_ignores_and_says_when_no_figure_is_written(
    tmp_path: Path, capsys
) -> None:  # type: ignore[no-untyped-def]
    args = ["plan", "--map", "turtlebot3_world", "--start=-2,-0.5", "--goal", "1.9,0.6"]
    assert main([*args, "--planner", "neural", "--allow-unknown"]) == 2
    assert "--allow-unknown and --allow-corner-cutting are A*'s, not neural's" in capsys.readouterr().err
    figure = tmp_path / "p.png"
    assert main(["plan", "--map", "turtlebot3_world", "--start=0,0", "--goal", "1.9,0.6", "--plot", str(figure)]) == 1
    assert "START_OCCUPIED" in (err := capsys.readouterr().err) and "no figure written" in err and not figure.exists()


def test_a_suite_says_what_its_runs_were_made_under(tmp_path):  # type: ignore[no-untyped-def]
    """summary.json held only {suite, controllers}: robot, realism, seeds and command were not in
    any output (a robotics engineer's walk)."""
    from navlearn.cli.main import main

    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--seed", "4", "--realism", "realistic"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    conditions = json.loads((tmp_path / "summary.json").read_text())["conditions"]
    assert conditions["realism"] == "realistic" and conditions["seeds"] == "4..4"
    assert conditions["command"] == f"navlearn {' '.join(args)} --out {tmp_path}"
    assert (tmp_path / "table.md").read_text().startswith("- command: navlearn ")
