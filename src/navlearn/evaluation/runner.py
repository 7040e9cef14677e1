"""Paired trials of an evaluation suite, run and resumed.

A suite (`navlearn.evaluation.suites`, resolved by name through `navlearn.registry.SUITES`) is a
list of trials (suite, scenario key, seed, global planner, local planner); every combination of
planners gets the same scenario keys and seeds (paired trials: same maps, starts, goals,
obstacles and lidar noise).

Runs go over an executor (`navlearn.parallel`: `workers` local processes by default, or a Ray
cluster) with one progress bar. Each finished run is appended to `runs.jsonl` in the output
folder at once (`RunLog`; by the local process that ran it, so a batch under way when the suite
is interrupted or fails keeps its finished runs; a Ray cluster's runs when their task ends), so
an interrupted suite resumes from what was written (a torn line is ignored and re-run); once all
have run, the file is rewritten in trial order, so it never depends on the order the runs
finished in. A run that raises is named (planners, key, seed) in the `TasksFailed`
raised after the others have run and been written. A run's id holds a fingerprint of everything else that
changes it (the model files' contents, the navlearn version), so a folder never reports one
model's runs as another's; a realism profile other than ideal is part of it too. With `bag_dir`,
every run is also written there as a ROS 2 bag (`navlearn.ros.bag`), one folder per run named
after the run (planners, key, seed). With `live` (a `navlearn.ros.live.LiveView`), the runs go one
at a time in this process, each streamed to it.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import shutil
import sys
from collections.abc import Callable, Iterable, Sequence
from contextlib import closing
from dataclasses import dataclass, field, fields
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from navlearn import __version__, inputs
from navlearn.atomic import append_line, write_text
from navlearn.config import to_dict
from navlearn.control.kinematics import robot_profile
from navlearn.errors import ConfigError, InputError
from navlearn.evaluation.metrics import episode_summary, spl
from navlearn.evaluation.records import Outcome, RunResult
from navlearn.evaluation.suites import Suite, SuiteOptions
from navlearn.parallel import Executor, LocalExecutor
from navlearn.planning.base import GlobalPlanner
from navlearn.registry import SUITES, is_model_file, make_global_planner
from navlearn.sim.episode import EpisodeConfig, EpisodeRecord, run_episode
from navlearn.sim.realism import IDEAL, RealismConfig
from navlearn.sim.scenarios import Scenario, scenario_digest

if TYPE_CHECKING:
    from navlearn.ros.live import LiveView

DEFAULT_GLOBAL = "astar"
MAX_RUNS = 100_000
"""Most runs per scenario, world or map of a suite (--runs)."""


@dataclass(frozen=True)
class Trial:
    """One run: `key` names the scenario ("static", "random:open:7", "maps:<path>:3",
    "barn:<grid file>"), `seed` drives the lidar noise."""

    suite: str
    key: str
    seed: int
    controller: str
    model: str = ""
    """Model file of the local planner ("" for its shipped model)."""
    global_planner: str = DEFAULT_GLOBAL
    global_model: str = ""
    """Model file of the global planner ("" for its shipped model)."""
    config: EpisodeConfig = field(default_factory=EpisodeConfig)
    """The navigation loop's and the DWA's settings."""
    realism: RealismConfig = IDEAL
    """The realism profile the world is simulated under."""
    fingerprint: str = ""
    """Digest of what else changes the run (model file contents, the config, navlearn version)."""
    robot: str = ""
    """Robot profile driven instead of the scenario's ("" keeps the scenario's)."""
    global_max_window: int = 0
    """Largest window side of a neural global planner [coarse cells] (0 for the planner's default)."""

    @property
    def planners(self) -> str:
        """The combination's name: the local planner, prefixed "GLOBAL+" unless the global
        planner is A*."""
        if self.global_planner == DEFAULT_GLOBAL:
            return self.controller
        return f"{self.global_planner}+{self.controller}"

    @property
    def name(self) -> str:
        """Readable name of the run: planners, scenario key and seed."""
        return f"{self.planners}|{self.key}|{self.seed}"

    @property
    def id(self) -> str:
        """Unique id of the run: its name and its fingerprint."""
        return f"{self.name}|{self.fingerprint}"


def file_digest(path: str) -> str:
    """SHA-256 (16 hex digits) of a file's contents; "" for no file."""
    if not path:
        return ""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()[:16]


RESULTS_FORMAT = 4
"""What a run's metrics mean, part of its id: raised when a definition changes, so that a resumed
folder runs again what an older definition measured (2: BARN runs end at 1 m from the goal, SPL's
shortest path is pulled taut, the score is BARN's only; 3: a BARN run ends as its run.py ends it in
the episode itself, its counts stopping there too, its 100 s counted from the robot's first 0.1 m;
BARN's SPL is to the 1 m success circle; 4: clearance is the exact distance to the nearest occupied
square, the final state counts in the minimum clearance and distance to people, SPL's shortest path
is the true world's, a run whose planner only ever stopped has no motion metrics, the fallback's
share counts the plans it answered, not its failed calls). A run whose key makes another scenario
than it ran (the random suite's maps since their own seed stream, an edited map file) is run again
by its `scenario_sha` instead."""


def fingerprint(
    model: str,
    global_model: str,
    config: EpisodeConfig,
    realism: RealismConfig = IDEAL,
    robot: str = "",
    global_max_window: int = 0,
) -> str:
    """Digest of the model files' contents, the config, the realism profile, the robot override and
    the global planner's largest window (each unless the default, so that the runs before them keep
    their ids), the navlearn version and RESULTS_FORMAT (part of a run's id)."""
    parts = [file_digest(model), file_digest(global_model), to_dict(config), __version__, RESULTS_FORMAT]
    if not realism.ideal:
        parts.append(to_dict(realism))
    if robot:  # 2: the suites that sample start and goal sample them for this robot (not the Burger)
        parts.append({"robot": to_dict(robot_profile(robot)), "robot_format": 2})
    if global_max_window:
        parts.append({"global_max_window": global_max_window})
    text = json.dumps(parts, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def suite_of(name: str) -> Suite:
    """The registered suite of `name`."""
    suite: Suite = SUITES.entry(name).load()()
    return suite


def build_trials(
    suite: str,
    controllers: Sequence[str],
    runs: int,
    seed: int = 0,
    maps: Sequence[str] = (),
    barn_dir: str | Path | None = None,
    worlds: Sequence[int] | None = None,
    models: dict[str, str] | None = None,
    global_planners: Sequence[str] = (DEFAULT_GLOBAL,),
    global_models: dict[str, str] | None = None,
    config: EpisodeConfig | None = None,
    realism: RealismConfig | None = None,
    robot: str = "",
    walkers: str = "",
    global_max_windows: dict[str, int] | None = None,
    scenarios: Sequence[str] = (),
) -> list[Trial]:
    """The paired trials of a suite: every global planner with every local planner (controller);
    `models` and `global_models` map a planner name to its model file, `global_max_windows` a
    neural global planner's name to its largest window side [coarse cells]; `config` the episodes';
    `realism` the realism profile (default ideal); `robot` a robot profile driven instead of each
    scenario's ("" keeps them); `walkers` "yield", "ignore", "late" or "mixed" for the pedestrians of the
    people's suites ("" the suite's own; `navlearn.evaluation.suites.WALKER_MODES`); `scenarios`
    the scenarios suite's files."""
    if not 1 <= runs <= MAX_RUNS:
        raise ConfigError(f"--runs must be 1..{MAX_RUNS}, got {runs}")  # every trial is made up front
    realism = realism or IDEAL
    if robot:  # fail early, naming the known profiles, or what the realism profile lacks for the robot
        realism.robot(robot_profile(robot).platform)
    keyed = suite_of(suite).keys(runs, seed, SuiteOptions(maps, barn_dir, worlds, walkers, scenarios, robot, realism))
    models, global_models, config = models or {}, global_models or {}, config or EpisodeConfig()
    global_max_windows = global_max_windows or {}
    trials = []
    for g in global_planners:
        for c in controllers:
            model, global_model, side = models.get(c, ""), global_models.get(g, ""), global_max_windows.get(g, 0)
            # a model file named as the planner is its model (before --model, as the registry has
            # it): its contents go into the run's id
            local_file = c if is_model_file(c) else model
            global_file = g if is_model_file(g) else global_model
            print_ = fingerprint(local_file, global_file, config, realism, robot, side)
            trials += [
                Trial(suite, key, s, c, model, g, global_model, config, realism, print_, robot, side)
                for key, s in keyed
            ]
    return trials


def global_planner_of(trial: Trial) -> GlobalPlanner:
    """The global planner a trial runs: its registered name or model file, its model file, its
    largest window side."""
    return make_global_planner(trial.global_planner, trial.global_model or None, False, trial.global_max_window or None)


def scenario_for(trial: Trial) -> Scenario:
    """The scenario a trial's key names, for the trial's robot when it overrides the scenario's
    (`Suite.scenario_for`)."""
    suite = suite_of(trial.suite)
    return suite.scenario_for(trial.key, trial.robot) if trial.robot else suite.scenario(trial.key)


def run_trial(trial: Trial, bag_dir: Path | None = None, live: LiveView | None = None) -> RunResult:
    """Run one trial: its episode metrics, the suite's scores and the trajectory arrays (and its
    ROS 2 bag in `bag_dir`; streamed to `live`)."""
    suite = suite_of(trial.suite)
    scenario = scenario_for(trial)
    hooks = live.episode_hooks({"controller": trial.planners, "seed": trial.seed, "key": trial.key}) if live else {}
    record = run_episode(
        scenario,
        controller=trial.controller,
        seed=trial.seed,
        model=trial.model or None,
        keep_scans=bag_dir is not None,
        global_planner=global_planner_of(trial),
        config=trial.config,
        realism=trial.realism,
        end_rule=suite.end_rule(trial.key, scenario),  # the bag and the live view end where the suite does
        **hooks,
    )
    if live:
        live.show_end(record)
    result = trial_result(trial, suite, record, suite.shortest_length(scenario), scenario_digest(scenario))
    if bag_dir is not None:
        from navlearn.ros.bag import write_episode_bag

        # named by the run's id: a run of other options (realism, models, config) gets its own bag
        bag = Path(bag_dir) / re.sub(r"[^A-Za-z0-9_.=+-]+", "_", trial.id)
        shutil.rmtree(bag, ignore_errors=True)  # left by an interrupted run of this trial
        result.bag = str(write_episode_bag(bag, record, scenario))
    return result


def trial_result(trial: Trial, suite: Suite, record: EpisodeRecord, shortest: float, scenario_sha: str) -> RunResult:
    """A trial's result from its episode record, as its suite ended it (`Suite.end_rule`): metrics,
    the suite's scores, trajectory arrays; `shortest` is the suite's `shortest_length` [m],
    `scenario_sha` the scenario's `scenario_digest`."""
    summary = episode_summary(record)
    poses, velocities, _ = record.trajectory()
    scores = suite.score(trial.key, record, summary)
    return RunResult(
        **{f.name: getattr(trial, f.name) for f in fields(trial) if f.name not in ("config", "realism")},
        realism=trial.realism.name,
        id=trial.id,
        planners=trial.planners,
        **{k: v for k, v in summary.items() if k not in ("controller", "seed", "outcome")},
        outcome=Outcome(record.outcome),
        shortest_length_m=round(shortest, 4),
        spl=spl(record.outcome == "success", shortest, summary["path_length_m"]),
        shield_acts=record.shield_acts,
        global_plan_ms=record.global_plan_ms,
        global_plans=record.global_plans,
        global_fallbacks=record.global_fallbacks,
        no_path_reason=record.no_path_reason,
        scenario_sha=scenario_sha,
        **scores,
        trajectory={
            "poses": poses.round(5).tolist(),
            "velocities": velocities.round(5).tolist(),
            "reference": record.reference_path.round(5).tolist(),
            "dt": record.dt,
        }
        | _mover_tracks(record),
    )


PEOPLE_EVERY = 5
"""People's positions are kept in a run's trajectory every this many cycles (0.5 s)."""


def _mover_tracks(record: EpisodeRecord) -> dict[str, Any]:
    """The movers' tracks of a run, for its figures, every `PEOPLE_EVERY` cycles (the last one
    included): "people" (T, P, 2) rounded to 1 cm and their radii, "boxes" (T, R, 5) of the carts
    and doors (`EpisodeRecord.boxes`, to 1 mm and mrad); nothing without movers."""
    if not (record.people.size or record.boxes.size):
        return {}
    cycles = len(record.people) if record.people.size else len(record.boxes)  # the same where both are
    keep = sorted({*range(0, cycles, PEOPLE_EVERY), cycles - 1})
    tracks: dict[str, Any] = {}
    if record.people.size:
        tracks["people"] = record.people[keep, :, :2].round(2).tolist()
        tracks["people_radii"] = record.people[0, :, 2].round(3).tolist()
    if record.boxes.size:
        tracks["boxes"] = record.boxes[keep].round(3).tolist()
    return tracks


def load_results(path: Path) -> dict[str, RunResult]:
    """Finished runs of runs.jsonl by id (a torn last line, or a row of another navlearn
    version, is dropped and re-run)."""
    done: dict[str, RunResult] = {}
    if path.is_file():
        for line in inputs.record_lines(path):
            try:
                result = RunResult.from_dict(json.loads(line))
            except (json.JSONDecodeError, InputError, AttributeError, RecursionError):
                continue
            done[result.id] = result
    return done


def check_suite_folder(folder: Path, suite: str) -> None:
    """InputError if folder/runs.jsonl holds runs of another suite than `suite`, whose tables and
    figures a run of `suite` there would replace (a resume is of the same suite)."""
    runs_file = folder / "runs.jsonl"
    if not runs_file.is_file():
        return
    others = set()
    for line in inputs.record_lines(runs_file):
        try:
            name = json.loads(line).get("suite")
        except (json.JSONDecodeError, AttributeError, RecursionError):  # a torn line: dropped on resume
            continue
        if isinstance(name, str) and name != suite:
            others.add(name)
    if others:
        raise InputError(
            f"{folder} holds runs of the {', '.join(sorted(others))} suite, whose tables and figures "
            f"`evaluate local --suite {suite}` would replace; use a new folder"
        )


@dataclass(frozen=True)
class RunLog:
    """Appends finished runs to a runs.jsonl file, a line each (`atomic.append_line`: the lines
    of local processes appending at once do not mix), on disk when the call returns."""

    path: Path

    def __call__(self, result: RunResult) -> None:
        append_line(self.path, json.dumps(result.to_dict()))


BATCH = 16
"""Runs stepped together in one process by default (`navlearn.evaluation.batched`)."""
TASKS_PER_WORKER = 8
"""Batched tasks per worker (at least `batch` runs each): each keeps `batch` runs in lock step,
refilled as runs end, so larger tasks keep the batches full; eight per worker leave the pool
room to balance their lengths (the quiet random suite: 27.4-27.8 s at eight, 30.1-31.5 s at
four; BENCHMARKS.md)."""
MAX_TASK_BATCHES = 4
"""At most this many times `batch` runs per task, so that the tasks of a large suite balance
over the workers (and a Ray task, whose runs reach runs.jsonl when it ends, loses no more)."""


def run_suite(
    trials: Sequence[Trial],
    out: Path,
    workers: int = 1,
    progress: bool = True,
    bag_dir: Path | None = None,
    live: LiveView | None = None,
    batch: int = BATCH,
    executor: Executor | None = None,
) -> list[RunResult]:
    """Run the trials not already in out/runs.jsonl, appending each as it finishes, over
    `executor` (default: `workers` local processes); returns all results in trial order. Each
    task (`TASKS_PER_WORKER` per worker, at most `MAX_TASK_BATCHES` x `batch` runs) runs its
    trials `batch` at a time in lock step (`navlearn.evaluation.batched`: the same results); with
    `bag_dir` or `live`, or `batch` 1, one at a time. With `live`, in this process."""
    from tqdm import tqdm

    if batch < 1:
        raise ConfigError(f"--batch must be >= 1, got {batch}")
    out.mkdir(parents=True, exist_ok=True)
    runs_file = out / "runs.jsonl"
    done = load_results(runs_file)
    if runs_file.is_file():  # rewrite without a torn line before appending
        _write_runs(runs_file, done.values())
    stale = _other_scenarios([t for t in trials if t.id in done], done)
    for t in stale:
        del done[t.id]
    todo = [t for t in trials if t.id not in done]
    if len(todo) < len(trials) or stale:  # a resumed suite, or one run before: say so (also beside --json)
        again = f"; {len(stale)} whose key now makes another scenario run again" if stale else ""
        print(
            f"{len(trials) - len(todo)} of {len(trials)} runs are already in {runs_file}: reused "
            f"(remove the file to run them again){again}",
            file=sys.stderr,
        )
    executor = LocalExecutor(1) if live else executor or LocalExecutor(workers)
    log = RunLog(runs_file)
    logged_by_task = False
    run: Callable[[Any], list[RunResult]] = partial(_run_one, bag_dir=bag_dir, live=live)
    items: Sequence[Any] = [[t] for t in todo]
    if batch > 1 and bag_dir is None and live is None:
        from navlearn.evaluation.batched import batches, run_batch_salvaging

        logged_by_task = isinstance(executor, LocalExecutor)  # a Ray node may not see this folder
        size = max(batch, min(math.ceil(len(todo) / (TASKS_PER_WORKER * executor.workers)), MAX_TASK_BATCHES * batch))
        run = partial(run_batch_salvaging, width=batch, on_result=log if logged_by_task else None)
        items = batches(todo, size)
    bar = tqdm(total=len(trials), initial=len(trials) - len(todo), desc="runs", unit="run", disable=not progress)
    try:
        with closing(executor.map(run, items, name=_batch_name)) as finished:  # closed: its workers stopped
            for _, results in finished:
                for result in results:
                    if not logged_by_task:
                        log(result)
                    done[result.id] = result
                bar.update(len(results))
    finally:  # in trial order (after the rows of other trials), whatever order they finished in
        bar.close()
        done.update(load_results(runs_file))  # and the runs a task logged before it was stopped or failed
        ids = {t.id for t in trials}
        _write_runs(
            runs_file, [*(r for i, r in done.items() if i not in ids), *(done[t.id] for t in trials if t.id in done)]
        )
    return [done[t.id] for t in trials]


def _other_scenarios(trials: Sequence[Trial], done: dict[str, RunResult]) -> list[Trial]:
    """The trials among `trials` whose result in `done` ran another scenario than their key makes
    now (`scenario_digest`; a row without one, from before it was kept, included)."""
    digests: dict[tuple[str, str, str], str] = {}
    stale = []
    for t in trials:
        where = (t.suite, t.key, t.robot)
        if where not in digests:
            digests[where] = scenario_digest(scenario_for(t))
        if done[t.id].scenario_sha != digests[where]:
            stale.append(t)
    return stale


def _run_one(trials: list[Trial], bag_dir: Path | None, live: LiveView | None) -> list[RunResult]:
    """`run_trial` of a batch of one."""
    return [run_trial(trials[0], bag_dir, live)]


def run_label(trial: Trial) -> str:
    """A run in an error message: its planners, key and seed."""
    return f"run {trial.planners} key {trial.key} seed {trial.seed}"


def _batch_name(trials: Sequence[Trial]) -> str:
    """The runs of a failed task (`run_label`)."""
    return "; ".join(run_label(t) for t in trials)


def _write_runs(path: Path, results: Iterable[RunResult]) -> None:
    """runs.jsonl of `results`, one JSON line each, atomically."""
    write_text(path, "".join(json.dumps(r.to_dict()) + "\n" for r in results))
