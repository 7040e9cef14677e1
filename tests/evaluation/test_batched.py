"""Batched evaluation gives exactly the one-at-a-time runner's results."""

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from navlearn.control.base import Command
from navlearn.errors import ConfigError
from navlearn.evaluation.batched import batches, run_batch
from navlearn.evaluation.records import RunResult
from navlearn.evaluation.runner import Trial, build_trials, load_results, run_suite, run_trial
from navlearn.evaluation.suites import Suite, SuiteOptions
from navlearn.maps import GridMap
from navlearn.navigation import NavigatorConfig
from navlearn.parallel import TasksFailed
from navlearn.registry import LOCAL_PLANNERS, SUITES
from navlearn.sim.episode import EpisodeConfig
from navlearn.sim.movers import Door, MoverSet, Pedestrian, SocialForceConfig
from navlearn.sim.realism import realism_profile
from navlearn.sim.scenarios import Scenario


def _walled_corridor() -> np.ndarray:
    """A 6 x 1.5 m corridor at 0.05 m (30 x 120 cells) walled on every side."""
    occ = np.zeros((30, 120), bool)
    occ[0], occ[-1], occ[:, 0], occ[:, -1] = True, True, True, True
    return occ


class EndingsSuite(Suite):
    """Two short scenarios that end badly: a walker who ignores the robot walks into it
    ("walker": a collision), a door that stays shut ("door": a timeout)."""

    name = "endings"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        return [(key, seed + i) for key in ("endings:walker", "endings:door") for i in range(runs)]

    def scenario(self, key: str) -> Scenario:
        occ = _walled_corridor()
        if key == "endings:walker":
            walker = Pedestrian(((3.0, 0.75), (0.3, 0.75)), speed=1.0)
            movers = MoverSet((walker,), social=SocialForceConfig(react_to_robot=False))
        else:
            occ[:, 60] = True
            occ[8:22, 60] = False
            movers = MoverSet(doors=(Door(3.025, 0.75, heading=np.pi / 2, width=0.7, thickness=0.05, opens_at=1e3),))
        grid = GridMap.from_occupancy(occ, 0.05)
        return Scenario(key, grid, (1.0, 0.75, 0.0), (5.0, 0.75), time_limit=6.0, movers=movers)


@pytest.fixture
def endings_suite() -> Iterator[None]:
    SUITES.register("endings", EndingsSuite)
    yield
    SUITES.unregister("endings")


def _comparable(result: RunResult) -> dict[str, Any]:
    """Every field of a result but the global planner's wall time."""
    row = result.to_dict()
    assert row.pop("global_plan_ms") is not None or result.global_plans == 0
    return row


def _mixed_trials(barn: Path) -> list[Trial]:
    """Several suites, the DWA and the learned planners (the crowd one too), movers with the lidar
    tracker, the realistic profile, another robot than the scenario's, a collision and a timeout."""
    tracked = EpisodeConfig(NavigatorConfig(movers="lidar"))
    realistic = realism_profile("realistic")
    return [
        *build_trials("barn", ["dwa", "bc", "ppo"], 2, 0, barn_dir=barn, worlds=[3]),
        *build_trials("random", ["dwa", "ppo"], 2, 3),
        *build_trials("random", ["bc"], 1, 0, realism=realistic),
        *build_trials("static", ["dwa", "ppo"], 1, 0, realism=realistic),
        *build_trials("dynamic", ["dwa_dynamic", "bc", "ppo_crowd"], 1, 2, config=tracked),
        *build_trials("static", ["dwa", "bc"], 1, 0, robot="jackal_fast"),
        *build_trials("endings", ["dwa", "ppo"], 1, 0),
    ]


def test_batched_results_are_the_one_at_a_time_results(endings_suite: None, external_data: Path) -> None:
    trials = _mixed_trials(external_data / "barn")
    alone = [run_trial(t) for t in trials]
    together = run_batch(trials)
    refilled = run_batch(trials, width=3)  # three at a time, the next trial in each freed place
    assert {r.outcome.value for r in alone} == {"success", "collision", "timeout"}
    assert any(r.mover_collision for r in alone) and any(r.realism == "realistic" for r in alone)
    assert all((r.score is not None) == (r.suite == "barn") for r in alone)  # BARN's score is BARN's only
    assert [r.id for r in together] == [r.id for r in refilled] == [t.id for t in trials]
    for a, b, c in zip(alone, together, refilled, strict=True):
        assert _comparable(a) == _comparable(b) == _comparable(c), a.id


def test_run_suite_batches_and_resumes_to_the_same_rows(tmp_path: Path) -> None:
    trials = build_trials("random", ["dwa", "bc"], 3, 0)
    one = run_suite(trials, tmp_path / "one", progress=False, batch=1)
    run_suite(trials[:2], tmp_path / "many", progress=False, batch=4)  # an interrupted suite
    many = run_suite(trials, tmp_path / "many", workers=2, progress=False, batch=4)
    assert [_comparable(r) for r in one] == [_comparable(r) for r in many]
    assert len((tmp_path / "many" / "runs.jsonl").read_text().splitlines()) == len(trials)


def test_batches_keep_a_scenario_together_and_reject_a_bad_size(tmp_path: Path) -> None:
    trials = build_trials("random", ["dwa", "bc", "ppo"], 4, 0)
    split = batches(trials, 3)
    assert [len(b) for b in split] == [3, 3, 3, 3] and all(len({t.key for t in b}) == 1 for b in split)
    assert sorted(t.id for b in split for t in b) == sorted(t.id for t in trials)
    with pytest.raises(ConfigError, match="--batch must be >= 1"):
        batches(trials, 0)
    with pytest.raises(ConfigError, match="--batch must be >= 1"):
        run_suite(trials, tmp_path, batch=0)
    with pytest.raises(ConfigError, match="--batch must be >= 1"):
        run_batch(trials, width=0)


def test_a_shared_world_must_be_the_scenarios(endings_suite: None) -> None:
    from navlearn.errors import InputError
    from navlearn.sim.episode import SimulatedRobot

    suite = EndingsSuite()
    walker, door = suite.scenario("endings:walker"), suite.scenario("endings:door")
    robot = SimulatedRobot(walker)
    with pytest.raises(InputError, match="a shared World must be of its grid"):
        SimulatedRobot(door, world=robot.world)
    with pytest.raises(InputError, match="casts its own scans"):
        robot.scan(np.zeros(robot.world.lidar.config.beams))
    with pytest.raises(InputError, match="batched caller's motion"):
        robot.step([0.0, 0.0], (robot.pose, robot.velocity, False))


class LengthsSuite(Suite):
    """A 1 s and a 10 s scenario in an empty corridor: the short runs end (timeouts) long before
    the long ones."""

    name = "lengths"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        return [(key, seed + i) for key in ("lengths:long", "lengths:short") for i in range(runs)]

    def scenario(self, key: str) -> Scenario:
        occ = _walled_corridor()
        limit = 1.0 if key == "lengths:short" else 10.0
        return Scenario(key, GridMap.from_occupancy(occ, 0.05), (1.0, 0.75, 0.0), (5.0, 0.75), time_limit=limit)


class Stops:
    """A local planner that stands still and raises `error` at its cycle `fail_at` (3 s into a run;
    0: never)."""

    error: type[BaseException] = RuntimeError
    fail_at = 30

    def __init__(self) -> None:
        self.cycles = 0

    def set_plan(self, path: np.ndarray, goal_xy: np.ndarray) -> None:
        pass

    def goal_reached(self, state: object) -> bool:
        return False

    def compute(self, state: object, scan: object) -> Command:
        self.cycles += 1
        if self.cycles == self.fail_at:
            raise self.error("stopped 3 s into the run")
        return Command(0.0, 0.0)


@pytest.fixture
def lengths_suite() -> Iterator[None]:
    SUITES.register("lengths", LengthsSuite)
    LOCAL_PLANNERS.register("stops", lambda profile, config=None, model=None: Stops())
    yield
    SUITES.unregister("lengths")
    LOCAL_PLANNERS.unregister("stops")


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_a_batch_stopped_under_way_keeps_its_finished_runs(
    lengths_suite: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, error: type[BaseException]
) -> None:
    """The short runs end before the long run of `stops` raises (a bug, or Ctrl-C): all four
    runs are one task in lock step, and the two finished ones are in runs.jsonl; after a bug the
    task runs the unfinished ones again one at a time, so only the run that raises is missing
    (and named); the next call keeps them and runs what is missing."""
    monkeypatch.setattr(Stops, "error", error)
    trials = build_trials("lengths", ["dwa", "stops"], 1, 0)
    with pytest.raises(TasksFailed if error is RuntimeError else KeyboardInterrupt) as info:
        run_suite(trials, tmp_path, progress=False, batch=4)
    kept = load_results(tmp_path / "runs.jsonl")
    if error is RuntimeError:
        assert "1 of 4 runs of this task failed (the others are kept): run stops key lengths:long" in str(info.value)
        assert sorted(kept) == sorted(t.id for t in trials if (t.key, t.planners) != ("lengths:long", "stops"))
    else:
        assert sorted(kept) == sorted(t.id for t in trials if t.key == "lengths:short")
    assert {r.outcome.value for r in kept.values()} == {"timeout"}
    monkeypatch.setattr(Stops, "fail_at", 0)
    results = run_suite(trials, tmp_path, progress=False, batch=4)
    assert [r.id for r in results] == [t.id for t in trials]
    assert [r for r in results if r.id in kept] == list(kept.values())


def test_two_robots_of_one_name_in_one_batch_drive_as_themselves(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """Robots were batched by profile name: a second robot file of the same name (a/bot.yaml,
    b/bot.yaml) moved with the first one's limits and its DWA; each now drives as with --batch 1."""
    from navlearn.cli.main import main

    scenarios = []
    for folder, robot in (
        ("a", "radius: 0.105\nv_max: 0.22\nw_max: 2.84\n"),
        ("b", "radius: 0.2\nv_max: 0.5\nw_max: 1.5\n"),
    ):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "bot.yaml").write_text(robot + "acc_v: 2.5\nacc_w: 3.2\n")
        scenario = tmp_path / folder / "s.yaml"
        scenario.write_text(
            f"name: {folder}\nmap: office_open\nstart: [5.675, 8.925, -0.1974]\ngoal: [3.325, 6.725]\nrobot: bot.yaml\n"
        )
        scenarios.append(str(scenario))
    times = {}
    for batch in ("16", "1"):
        out = tmp_path / f"out{batch}"
        argv = ["evaluate", "local", "--suite", "scenarios", "--scenarios", *scenarios, "--runs", "1", "--batch", batch]
        assert main([*argv, "--out", str(out)]) == 0
        times[batch] = {r["scenario"]: r["time_s"] for r in json.loads((out / "runs.json").read_text())}
    capsys.readouterr()
    assert times["16"] == times["1"] and times["1"]["a"] != times["1"]["b"]
