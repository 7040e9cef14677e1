"""Options that used to be ignored or crash (a fresh-user audit of the CLI): each is now used or
refused with one line, exit 2, before any work."""

import json
from pathlib import Path

import numpy as np
import pytest

from navlearn.cli.common import max_windows
from navlearn.cli.main import main
from navlearn.evaluation.runner import build_trials
from navlearn.maps import GridMap
from navlearn.maps.io import write_map_server
from navlearn.planning import AStarPlanner

PLAN = ["plan", "--map", "turtlebot3_world", "--start", "-2.0,-0.5", "--goal", "1.9,0.6"]
GLOBAL = ["evaluate", "global", "--maps", "turtlebot3_world", "--pairs", "1"]


def _refused(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    """`argv` exits 2 with `needle` in one line of stderr, argparse's errors too."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--scenario", "static", "--seed", "-1"], "simulate: error: argument --seed: must be in 0.."),
        (["evaluate", "local", "--suite", "obstical"], "invalid choice: 'obstical'"),
        (["plan", "--map"], "navlearn plan: error: argument --map: expected one argument (see navlearn plan --help)"),
        ([], "navlearn: error: the following arguments are required: COMMAND"),
        (["train", "--preset", "tiny", "bc"], "'tiny' (choose from 'global', 'bc', 'ppo'); options go after the kind"),
    ],
)
def test_usage_errors_are_one_line_naming_the_help(argv: list[str], needle: str, capsys):  # type: ignore[no-untyped-def]
    _refused(argv, needle, capsys)


@pytest.mark.parametrize("name", ["neural_fallback", "neural_paper_rollout"])
def test_model_reaches_every_neural_planner_name(name: str, capsys):  # type: ignore[no-untyped-def]
    # before, these names planned with the shipped model whatever --model said, and exited 0
    _refused([*PLAN, "--planner", name, "--model", "missing.onnx"], "model file not found: missing.onnx", capsys)
    _refused([*GLOBAL, "--planner", f"astar,{name}", "--model", "missing.onnx"], "missing.onnx", capsys)


def test_neural_options_without_the_neural_planner_are_refused(capsys):  # type: ignore[no-untyped-def]
    _refused(
        [*PLAN, "--planner", "neural_paper_rollout", "--tries", "2"],
        "--tries sets the planners neural and neural_paper only",
        capsys,
    )
    _refused([*GLOBAL, "--planner", "astar", "--backtrack", "0"], "--backtrack", capsys)
    _refused([*PLAN, "--planner", "astar", "--tries", "2"], "--tries sets the planners neural and neural_paper", capsys)
    _refused([*PLAN, "--planner", "astar", "--max-window", "128"], "--max-window sets the planners", capsys)
    _refused([*PLAN, "--planner", "neural", "--max-window", "0"], "--max-window: must be 1..1024", capsys)
    _refused([*PLAN, "--planner", "neural", "--max-window", "2000"], "--max-window: must be 1..1024", capsys)


def test_the_largest_window_reaches_the_planner(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    occ = np.zeros((100, 1000), bool)  # a 5 x 50 m hall with a door 0.5 m wide (0.29 m free) at its middle
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    occ[:, 498:502] = True
    occ[45:55, 498:502] = False
    write_map_server(GridMap.from_occupancy(occ, 0.05), tmp_path / "hall.yaml")
    plan = ["plan", "--map", str(tmp_path / "hall.yaml"), "--cells", "--start", "50,20", "--goal", "50,980"]
    assert main([*plan, "--planner", "neural", "--json"]) == 0  # k = 3 (side 384) keeps the door
    assert json.loads(capsys.readouterr().out)["status"] == "OK"
    assert main([*plan, "--planner", "neural", "--max-window", "192", "--json"]) == 1  # k >= 6 closes it
    assert "block-max resampling closes every route in the windows of side <= 192" in capsys.readouterr().out


def test_the_largest_window_reaches_the_closed_loops_neural_planners(tmp_path: Path, capsys, monkeypatch):  # type: ignore[no-untyped-def]
    from navlearn.planning.neural.planner import NeuralPlanner

    local = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(tmp_path / "e")]
    _refused(
        [*local, "--max-window", "128"],
        "--max-window sets the neural global planners' windows; none among astar",
        capsys,
    )
    _refused(
        ["simulate", "--scenario", "static", "--max-window", "128"],
        "--max-window sets the neural global planners' windows; none among astar",
        capsys,
    )
    _refused([*local, "--global-planner", "neural", "--max-window", "0"], "--max-window: must be 1..1024", capsys)
    sides: list[int] = []
    set_max_size = NeuralPlanner.set_max_size
    monkeypatch.setattr(
        NeuralPlanner, "set_max_size", lambda self, side: sides.append(side) or set_max_size(self, side)
    )
    assert (
        main(["simulate", "--scenario", "static", "--global-planner", "neural", "--max-window", "128", "--json"]) == 0
    )
    assert sides[-1] == 128
    assert main([*local, "--global-planner", "astar,neural", "--max-window", "128", "--json"]) == 0
    rows = [json.loads(line) for line in (tmp_path / "e" / "runs.jsonl").read_text().splitlines()]
    assert {r["global_planner"]: r["global_max_window"] for r in rows} == {"astar": 0, "neural": 128}
    assert sides[-1] == 128
    default, bounded = (
        build_trials("static", ["dwa"], 1, global_planners=["neural"], global_max_windows=w)[0]
        for w in ({}, {"neural": 128})
    )
    assert bounded.id != default.id  # a resumed suite does not mix runs of two bounds
    assert (
        build_trials("static", ["dwa"], 1)[0].id
        == build_trials("static", ["dwa"], 1, global_max_windows={"neural": 128})[0].id
    )
    neural = NeuralPlanner.from_checkpoint()
    assert max_windows({"neural": neural}, 1024) == {} == max_windows({"neural": neural}, None)  # the default: same ids
    assert max_windows({"astar": AStarPlanner(), "neural": neural}, 256) == {"neural": 256}


def test_neural_options_with_the_neural_planner_are_taken(capsys):  # type: ignore[no-untyped-def]
    assert main([*GLOBAL, "--planner", "astar,neural,neural_fallback", "--tries", "1", "--json"]) == 0


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--scenario", "static", "--seed", "-1"], "--seed: must be in 0..4294967295 (2^32 - 1), got -1"),
        # seeds past 2^32 - 1 were tracebacks in torch's, SB3's and numpy's seeding (a fuzz run's finding)
        (["train", "bc", "--preset", "tiny", "--seed", str(2**64), "--out", "x"], "--seed: must be in 0..4294967295"),
        (["train", "ppo", "--preset", "tiny", "--bc-model", "b.pt", "--seed", str(2**32), "--out", "x"], "in 0.."),
        ([*PLAN, "--planner", "neural", "--backtrack", str(2**64)], "backtrack must be 0..1000000 (steps)"),
        (["maps", "generate", "--size", "1e308,1e308", "--out", "x.yaml"], "--size WIDTH must be <= 10000.0"),
        (["simulate", "--scenario", "static", "--seed", "abc"], "--seed: must be an integer, got 'abc'"),
        ([*GLOBAL[:-1], "2.5"], "--pairs: must be an integer, got '2.5'"),
        ([*PLAN, "--planner", "neural", "--max-window", "big"], "--max-window: must be an integer, got 'big'"),
        ([*GLOBAL, "--seed", "-3"], "--seed: must be in 0.."),
        (["maps", "generate", "--family", "open", "--seed", "-1", "--out", "x.yaml"], "--seed: must be in 0.."),
        ([*GLOBAL[:-1], "0"], "--pairs: must be >= 1, got 0"),
        (["evaluate", "global", "--family", "open", "--n-maps", "-1"], "--n-maps: must be >= 1"),
        (["evaluate", "local", "--suite", "static", "--controller", ""], "--controller needs at least one name"),
        (["evaluate", "local", "--suite", "static", "--controller", ","], "--controller needs at least one name"),
        (["evaluate", "local", "--suite", "static", "--global-planner", ""], "--global-planner needs at least one"),
        (["evaluate", "local", "--suite", "static", "--controller", "dwa,dwa"], "names dwa more than once"),
        # an empty item was skipped: 'bc,,ppo' ran two planners where three were meant (a fuzz run's finding)
        (["evaluate", "local", "--suite", "static", "--controller", "bc,,ppo"], "empty item in 'bc,,ppo' (item 2)"),
        ([*GLOBAL, "--planner", "astar,"], "--planner has an empty item in 'astar,' (item 2)"),
        ([*GLOBAL, "--planner", ""], "--planner needs at least one name"),
        ([*GLOBAL, "--planner", "astar,neural,astar"], "--planner names astar more than once"),
        (["maps", "generate", "--size", "9000,9000", "--out", "x.yaml"], "over the limit of"),  # was: out of memory
        (["simulate", "--scenario", "static", "--dwa-config", "foo"], "neither an observation variant (paper, motion)"),
        (["evaluate", "local", "--suite", "static", "--maps", "turtlebot3_world"], "--maps is for the maps suite"),
        (["evaluate", "local", "--suite", "random", "--worlds", "1,2"], "--barn-dir and --worlds are for the BARN"),
        (["evaluate", "local", "--suite", "static", "--walkers", "ignore"], "--walkers is for the suites with people"),
    ],
)
def test_bad_counts_seeds_and_name_lists_are_refused(argv: list[str], needle: str, capsys):  # type: ignore[no-untyped-def]
    _refused(argv, needle, capsys)


def test_evaluate_global_refused_for_its_options_leaves_no_folder(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """--pairs 99999 or --tries 9 was refused after the --out folder was claimed: a later
    evaluate local there was refused as another command's folder (a fuzz run's finding)."""
    for bad in (["--pairs", "99999"], ["--planner", "neural", "--tries", "9"]):
        _refused(["evaluate", "global", "--maps", "turtlebot3_world", *bad, "--out", str(tmp_path / "o")], "", capsys)
        assert not (tmp_path / "o").exists()


def test_the_maps_suite_takes_built_in_map_names():
    trials = build_trials("maps", ["dwa"], 1, 0, maps=["turtlebot3_world"])
    assert len(trials) == 1 and trials[0].key.startswith("maps:") and "turtlebot3_world.yaml" in trials[0].key
    assert Path(trials[0].key.split(":")[1]).is_file()


def test_replay_names_what_it_was_given(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    bag = tmp_path / "run"
    bag.mkdir()
    (bag / "run.mcap").write_bytes(b"\x89MCAP0\r\n")
    _refused(["replay", str(bag / "run.mcap")], f"is a file of a ROS 2 bag: replay its folder, {bag}", capsys)
    _refused(["replay", str(tmp_path / "nothere")], "no such bag folder or log file", capsys)
    _refused(["replay", str(bag)], "not a ROS 2 bag folder (no metadata.yaml)", capsys)


def test_a_model_of_another_observation_variant_names_the_variants(capsys):  # type: ignore[no-untyped-def]
    from navlearn.control.learned.selector import shipped_model_path

    model = str(shipped_model_path("crowd_ppo"))
    argv = ["simulate", "--scenario", "static", "--controller", "learned", "--model", model]
    _refused(argv, "observations by variant: paper 511, motion 700 (`--dwa-config NAME`)", capsys)


def test_a_negative_dataset_seed_is_refused_before_any_shard():
    from navlearn.errors import ConfigError
    from navlearn.planning.neural.dataset import DatasetConfig

    with pytest.raises(ConfigError, match="DatasetConfig.seed must be >= 0"):
        DatasetConfig(seed=-1)


def test_a_file_where_the_bags_folder_goes_is_refused_before_the_runs(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    taken = tmp_path / "bags"
    taken.write_text("")
    out = tmp_path / "eval"
    _refused(
        ["evaluate", "local", "--suite", "static", "--runs", "1", "--bags", str(taken), "--out", str(out)],
        "in the way",
        capsys,
    )
    assert not out.exists()


def test_plan_prices_every_planners_path_by_astar_cost(capsys):  # type: ignore[no-untyped-def]
    import json

    costs = {}
    for planner in ("astar", "neural"):
        assert main([*PLAN, "--planner", planner, "--json"]) == 0
        costs[planner] = json.loads(capsys.readouterr().out)
    assert costs["astar"]["astar_cost"] == pytest.approx(costs["astar"]["cost"])  # what A* minimises
    assert costs["neural"]["astar_cost"] >= costs["astar"]["astar_cost"] - 1e-9  # A*'s path is the cheapest


def test_the_paper_network_needs_its_model_in_plan_and_evaluate_global(capsys):  # type: ignore[no-untyped-def]
    _refused([*PLAN, "--planner", "neural_paper"], "--model PATH for plan", capsys)
    _refused(
        [*GLOBAL, "--planner", "astar,neural_paper", "--tries", "1"], "--paper-model PATH for evaluate global", capsys
    )


def test_a_folder_given_for_a_file_is_named_as_a_folder(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    _refused(["plan", "--map", str(tmp_path), "--start", "0,0", "--goal", "1,1"], f"{tmp_path} is a folder", capsys)
    _refused([*PLAN, "--planner", "neural", "--model", str(tmp_path)], f"{tmp_path} is a folder, not a model", capsys)


def test_maps_generate_names_its_options_in_a_range_error(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    _refused(["maps", "generate", "--size", "4,3", "--out", str(tmp_path)], "--size HEIGHT must be >= ", capsys)
    _refused(["maps", "generate", "--resolution", "5", "--out", str(tmp_path)], "--resolution must be <= ", capsys)


def test_a_folder_as_a_model_and_a_world_named_twice_are_refused(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """A folder given as --model was 'no such model file'; --worlds 0,0 counted world 0 twice in
    the means (a fuzz run's findings)."""
    _refused(["simulate", "--scenario", "static", "--controller", "learned", "--model", str(tmp_path)],
             "is a folder, not a learned-DWA model file", capsys)  # fmt: skip
    barn = ["evaluate", "local", "--suite", "barn", "--barn-dir", str(tmp_path), "--worlds", "3,3"]
    _refused([*barn, "--out", str(tmp_path / "o")], "--worlds names a world more than once: 3,3", capsys)


def test_bags_that_cannot_be_written_and_a_bad_sim_speed_are_refused_first(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """An unwritable --bags failed in the first run's task, leaving the --out folder claimed;
    `ros sim --speed -1` waited for a ROS master before refusing it (a fuzz run's findings)."""
    (tmp_path / "file").write_text("x")
    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(tmp_path / "o")]
    _refused([*args, "--bags", str(tmp_path / "file" / "bags")], "cannot write in the folder", capsys)
    assert not (tmp_path / "o").exists()
    _refused(["ros", "sim", "--speed", "-1"], "--speed must be in (0, 100]", capsys)
    # a goal in a wall was refused only once a ROS master was up (a fuzz run's finding)
    wall = tmp_path / "wall.yaml"
    wall.write_text("map: office_open\nstart: [1.0, 1.0, 0]\ngoal: [0.02, 0.02]\n")
    _refused(["ros", "sim", "--scenario", str(wall)], "the goal (0.020, 0.020) lies inside a wall", capsys)
