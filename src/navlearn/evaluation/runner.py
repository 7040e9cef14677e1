"""Evaluation suites and paired trials.

A suite is a list of trials (suite, scenario key, seed, controller); every controller gets the
same scenario keys and seeds (paired trials: same maps, starts, goals, obstacles and lidar
noise). Suites:
- `static`, `obstacle`: the paper's two scenarios, `runs` seeds each;
- `random`: `runs` seeded scenarios on generated maps, alternating the two families, 2 unmapped
  obstacles each;
- `maps`: `runs` seeded start/goal pairs on each map_server map given;
- `barn`: the BARN worlds of a directory (grid_files/, path_files/), `runs` seeds each, the
  Jackal profile, scored as BARN does.

Runs go over `workers` processes with a progress bar. Each finished run is appended to
`runs.jsonl` in the output folder at once, so an interrupted suite resumes from what was written
(a torn last line is ignored and re-run). With `bag_dir`, every run is also written there as a
ROS 2 bag (`navlearn.ros.bag`), one folder per run named after its id.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from functools import partial
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from navlearn.atomic import write_text
from navlearn.control.kinematics import robot_profile
from navlearn.errors import ConfigError
from navlearn.evaluation.metrics import barn_score, episode_summary, path_length, spl, time_to_reach
from navlearn.maps import FAMILIES, Costmap, load_map
from navlearn.maps.io import BARN_ORIGIN, BARN_RESOLUTION, read_barn_path
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.sim.episode import run_episode
from navlearn.sim.scenarios import (
    BARN_GOAL,
    BARN_START,
    Scenario,
    barn_scenario,
    load_scenario,
    random_scenario,
    sample_scenario,
)

SUITES = ("static", "obstacle", "random", "maps", "barn")
BARN_SUCCESS_RADIUS = 1.0
"""BARN counts a run as a success within 1 m of the goal [m]."""


@dataclass(frozen=True)
class Trial:
    """One run: `key` names the scenario ("static", "random:open:7", "maps:<path>:3",
    "barn:<grid file>"), `seed` drives the lidar noise."""

    suite: str
    key: str
    seed: int
    controller: str
    model: str = ""
    """Model file of a learned controller ("" for its shipped model)."""

    @property
    def id(self) -> str:
        """Unique name of the run."""
        return f"{self.controller}|{self.key}|{self.seed}"


def build_trials(
    suite: str,
    controllers: Sequence[str],
    runs: int,
    seed: int = 0,
    maps: Sequence[str] = (),
    barn_dir: str | Path | None = None,
    worlds: Sequence[int] | None = None,
    models: dict[str, str] | None = None,
) -> list[Trial]:
    """The paired trials of a suite (see the module docstring); `models` maps a learned
    controller to its model file."""
    if suite not in SUITES:
        raise ConfigError(f"unknown suite {suite!r}; suites: {', '.join(SUITES)}")
    if runs < 1:
        raise ConfigError(f"--runs must be >= 1, got {runs}")
    if suite in ("static", "obstacle"):
        keyed = [(suite, seed + i) for i in range(runs)]
    elif suite == "random":
        keyed = [(f"random:{FAMILIES[i % 2]}:{seed + i}", seed + i) for i in range(runs)]
    elif suite == "maps":
        if not maps:
            raise ConfigError("the maps suite needs --maps MAP.yaml [MAP.yaml ...]")
        for m in maps:
            load_map(m)  # fail early, with the loader's message
        keyed = [(f"maps:{Path(m).resolve()}:{seed + i}", seed + i) for m in maps for i in range(runs)]
    else:
        keyed = [(f"barn:{f}", seed + i) for f in barn_worlds(barn_dir, worlds) for i in range(runs)]
    models = models or {}
    return [Trial(suite, key, s, c, models.get(c, "")) for c in controllers for key, s in keyed]


def barn_worlds(barn_dir: str | Path | None, worlds: Sequence[int] | None) -> list[Path]:
    """Grid files of a BARN directory, sorted by world id, optionally only the given ids."""
    if barn_dir is None:
        raise ConfigError("the barn suite needs --barn-dir DIR (a folder with grid_files/ and path_files/)")
    grids = Path(barn_dir) / "grid_files"
    if not grids.is_dir():
        raise ConfigError(f"{barn_dir}: no grid_files/ folder (BARN layout: grid_files/grid_<id>.npy)")
    found = {int(p.stem.split("_")[-1]): p for p in grids.glob("grid_*.npy")}
    if worlds is not None:
        missing = sorted(set(worlds) - set(found))
        if missing:
            raise ConfigError(f"{barn_dir}: no BARN world(s) {missing}; available ids {sorted(found)[:10]}...")
        return [found[i] for i in worlds]
    if not found:
        raise ConfigError(f"{grids}: no grid_<id>.npy files")
    return [found[i] for i in sorted(found)]


def scenario_for(trial: Trial) -> Scenario:
    """The scenario a trial's key names."""
    kind, _, rest = trial.key.partition(":")
    if kind in ("static", "obstacle"):
        return load_scenario(kind)
    if kind == "random":
        family, seed = rest.rsplit(":", 1)
        return random_scenario(family, int(seed), n_obstacles=2)
    if kind == "maps":
        path, seed = rest.rsplit(":", 1)
        grid = load_map(path)
        return sample_scenario(grid, np.random.default_rng(int(seed)), f"{grid.name}_{seed}", 2.0, 15.0)
    return barn_scenario(rest)


def barn_reference_length(grid_file: str | Path) -> float:
    """BARN's reference path length [m]: start -> centres of the path cells -> goal."""
    path_file = Path(str(grid_file).replace("grid_files", "path_files").replace("grid_", "path_"))
    cells = read_barn_path(path_file)
    res = BARN_RESOLUTION
    centres = np.column_stack([BARN_ORIGIN[0] + (cells[:, 1] + 0.5) * res, BARN_ORIGIN[1] + (cells[:, 0] + 0.5) * res])
    return path_length(np.vstack([BARN_START[:2], centres, BARN_GOAL]))


def shortest_length(scenario: Scenario) -> float:
    """Length [m] of the shortest collision-free path on the known map (A* with no cost or turn
    penalty on the costmap of the robot's radius): SPL's reference."""
    costmap = Costmap.from_grid(scenario.grid, robot_radius=robot_profile(scenario.robot).radius)
    result = AStarPlanner(AStarConfig(cost_weight=0.0, turn_weight=0.0)).plan(
        costmap, scenario.start[:2], scenario.goal
    )
    return result.length_m if result.ok else 0.0


def run_trial(trial: Trial, bag_dir: Path | None = None) -> dict[str, object]:
    """Run one trial; its episode summary plus the suite's score and the trajectory arrays (and
    its ROS 2 bag in `bag_dir`)."""
    scenario = scenario_for(trial)
    record = run_episode(
        scenario,
        controller=trial.controller,
        seed=trial.seed,
        model=trial.model or None,
        keep_scans=bag_dir is not None,
    )
    result = episode_summary(record)
    poses, velocities, commands = record.trajectory()
    shortest = shortest_length(scenario)
    result["shortest_length_m"] = round(shortest, 4)
    result["spl"] = spl(record.outcome == "success", shortest, float(result["path_length_m"]))  # type: ignore[arg-type]
    if trial.suite == "barn":
        t = time_to_reach(poses, record.goal, BARN_SUCCESS_RADIUS, record.dt)
        success = t is not None and record.outcome != "collision"
        reference = barn_reference_length(trial.key.partition(":")[2])
        result["score"] = barn_score(success, t if t is not None else np.inf, reference)
        result["barn_success"] = success
    else:
        reference = float(result["reference_length_m"])  # type: ignore[arg-type]
        result["score"] = barn_score(record.outcome == "success", float(result["time_s"]), reference)  # type: ignore[arg-type]
    result["shield_acts"] = record.shield_acts
    result.update(asdict(trial), id=trial.id)
    result["trajectory"] = {
        "poses": poses.round(5).tolist(),
        "velocities": velocities.round(5).tolist(),
        "reference": record.reference_path.round(5).tolist(),
        "dt": record.dt,
    }
    if bag_dir is not None:
        from navlearn.ros.bag import write_episode_bag

        bag = Path(bag_dir) / re.sub(r"[^A-Za-z0-9_.=-]+", "_", trial.id)
        shutil.rmtree(bag, ignore_errors=True)  # left by an interrupted run of this trial
        result["bag"] = str(write_episode_bag(bag, record, scenario))
    return result


def load_results(path: Path) -> dict[str, dict[str, object]]:
    """Finished runs of runs.jsonl by id (a torn last line is dropped)."""
    done: dict[str, dict[str, object]] = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            done[row["id"]] = row
    return done


def run_suite(
    trials: Sequence[Trial], out: Path, workers: int = 1, progress: bool = True, bag_dir: Path | None = None
) -> list[dict[str, object]]:
    """Run the trials not already in out/runs.jsonl, appending each as it finishes; returns all
    results in trial order."""
    out.mkdir(parents=True, exist_ok=True)
    runs_file = out / "runs.jsonl"
    done = load_results(runs_file)
    if runs_file.is_file():  # rewrite without a torn line before appending
        write_text(runs_file, "".join(json.dumps(r) + "\n" for r in done.values()))
    todo = [t for t in trials if t.id not in done]
    with open(runs_file, "a") as fh:
        run = partial(run_trial, bag_dir=bag_dir)
        for result in _map(run, todo, workers, progress, total=len(trials), initial=len(trials) - len(todo)):
            fh.write(json.dumps(result) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
            done[str(result["id"])] = result
    return [done[t.id] for t in trials]


def _map(
    fn: Callable[[Trial], dict[str, object]],
    items: Sequence[Trial],
    workers: int,
    progress: bool,
    total: int,
    initial: int,
) -> Iterable[dict[str, object]]:
    """fn over items, in this process or over `workers` spawned processes, with a progress bar."""
    from tqdm import tqdm

    bar = tqdm(total=total, initial=initial, desc="runs", unit="run", disable=not progress)
    if workers <= 1 or len(items) <= 1:
        for item in items:
            yield fn(item)
            bar.update()
    else:
        with get_context("spawn").Pool(workers) as pool:
            for result in pool.imap_unordered(fn, items):
                yield result
                bar.update()
    bar.close()


AGGREGATE_KEYS = (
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
    "mean_cross_track_m",
    "command_rmse_v",
    "command_rmse_w",
)


def aggregate(results: Sequence[dict[str, object]]) -> dict[str, dict[str, object]]:
    """Per controller: runs and the means of AGGREGATE_KEYS (path length and time over the
    successful runs, the other metrics over all runs), with standard deviations under "std"."""
    out: dict[str, dict[str, object]] = {}
    for controller in dict.fromkeys(str(r["controller"]) for r in results):
        rows = [r for r in results if r["controller"] == controller]
        ok = [r for r in rows if r.get("barn_success", r["outcome"] == "success")]
        columns: dict[str, list[float]] = {
            "success_rate": [float(bool(r.get("barn_success", r["outcome"] == "success"))) for r in rows],
            "collision_rate": [float(r["outcome"] == "collision") for r in rows],
            "timeout_rate": [float(r["outcome"] == "timeout") for r in rows],
            "score_mean": [float(r["score"]) for r in rows],  # type: ignore[arg-type]
            "spl_mean": [float(r["spl"]) for r in rows],  # type: ignore[arg-type]
            "path_length_m": [float(r["path_length_m"]) for r in ok],  # type: ignore[arg-type]
            "time_to_goal_s": [float(r["time_s"]) for r in ok],  # type: ignore[arg-type]
            "final_goal_error_m": [float(r["goal_error_m"]) for r in rows],  # type: ignore[arg-type]
            "avg_speed_mps": [float(r["avg_speed_mps"]) for r in rows],  # type: ignore[arg-type]
            "rms_jerk_linear": [float(r["rms_jerk_linear"]) for r in rows],  # type: ignore[arg-type]
            "rms_jerk_angular": [float(r["rms_jerk_angular"]) for r in rows],  # type: ignore[arg-type]
            "tracking_rmse_m": [float(r["tracking_rmse_m"]) for r in rows if r["tracking_rmse_m"] is not None],  # type: ignore[arg-type]
            "min_clearance_m": [float(r["min_clearance_m"]) for r in rows if r["min_clearance_m"] is not None],  # type: ignore[arg-type]
            "mean_cross_track_m": [float(r["mean_cross_track_m"]) for r in rows if r["mean_cross_track_m"] is not None],  # type: ignore[arg-type]
            "command_rmse_v": [float(r["command_rmse_v"]) for r in rows],  # type: ignore[arg-type]
            "command_rmse_w": [float(r["command_rmse_w"]) for r in rows],  # type: ignore[arg-type]
        }
        summary: dict[str, object] = {"runs": len(rows)}
        std: dict[str, float | None] = {}
        for key in AGGREGATE_KEYS:
            values = columns[key]
            summary[key] = float(np.mean(values)) if values else None
            std[key] = float(np.std(values)) if values else None
        summary["std"] = std
        out[controller] = summary
    return out
