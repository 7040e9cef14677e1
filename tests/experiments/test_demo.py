"""The demo's exit status: what counts as a broken stack behind A* (`demo.astar_runs_ok`)."""

import dataclasses

import pytest

from navlearn.evaluation.records import Outcome, RunResult
from navlearn.experiments import demo
from navlearn.experiments.demo import astar_runs_ok


def _run(planners: str, outcome: Outcome, global_planner: str = "astar") -> RunResult:
    """A run with only what the rule reads set (the metrics zero)."""
    numbers = {
        f.name: 0
        for f in dataclasses.fields(RunResult)
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    }
    named = dict(id="r", suite="obstacle", key="obstacle", scenario="obstacle", controller=planners, planners=planners)
    return RunResult(**(numbers | named | dict(outcome=outcome)), global_planner=global_planner)


def test_a_timeout_behind_astar_is_an_outcome_not_a_failure():
    runs = [_run("dwa", Outcome.SUCCESS)] * 9 + [_run("dwa", Outcome.TIMEOUT)]
    assert astar_runs_ok(runs)
    assert astar_runs_ok([_run("ppo", Outcome.SUCCESS), _run("ppo", Outcome.TIMEOUT)])  # half arrive


def test_a_collision_or_no_path_behind_astar_or_a_planner_that_mostly_fails_is():
    assert not astar_runs_ok([_run("dwa", Outcome.SUCCESS)] * 9 + [_run("dwa", Outcome.COLLISION)])
    assert not astar_runs_ok([_run("dwa", Outcome.SUCCESS), _run("dwa", Outcome.NO_PATH)])
    mostly_fails = [_run("bc", Outcome.SUCCESS)] + [_run("bc", Outcome.TIMEOUT)] * 2
    assert not astar_runs_ok([_run("dwa", Outcome.SUCCESS), *mostly_fails])


def test_runs_behind_the_neural_planner_are_reported_not_judged():
    behind_neural = [_run("neural_fallback+dwa", o, "neural_fallback") for o in (Outcome.TIMEOUT, Outcome.COLLISION)]
    assert astar_runs_ok([_run("dwa", Outcome.SUCCESS), *behind_neural])


def test_an_out_that_is_a_file_fails_before_any_work(tmp_path):  # type: ignore[no-untyped-def]
    from navlearn.experiments.demo import run_demo

    taken = tmp_path / "report"
    taken.write_text("")
    with pytest.raises(FileExistsError):
        run_demo(taken)


def test_the_demo_refuses_another_commands_folder_and_others_refuse_its_own(tmp_path):  # type: ignore[no-untyped-def]
    """`demo --out` of an evaluate local run overwrote its summary.json, and `data global --out`
    of a demo folder wrote into it (a fuzz run's findings)."""
    from navlearn.errors import InputError
    from navlearn.paths import check_folder

    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "runs.jsonl").write_text("")
    with pytest.raises(InputError, match="holds a `navlearn evaluate local` run"):
        demo.run_demo(tmp_path / "eval")
    (tmp_path / "old_demo").mkdir()
    (tmp_path / "old_demo" / "report.html").write_text("<html>")  # a demo's of before the marker
    with pytest.raises(InputError, match="holds a `navlearn demo` run"):
        check_folder(tmp_path / "old_demo", "data global")
