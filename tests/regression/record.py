"""Fixed-seed results that a refactor must not change: closed-loop runs of `evaluate local` and
plans of `evaluate global`, minus timing fields.

`python -m tests.regression.record` (from the repository root) rewrites
`tests/data/regression/*.json`; only do that for an intended change, named with its reason in the
commit. `test_fixed_seed_results.py` recomputes and compares.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from navlearn.evaluation.global_planners import run_pairs
from navlearn.evaluation.runner import Trial, build_trials, run_trial
from navlearn.maps import Costmap, MapGenConfig, generate_map, resolve_map

DATA = Path(__file__).resolve().parents[1] / "data"
RECORD_DIR = DATA / "regression"
BARN_DIR = DATA / "external" / "barn"
CONTROLLERS = ("dwa", "teacher", "bc", "ppo")
LOCAL_SUITES: dict[str, dict[str, Any]] = {
    "static": {"runs": 2},
    "obstacle": {"runs": 2},
    "random": {"runs": 20},
    "barn": {"runs": 1, "worlds": [3, 33, 63, 93, 123, 153, 183, 213, 243, 273]},
}
TIMING_KEYS = {"runtime_ms", "runtime_s", "bag", "global_plan_ms"}
GLOBAL_MAPS = ("turtlebot3_world", "office_cluttered")


def digest(value: Any) -> str:
    """SHA-256 (first 16 hex digits) of a JSON-able value."""
    return hashlib.sha256(json.dumps(value, sort_keys=True).encode()).hexdigest()[:16]


def trial_name(trial: Trial) -> str:
    """A run's id without machine paths (BARN keys hold the grid file's path)."""
    kind, _, rest = trial.key.partition(":")
    key = f"barn:{Path(rest).name}" if kind == "barn" else trial.key
    return f"{trial.suite}|{trial.controller}|{key}|{trial.seed}"


def local_trials(suite: str) -> list[Trial]:
    """The recorded trials of one suite."""
    spec = LOCAL_SUITES[suite]
    barn = BARN_DIR if suite == "barn" else None
    return build_trials(suite, CONTROLLERS, spec["runs"], 0, barn_dir=barn, worlds=spec.get("worlds"))


def local_result(trial: Trial) -> dict[str, Any]:
    """One run's record: its summary fields (no timing) and a digest of its trajectory."""
    result = run_trial(trial).to_dict()
    trajectory = result.pop("trajectory")
    out = {k: v for k, v in result.items() if k not in TIMING_KEYS and k not in ("id", "key", "model", "scenario")}
    out["trajectory_sha"] = digest(trajectory)
    return out


def global_records() -> dict[str, Any]:
    """Plans of A* and the shipped neural planner on fixed pairs of two built-in and two
    generated maps: status, cost, length and a digest of the cells."""
    from navlearn.planning import AStarPlanner
    from navlearn.planning.neural.planner import NeuralPlanner

    grids = [resolve_map(m) for m in GLOBAL_MAPS]
    grids += [generate_map(MapGenConfig.for_family(f), 7_000_001) for f in ("open", "obstacle_rich")]
    costmaps = [Costmap.from_grid(g, robot_radius=0.105) for g in grids]
    planners = {"astar": AStarPlanner(), "neural": NeuralPlanner.from_checkpoint()}
    out: dict[str, Any] = {}
    for i, record in enumerate(run_pairs(costmaps, planners, pairs=6, seed=0)):
        for name, result in record.results.items():
            out[f"{name}|{record.map_index}|{i}"] = {
                "status": result.status.name,
                "cost": None if not result.ok else round(result.cost, 6),
                "length_m": None if not result.ok else round(result.length_m, 6),
                "cells_sha": digest(np.asarray(result.cells).tolist()),
            }
    return out


def bc_records() -> dict[str, Any]:
    """Digests of the behaviour-cloning samples of the tiny preset's splits, taught by the teacher
    and (DAgger) driven by the shipped BC model."""
    from navlearn.control.learned.selector import NumpySelector, shipped_model_path
    from navlearn.train.bc import collect_split, preset

    data = preset("tiny").data
    out: dict[str, Any] = {}
    for split in ("train", "val"):
        out[split] = {k: digest(v.tolist()) for k, v in collect_split(data, split).items()}
    driver = NumpySelector.load(shipped_model_path("bc"))
    out["dagger_val"] = {k: digest(v.tolist()) for k, v in collect_split(data, "val", driver=driver).items()}
    return out


def main() -> None:
    RECORD_DIR.mkdir(parents=True, exist_ok=True)
    for suite in LOCAL_SUITES:
        rows = {trial_name(t): local_result(t) for t in local_trials(suite)}
        (RECORD_DIR / f"local_{suite}.json").write_text(json.dumps(rows, indent=1, sort_keys=True) + "\n")
        print(f"{suite}: {len(rows)} runs")
    plans = global_records()
    (RECORD_DIR / "global.json").write_text(json.dumps(plans, indent=1, sort_keys=True) + "\n")
    print(f"global: {len(plans)} plans")
    (RECORD_DIR / "bc.json").write_text(json.dumps(bc_records(), indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
