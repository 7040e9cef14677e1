"""Trials of a suite in lock step: a batch of episodes (`navlearn.sim.episode.Episode`, the one
navigation loop) advanced one control period at a time, the next trial of a task starting in the
place of each episode that ends (so the batch stays full while episodes of different lengths
finish), with the work that every robot does
every cycle done for all of them together: lidar casts, clearances and motion per shared world
(`navlearn.sim.batch`), every DWA-family planner's cycle in one kernel call and the learned
selector's network over all its robots in one call (`navlearn.control.dwa.batch`). The rare work
stays per robot, in each robot's navigator: the global plan and re-plans, costmap marking, the
lidar tracker; so do the movers and the realism profile's drive. Trials of one scenario share
it, its World and its shortest-path length; the planners of one learned model share its network.

Each run's result is exactly `runner.run_trial`'s (tests/evaluation/test_batched.py), so
`runner.run_suite` batches whenever it can: not for runs written to bags or shown live.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import cast

from navlearn.control.base import LocalPlanner
from navlearn.control.dwa.batch import compute_many
from navlearn.control.dwa.planner import DWAPlanner
from navlearn.control.kinematics import RobotProfile, robot_profile
from navlearn.errors import ConfigError, NavlearnError, first_line, interrupted
from navlearn.evaluation.records import RunResult
from navlearn.evaluation.runner import (
    Trial,
    global_planner_of,
    run_label,
    run_trial,
    scenario_for,
    suite_of,
    trial_result,
)
from navlearn.navigation import Step
from navlearn.navigation.navigator import Situation
from navlearn.registry import make_local_planner
from navlearn.sim.batch import cast_scans, clearances, move
from navlearn.sim.episode import Episode, lidar_config
from navlearn.sim.scenarios import Scenario, scenario_digest
from navlearn.sim.world import World


def batches(trials: Sequence[Trial], size: int) -> list[list[Trial]]:
    """The trials in batches of `size`, those of one scenario next to each other (they share it)."""
    if size < 1:
        raise ConfigError(f"--batch must be >= 1, got {size}")
    order = sorted(trials, key=lambda t: (t.suite, t.key))
    return [order[i : i + size] for i in range(0, len(order), size)]


def run_batch_salvaging(
    trials: Sequence[Trial], width: int | None = None, on_result: Callable[[RunResult], None] | None = None
) -> list[RunResult]:
    """`run_batch`, and when one of its runs raises (a user's planner that fails), the runs not
    finished yet again one at a time (`runner.run_trial`: the same results), each passed to
    `on_result`, so that only the runs that raise fail: RunsFailed names them."""
    finished: dict[str, RunResult] = {}

    def keep(result: RunResult) -> None:
        finished[result.id] = result
        if on_result is not None:
            on_result(result)

    try:
        return run_batch(trials, width, keep)
    except Exception as exc:
        if interrupted(exc) or len(trials) == 1 or on_result is None:  # None: the results would be lost
            raise
    failed = []
    for trial in trials:
        if trial.id in finished:
            continue
        try:
            keep(run_trial(trial))
        except Exception as exc:
            if interrupted(exc):
                raise
            failed.append(f"{run_label(trial)}: {type(exc).__name__}: {first_line(exc)}")
    if failed:
        raise RunsFailed(
            f"{len(failed)} of {len(trials)} runs of this task failed (the others are kept): " + "; ".join(failed[:3])
        )
    return [finished[t.id] for t in trials]


class RunsFailed(NavlearnError):
    """Runs of a batch raised; the batch's other runs finished (`run_batch_salvaging`)."""


def run_batch(
    trials: Sequence[Trial], width: int | None = None, on_result: Callable[[RunResult], None] | None = None
) -> list[RunResult]:
    """Run the trials, `width` (default all) in lock step at a time, the next trial taking the
    place of each run that ends (module docstring); their results, in trial order. `on_result` is
    called with each result as its run ends (`runner.RunLog`: kept if a later run fails)."""
    if not trials:
        return []
    width = len(trials) if width is None else width
    if width < 1:
        raise ConfigError(f"--batch must be >= 1, got {width}")
    shared: dict[tuple[str, str, str], tuple[Scenario, float, str]] = {}
    worlds: dict[tuple[object, ...], World] = {}

    def start(trial: Trial) -> Episode:
        where = (trial.suite, trial.key, trial.robot)
        if where not in shared:
            scenario = scenario_for(trial)
            shared[where] = (scenario, suite_of(trial.suite).shortest_length(scenario), scenario_digest(scenario))
        scenario = shared[where][0]
        profile = robot_profile(scenario.robot)
        world_key = (*where, lidar_config(profile, trial.realism))
        episode = Episode(
            scenario,
            _local_planner(trial, profile),
            trial.seed,
            config=trial.config,
            global_planner=global_planner_of(trial),
            realism=trial.realism,
            world=worlds.get(world_key),
            end_rule=suite_of(trial.suite).end_rule(trial.key, scenario),
        )
        worlds.setdefault(world_key, episode.robot.world)
        episode.record.controller = trial.controller  # the registered name, as run_trial's record has it
        return episode

    results: list[RunResult | None] = [None] * len(trials)
    waiting = iter(enumerate(trials))
    active: list[tuple[int, Episode]] = []
    while True:
        while len(active) < width and (entry := next(waiting, None)) is not None:
            active.append((entry[0], start(entry[1])))
        for i, episode in active:
            if episode.done:
                t = trials[i]
                _, shortest, digest = shared[(t.suite, t.key, t.robot)]
                results[i] = result = trial_result(t, suite_of(t.suite), episode.record, shortest, digest)
                if on_result is not None:
                    on_result(result)
        active = [(i, e) for i, e in active if not e.done]
        if not active:
            return cast(list[RunResult], results)
        step_once([e for _, e in active])


_FIRST: dict[tuple[str, str, str, RobotProfile], DWAPlanner] = {}
"""The first DWA-family planner made in this process per controller, model file, trial
fingerprint (the model file's contents, the config) and robot profile (the whole profile: two
robot files of one name are two robots)."""


def _local_planner(trial: Trial, profile: RobotProfile) -> LocalPlanner:
    """A fresh local planner for a trial: `fresh()` of the first one of its controller, model file
    contents and config made in this process, when its class says how (`DWAPlanner.fresh`): a
    learned one then shares that planner's network (stateless), which loads once and lets their
    choices batch together; else the registry's."""
    key = (trial.controller, trial.model, trial.fingerprint, profile)
    if key in _FIRST:
        return _FIRST[key].fresh()
    planner = make_local_planner(trial.controller, profile, trial.config.dwa, trial.model or None)
    if isinstance(planner, DWAPlanner) and "fresh" in type(planner).__dict__:
        _FIRST[key] = planner
    return planner


def step_once(episodes: Sequence[Episode]) -> None:
    """Advance every episode (none done) one cycle, together."""
    robots = [e.robot for e in episodes]
    begun = [e.begin(cast) for e, cast in zip(episodes, cast_scans(robots), strict=True)]
    steps = _steps(episodes, begun)
    clear = clearances(robots)
    moved = move(robots, [step.command for step in steps])
    for episode, step, c, m in zip(episodes, steps, clear, moved, strict=True):
        episode.end(step, c, m)


def _steps(active: Sequence[Episode], begun: Sequence[Situation | Step]) -> list[Step]:
    """Each episode's step of this cycle: the navigator's early exit, or the navigator's finish of
    its local planner's command (the DWA family's computed together)."""
    steps = {i: b for i, b in enumerate(begun) if isinstance(b, Step)}
    situations = {i: b for i, b in enumerate(begun) if isinstance(b, Situation)}
    dwa = {i: e.local for i, e in enumerate(active) if i in situations and isinstance(e.local, DWAPlanner)}
    commands = compute_many(list(dwa.values()), [situations[i].state for i in dwa], [situations[i].scan for i in dwa])
    for (i, situation), command in zip(((i, situations[i]) for i in dwa), commands, strict=True):
        steps[i] = active[i].navigator.finish(situation, command)
    for i, situation in situations.items():
        if i not in dwa:
            command = active[i].local.compute(situation.state, situation.scan)
            steps[i] = active[i].navigator.finish(situation, command)
    return [steps[i] for i in range(len(begun))]
