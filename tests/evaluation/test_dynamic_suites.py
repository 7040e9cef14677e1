"""The suites with movers, realism in the runner's fingerprint and outputs, the people metrics,
and the Gymnasium env with movers under the realistic profile."""

import json
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from navlearn.cli.main import main
from navlearn.errors import ConfigError
from navlearn.evaluation.metrics import personal_space_intrusion
from navlearn.evaluation.runner import build_trials, fingerprint, run_trial, scenario_for
from navlearn.evaluation.suites import DISTRACTED_FRACTION, LATE_NOTICE_M
from navlearn.sim.crowds import with_walkers
from navlearn.sim.env import DWASelectEnv
from navlearn.sim.episode import EpisodeConfig
from navlearn.sim.realism import IDEAL, realism_profile
from navlearn.sim.scenarios import load_scenario

BARN = Path(__file__).parents[1] / "data" / "external" / "barn"


def test_dynamic_and_crowd_suites_are_seeded_and_paired():
    trials = build_trials("dynamic", ["dwa", "teacher"], runs=2, seed=5)
    keys = [(t.key, t.seed) for t in trials if t.controller == "dwa"]
    assert keys == [(t.key, t.seed) for t in trials if t.controller == "teacher"]
    assert keys == [
        ("dynamic:static:5", 5),
        ("dynamic:static:6", 6),
        ("dynamic:obstacle:5", 5),
        ("dynamic:obstacle:6", 6),
    ]
    scenario = scenario_for(trials[0])
    assert len(scenario.movers.pedestrians) == 2 + 5 % 7 and scenario_for(trials[0]).movers == scenario.movers
    crowd = build_trials("crowd", ["dwa"], runs=2, seed=0)
    assert [t.key for t in crowd] == ["crowd:office:0", "crowd:hall:1"]
    assert 10 <= len(scenario_for(crowd[0]).movers.pedestrians) <= 30


def test_barn_dynamic_has_movers_and_barn_scores():
    trials = build_trials("barn_dynamic", ["dwa"], runs=1, seed=3, barn_dir=BARN, worlds=[3])
    assert [t.key for t in trials] == [f"barn_dynamic:{BARN / 'grid_files' / 'grid_3.npy'}:3"]
    scenario = scenario_for(trials[0])
    assert scenario.robot == "jackal" and scenario.movers.carts and not scenario.movers.social.react_to_robot
    result = run_trial(trials[0])
    assert result.barn_success is not None and (result.score > 0) == result.barn_success


def test_the_walkers_mode_switches_whether_the_people_give_way():
    for suite, default in (("dynamic", True), ("crowd", True)):
        own, other = (build_trials(suite, ["dwa"], runs=1, walkers=w)[0] for w in ("", "ignore"))
        assert build_trials(suite, ["dwa"], runs=1, walkers="yield")[0].key == own.key  # the suite's own: no suffix
        assert other.key == f"{own.key}:ignore"
        mine, theirs = scenario_for(own).movers, scenario_for(other).movers
        assert mine.social.react_to_robot is default and theirs.social.react_to_robot is False
        assert [p.route for p in mine.pedestrians] == [p.route for p in theirs.pedestrians]  # the same people
    late = build_trials("crowd", ["dwa"], runs=1, walkers="late")[0]
    assert late.key == f"{own.key}:late"
    social = scenario_for(late).movers.social
    assert social.react_to_robot and social.notice_distance == LATE_NOTICE_M == 1.2
    assert [p.route for p in scenario_for(late).movers.pedestrians] == [p.route for p in mine.pedestrians]
    mixed = build_trials("crowd", ["dwa"], runs=1, walkers="mixed")[0]
    assert mixed.key == f"{own.key}:mixed"
    people = scenario_for(mixed).movers.pedestrians
    assert scenario_for(mixed).movers.social == mine.social  # the others give way as the suite's own
    assert sum(p.distracted for p in people) == round(DISTRACTED_FRACTION * len(people)) > 0
    assert [p.route for p in people] == [p.route for p in mine.pedestrians]
    barn = build_trials("barn_dynamic", ["dwa"], runs=1, barn_dir=BARN, worlds=[3], walkers="yield")[0]
    assert barn.key.endswith(":0:yield") and scenario_for(barn).movers.social.react_to_robot
    assert run_trial(barn).barn_success is not None  # scored against the world's own reference
    with pytest.raises(ConfigError, match="--walkers must be one of"):
        build_trials("dynamic", ["dwa"], runs=1, walkers="dance")


def test_realism_is_in_the_fingerprint_and_beside_the_runs(tmp_path: Path, capsys):
    config = EpisodeConfig()
    assert fingerprint("", "", config, IDEAL) == fingerprint("", "", config)  # old runs keep their ids
    assert fingerprint("", "", config, realism_profile("realistic")) != fingerprint("", "", config)
    out = tmp_path / "eval"
    args = ["--suite", "dynamic", "--runs", "1", "--realism", "realistic", "--out", str(out), "--json"]
    code = main(["evaluate", "local", *args])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)["controllers"]["dwa"]
    assert summary["runs"] == 2 and summary["command_rmse_v"] > 0 and summary["min_people_distance_m"] is not None
    rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert {r["realism"] for r in rows} == {"realistic"} and all(r["intrusion_s"] is not None for r in rows)
    assert "latency: 0.05" in (out / "realism.yaml").read_text()


@pytest.mark.parametrize(
    ("realism", "needle"),
    [("gazebo", "unknown realism profile 'gazebo'"), ("missing.yaml", "missing.yaml: no such file")],
)
def test_bad_realism_is_one_line_and_exit_2(realism: str, needle: str, capsys):
    assert main(["simulate", "--scenario", "static", "--realism", realism]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_personal_space_intrusion_counts_cycles_under_half_a_metre():
    assert personal_space_intrusion([1.0, 0.49, 0.2, 0.5, -0.1], 0.1) == pytest.approx(0.3)


def test_env_with_walkers_under_realism_passes_check_env(tmp_path: Path):
    scenario = with_walkers(load_scenario("static"), 3, np.random.default_rng(0))
    env = DWASelectEnv(scenario=scenario, realism="realistic")
    check_env(env, skip_render_check=True)
    env.reset(seed=1)
    assert env.sim is not None
    robot = env.sim.robot
    start = robot.movers.pos.copy()
    _, _, _, _, info = env.step(np.int64(0))
    assert "mover_collision" in info and not np.array_equal(robot.movers.pos, start)
    random_env = DWASelectEnv(walkers=(2, 4), scenario_seeds=(0, 100))
    random_env.reset(seed=0)
    assert random_env.sim is not None and 2 <= len(random_env.sim.robot.scenario.movers.pedestrians) <= 4


def test_a_planner_that_reads_movers_is_warned_of_when_the_loop_tells_it_of_none(capsys):  # type: ignore[no-untyped-def]
    args = ["simulate", "--scenario", "static", "--controller", "dwa_dynamic", "--json"]
    assert main(args) == 0
    assert "warning: dwa_dynamic reads moving obstacles, but --movers is off: it sees none" in capsys.readouterr().err
    assert main([*args, "--movers", "lidar"]) == 0
    assert "warning" not in capsys.readouterr().err
