"""The Jackal at its real speed limits (`jackal_fast`) and `--robot`, which drives any suite with
another robot profile (issue 14 item 7)."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.control.dwa import DWAConfig, DWAPlanner
from navlearn.control.kinematics import JACKAL, JACKAL_FAST, TURTLEBOT3_BURGER, robot_profile
from navlearn.errors import ConfigError
from navlearn.evaluation.runner import build_trials, run_trial, scenario_for
from navlearn.sim.episode import SimulatedRobot
from navlearn.sim.realism import realism_profile
from navlearn.sim.scenarios import load_scenario


def test_the_fast_jackal_is_the_jackal_with_its_controller_speed_limits():
    fast = robot_profile("jackal_fast")
    assert (fast.v_max, fast.w_max) == (2.0, 4.0)
    assert (fast.radius, fast.acc_v, fast.acc_w) == (JACKAL.radius, JACKAL.acc_v, JACKAL.acc_w)
    assert fast.platform == JACKAL.platform == "jackal" and TURTLEBOT3_BURGER.platform == "turtlebot3_burger"


def test_a_profile_takes_the_realism_settings_of_its_platform():
    realistic, scenario = realism_profile("realistic"), load_scenario("static")
    robots = {
        name: SimulatedRobot(replace(scenario, robot=name), 0, realism=realistic)
        for name in ("jackal", "jackal_fast", "turtlebot3_burger")
    }
    lidar = {name: r.world.lidar.config for name, r in robots.items()}
    assert lidar["jackal_fast"] == lidar["jackal"] != lidar["turtlebot3_burger"]
    assert robots["jackal_fast"].drive.robot == realistic.robot("jackal")


def test_the_lookahead_grows_with_the_top_speed_and_keeps_the_slow_robots_at_its_floor():
    cfg = DWAConfig()
    assert DWAPlanner(TURTLEBOT3_BURGER, cfg).lookahead == DWAPlanner(JACKAL, cfg).lookahead == cfg.lookahead
    assert DWAPlanner(JACKAL_FAST, cfg).lookahead == pytest.approx(cfg.lookahead_time * 2.0)
    assert DWAPlanner(JACKAL_FAST, DWAConfig(lookahead_time=0.0)).lookahead == cfg.lookahead
    with pytest.raises(ConfigError, match="lookahead_time"):
        DWAConfig(lookahead_time=-1.0)


def test_the_override_drives_the_other_robot_and_is_part_of_the_run_id():
    slow, fast = (build_trials("static", ["dwa"], runs=1, robot=r)[0] for r in ("", "jackal_fast"))
    assert scenario_for(slow).robot == "turtlebot3_burger" and scenario_for(fast).robot == "jackal_fast"
    assert slow.fingerprint != fast.fingerprint and slow.key == fast.key
    results = {t.robot: run_trial(t) for t in (slow, fast)}
    assert results["jackal_fast"].robot == "jackal_fast" and results[""].robot == ""
    v_slow, v_fast = (np.asarray(r.trajectory["velocities"])[:, 0].max() for r in results.values())
    assert v_slow <= TURTLEBOT3_BURGER.v_max + 1e-9 < JACKAL.v_max < v_fast <= JACKAL_FAST.v_max + 1e-9
    with pytest.raises(ConfigError, match="unknown robot profile 'jackal_turbo'"):
        build_trials("static", ["dwa"], runs=1, robot="jackal_turbo")


def test_cli_robot_option(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    assert main(["simulate", "--scenario", "static", "--robot", "jackal_fast", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["avg_speed_mps"] > JACKAL.v_max
    assert main(["evaluate", "local", "--suite", "static", "--robot", "nope", "--out", str(tmp_path)]) == 2
    assert "unknown robot profile 'nope'" in capsys.readouterr().err  # a name, or a YAML file of its fields


def test_simulate_says_why_there_is_no_path_and_names_the_global_planner(capsys):  # type: ignore[no-untyped-def]
    from navlearn.cli.main import main

    args = ["simulate", "--scenario", "obstacle", "--robot", "jackal"]
    assert main(args) == 1  # the Jackal fits no passage of the obstacle scenario
    assert capsys.readouterr().out.strip().endswith("NO_PATH: the goal is not reachable from the start")
    assert main([*args, "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["global_planner"] == "astar" and "not reachable" in summary["no_path_reason"]


@pytest.mark.parametrize("suite_name", ["random", "maps", "crowd"])
def test_sampling_suites_sample_start_and_goal_for_the_robot_driven(suite_name: str) -> None:
    """--robot on a suite that samples start and goal samples them for that robot (room for its
    radius): they were the Burger's, so a bigger robot often started where it had no path."""
    from navlearn.evaluation.runner import suite_of
    from navlearn.evaluation.suites import SuiteOptions
    from navlearn.maps import Costmap

    suite = suite_of(suite_name)
    options = SuiteOptions(maps=("turtlebot3_world",)) if suite_name == "maps" else SuiteOptions()
    keys = [key for key, _ in suite.keys(6, 0, options)]
    for key in keys:
        scenario = suite.scenario_for(key, "jackal")
        assert scenario.robot == "jackal"
        costmap = Costmap.from_grid(scenario.grid, robot_radius=0.25 + 0.05)
        for point in (scenario.start[:2], scenario.goal):
            (cell,), _ = costmap.world_to_cell([point])
            assert costmap.data[cell[0], cell[1]] < 128
    burger = [suite.scenario(key).start for key in keys]
    assert burger != [suite.scenario_for(key, "jackal").start for key in keys]  # another sample for the Jackal


def test_a_robot_the_suite_cannot_drive_is_refused_before_any_run(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """A realism profile that does not describe the --robot, and a map without room for it (room
    for the Burger: the check sampled for the Burger), failed every run after the folder was taken."""
    from navlearn.cli.main import main
    from navlearn.maps import GridMap
    from navlearn.maps.io import write_map_server

    robot = tmp_path / "my_robot.yaml"
    robot.write_text("radius: 0.12\nv_max: 0.22\nw_max: 2.84\nacc_v: 2.5\nacc_w: 3.2\n")
    args = ["evaluate", "local", "--suite", "static", "--runs", "2", "--robot", str(robot), "--realism", "realistic"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 2
    assert "not the robot platform 'my_robot'" in capsys.readouterr().err and not (tmp_path / "a").exists()
    scenario = tmp_path / "own.yaml"  # a scenario file's own robot, the same
    scenario.write_text(
        "map: office_open\nstart: [5.675, 8.925, -0.1974]\ngoal: [3.325, 6.725]\nrobot: my_robot.yaml\n"
    )
    args = ["evaluate", "local", "--suite", "scenarios", "--scenarios", str(scenario), "--realism", "realistic"]
    assert main([*args, "--runs", "2", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "own.yaml: realism profile 'realistic'" in err and not (tmp_path / "c").exists()
    data = np.full((24, 120), 100, np.int8)
    data[2:18, 2:118] = 0  # a corridor 0.8 m wide, 5.8 m long: room for the Burger, not the Jackal
    narrow = write_map_server(GridMap(data, 0.05), tmp_path / "narrow.yaml")
    args = ["evaluate", "local", "--suite", "maps", "--maps", str(narrow), "--runs", "2", "--robot", "jackal"]
    assert main([*args, "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "no room for a 0.25 m robot" in err and "runs failed" not in err and not (tmp_path / "b").exists()
