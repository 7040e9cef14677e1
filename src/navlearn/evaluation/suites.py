"""Evaluation suites: which scenarios a suite runs and how a run is scored.

A suite names its scenarios by keys ("static", "random:open:7", "maps:<path>:3",
"barn:<grid file>") with one seed each (`keys`), turns a key back into its scenario
(`scenario`) and may add suite-specific scores to a run's result (`score`). Every suite is
registered in `navlearn.registry.SUITES`; a new one is a `Suite` subclass plus one `register`
line.
- `static`, `obstacle`: the paper's two scenarios, `runs` seeds each;
- `random`: `runs` seeded scenarios on generated maps, alternating the two families, 2 unmapped
  obstacles each;
- `maps`: `runs` seeded start/goal pairs on each map file given;
- `barn`: the BARN worlds of a directory (grid_files/, path_files/), `runs` seeds each, the
  Jackal profile, scored as BARN does;
- `dynamic`: the static and obstacle scenarios, `runs` seeds each, with 2 to 8 walkers asked for
  (2 + seed mod 7; fewer where no more fit: obstacle seed 0 has 1) crossing and walking the robot's
  route (`navlearn.sim.crowds.with_walkers`);
- `crowd`: `runs` seeded scenarios on generated corridor-and-room (office) and hall maps,
  alternating, with 10 to 30 pedestrians (10 + seed mod 21), a third of them in groups;
- `barn_dynamic`: the BARN worlds with DynaBARN-style movers (pedestrians and carts crossing the
  open space before and after the obstacle field), `runs` seeds each, scored as BARN does.
The movers of a run are drawn from its seed: every planner meets the same people (paired trials).
Whether the pedestrians give way to the robot is the suite's own (dynamic and crowd: they yield;
barn_dynamic: they ignore it, as DynaBARN's do) unless `SuiteOptions.walkers` says otherwise,
which the key then ends with (":yield", ":ignore", ":late").
Each suite runs under any realism profile (`--realism`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navlearn.control.kinematics import TURTLEBOT3_BURGER, robot_profile
from navlearn.errors import ConfigError, naming_file
from navlearn.evaluation.metrics import barn_score, path_length, time_to_leave
from navlearn.maps import FAMILIES, Costmap, GridMap, load_map, map_path
from navlearn.maps.io import BARN_RESOLUTION, barn_grid_shape, read_barn_path
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.planning.lines import taut_length
from navlearn.sim.crowds import with_barn_movers, with_crowd, with_walkers
from navlearn.sim.episode import EndRule, EpisodeRecord, SimulatedRobot
from navlearn.sim.realism import RealismConfig
from navlearn.sim.scenarios import (
    BARN_GOAL,
    BARN_START,
    BARN_TIME_LIMIT,
    EVALUATION_STREAM,
    Scenario,
    barn_scenario,
    load_scenario,
    random_scenario,
    sample_scenario,
    scenario_digest,
)
from navlearn.sim.world import true_occupancy

BARN_SUCCESS_RADIUS = 1.0
"""BARN ends a run as a success within 1 m of the goal [m]."""

BARN_CLOCK_START_M = 0.1
"""BARN's clock starts once the robot is this far from where it started [m] (its `run.py`)."""

BARN_WAIT_LIMIT_S = 10.0
"""A BARN run that has not moved BARN_CLOCK_START_M by this time [s] ends as a timeout (run.py
waits for the first 0.1 m without a limit; its 100 s count from there)."""

BARN_PATH_ORIGIN = (-4.575, 5.075)
"""Where BARN's `run.py` puts path cell (0, 0) in the world [m] (`path_coord_to_gazebo_coord`:
0.15 m in x and 0.1 m in y short of that cell's centre, where the cylinders stand)."""


@dataclass(frozen=True)
class SuiteOptions:
    """What a suite may need beyond runs and seed: map files, a BARN folder, BARN world ids."""

    maps: Sequence[str] = ()
    barn_dir: str | Path | None = None
    worlds: Sequence[int] | None = None
    walkers: str = ""
    """How the pedestrians of the people's suites treat the robot: "yield" (they give way, as to
    another person), "ignore" (they walk on as if it were not there), "late" (they give way only
    once it is within `LATE_NOTICE_M`) or "mixed" (`DISTRACTED_FRACTION` of them ignore it, the
    others give way); "" the suite's own."""
    scenarios: Sequence[str] = ()
    """Scenario files (or built-in scenario names) of the scenarios suite."""
    robot: str = ""
    """The robot driven instead of each scenario's ("" none), for the checks `keys` makes."""
    realism: RealismConfig | None = None
    """The realism profile the runs are simulated under (None: ideal), for the same checks."""

    def __post_init__(self) -> None:
        if self.walkers not in ("", *WALKER_MODES):
            raise ConfigError(f"--walkers must be one of {list(WALKER_MODES)}, got {self.walkers!r}")


WALKER_MODES = ("yield", "ignore", "late", "mixed")
"""The pedestrians' behaviour toward the robot (`SuiteOptions.walkers`)."""

LATE_NOTICE_M = 1.2
"""Distance between centres [m] under which "late" pedestrians notice the robot: the outer edge
of the personal zone (Hall 1966, The Hidden Dimension: personal distance 0.45-1.2 m). A chosen
scenario parameter, not a measured attention model."""

DISTRACTED_FRACTION = 0.3
"""Share of "mixed" pedestrians who never notice the robot: Thompson et al. 2013 (Injury
Prevention 19(4), 232-237) saw 29.8% of 1,102 pedestrians crossing Seattle intersections busy
with a distracting activity (music, texting, a phone call)."""


def with_walker_mode(key: str, options: SuiteOptions, default: str) -> str:
    """A people's suite's key, ended by the walkers' mode when the options change the suite's."""
    return f"{key}:{options.walkers}" if options.walkers and options.walkers != default else key


def walker_mode(key: str, default: str) -> tuple[str, dict[str, Any]]:
    """(the key without its walkers' mode, the crowd builders' `react`, `notice` and
    `distracted` arguments for it: `navlearn.sim.crowds.with_crowd`)."""
    head, _, mode = key.rpartition(":")
    if mode not in WALKER_MODES:
        head, mode = key, default
    return head, {
        "react": mode != "ignore",
        "notice": LATE_NOTICE_M if mode == "late" else None,
        "distracted": DISTRACTED_FRACTION if mode == "mixed" else 0.0,
    }


class Suite:
    """A suite (module docstring). Subclasses set `name` and implement `keys` and `scenario`."""

    name = ""

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        """(scenario key, seed) of every run, in order."""
        raise NotImplementedError

    def scenario(self, key: str) -> Scenario:
        """The scenario a key names."""
        raise NotImplementedError

    def scenario_for(self, key: str, robot: str) -> Scenario:
        """The scenario a key names, driven by `robot` (a profile name or YAML file): by default
        `scenario`'s with its robot replaced; suites that sample start and goal on a map
        (`SampledSuite`) sample them for this robot (room for its radius, its time limit), and a
        subclass of one of them that changes `scenario` changes this too (the runner asks it under
        --robot)."""
        return replace(self.scenario(key), robot=robot)

    def end_rule(self, key: str, scenario: Scenario) -> EndRule | None:
        """The suite's own ending of a run of `scenario` (`navlearn.sim.episode.EndRule`), a new
        one per run; by default none: a run ends at the goal, a collision or the time limit."""
        return None

    def shortest_length(self, scenario: Scenario) -> float:
        """SPL's reference [m]: the shortest collision-free path to the goal in the true world
        (`shortest_path_length`)."""
        return shortest_path_length(scenario)

    def score(self, key: str, record: EpisodeRecord, result: dict[str, Any]) -> dict[str, Any]:
        """Suite-specific fields of a run's result: by default none, so no score (BARN's formula
        outside BARN measured nothing: against its 2 m/s reference speed every success of the
        0.22 m/s Burger scored its floor, 1/8)."""
        return {}


class StaticSuite(Suite):
    name = "static"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        return [(self.name, seed + i) for i in range(runs)]

    def scenario(self, key: str) -> Scenario:
        return load_scenario(key)


class ObstacleSuite(StaticSuite):
    name = "obstacle"


class SampledSuite(Suite):
    """A suite that samples start and goal on a map for the robot driven (`scenario_for`): its
    `scenario` is the one sampled for the TurtleBot3 Burger."""

    def scenario(self, key: str) -> Scenario:
        return self.scenario_for(key, TURTLEBOT3_BURGER.name)


class RandomSuite(SampledSuite):
    name = "random"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        return [(f"random:{FAMILIES[i % 2]}:{seed + i}", seed + i) for i in range(runs)]

    def scenario_for(self, key: str, robot: str) -> Scenario:
        family, seed = key.partition(":")[2].rsplit(":", 1)
        return random_scenario(family, int(seed), n_obstacles=2, robot=robot, stream=EVALUATION_STREAM)


class MapsSuite(SampledSuite):
    name = "maps"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        if not options.maps:
            raise ConfigError("the maps suite needs --maps MAP.yaml [MAP.yaml ...]")
        paths = [map_path(m) for m in options.maps]  # files or built-in map names
        _refuse_twice("--maps", [str(p.resolve()) for p in paths])
        keys = [(f"maps:{path.resolve()}:{seed + i}", seed + i) for path in paths for i in range(runs)]
        for key, _ in keys[::runs]:
            self.scenario_for(key, options.robot or TURTLEBOT3_BURGER.name)  # fail early, with the loader's or
            # the sampler's words (a map without room for the robot driven)
        return keys

    def scenario_for(self, key: str, robot: str) -> Scenario:
        path, seed = key.partition(":")[2].rsplit(":", 1)
        grid = load_map(path)
        return sample_scenario(grid, np.random.default_rng(int(seed)), f"{grid.name}_{seed}", 2.0, 15.0, robot=robot)


class ScenariosSuite(Suite):
    """Seeded runs of scenario files (`SuiteOptions.scenarios`): each file's own start, goal,
    obstacles, movers and robot, the seed varying the lidar noise and the realism draws. A key
    names the file and a digest of it, its map (cells, resolution, origin) and its robot profile,
    so that a resumed folder runs an edited scenario, map or robot file again."""

    name = "scenarios"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        if not options.scenarios:
            raise ConfigError("the scenarios suite needs --scenarios SCENARIO.yaml [SCENARIO.yaml ...]")
        wheres = [str(Path(name).resolve()) if Path(name).is_file() else name for name in options.scenarios]
        _refuse_twice("--scenarios", wheres)
        keys: list[tuple[str, int]] = []
        seen: dict[str, str] = {}  # digest -> the name it came by
        for name, where in zip(options.scenarios, wheres, strict=True):
            scenario = load_scenario(name)  # fail early, with the loader's words
            if (twin := seen.setdefault(scenario_digest(scenario), name)) != name:  # a built-in and its file
                raise ConfigError(
                    f"--scenarios names one scenario twice ({twin} and {name}): its runs would count twice"
                )
            with naming_file(name):
                driven = replace(scenario, robot=options.robot) if options.robot else scenario
                SimulatedRobot(driven, realism=options.realism)  # and the simulator's (a start or goal inside a
                # wall, a robot the realism profile does not describe), for the robot driven
            keys += [(f"scenarios:{where}@{_scenario_digest(where, scenario)}", seed + i) for i in range(runs)]
        return keys

    def scenario(self, key: str) -> Scenario:
        where, _, digest = key.partition(":")[2].rpartition("@")
        scenario = load_scenario(where)
        if _scenario_digest(where, scenario) != digest:  # its runs would be another scenario's under this key
            raise ConfigError(f"{where}: the scenario, its map or its robot changed while the suite ran; run it again")
        return scenario


def _refuse_twice(option: str, names: list[str]) -> None:
    """ConfigError naming the first of `names` (resolved) given twice: its runs would count twice
    in the means and the paired tests."""
    twice = next((n for i, n in enumerate(names) if n in names[:i]), None)
    if twice is not None:
        raise ConfigError(f"{option} names {twice} twice: each run would count twice in the means")


def _scenario_digest(where: str, scenario: Scenario) -> str:
    """12 hex digits of a scenario file's bytes (a built-in's name) and of the scenario it makes
    (`scenario_digest`: its map, robot profile, ...): what its runs depend on beside the seed."""
    text = Path(where).read_bytes() if Path(where).is_file() else where.encode()
    return hashlib.sha256(text + scenario_digest(scenario).encode()).hexdigest()[:12]


class BarnSuite(Suite):
    name = "barn"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        return [(f"barn:{f}", seed + i) for f in barn_worlds(options.barn_dir, options.worlds) for i in range(runs)]

    def scenario(self, key: str) -> Scenario:
        scenario = barn_scenario(key.partition(":")[2])
        # long enough for BarnEnding's 100 s after a start at up to 10 s, with a second to spare
        # for a robot whose period does not divide them (the rule counts in whole periods)
        return replace(scenario, time_limit=scenario.time_limit + BARN_WAIT_LIMIT_S + 1.0)

    def end_rule(self, key: str, scenario: Scenario) -> EndRule:
        return BarnEnding(scenario.start, scenario.goal, robot_profile(scenario.robot).dt)

    def shortest_length(self, scenario: Scenario) -> float:
        """The shortest path to BARN's success circle [m]: the goal's less its 1 m (exact where
        the last metre to the goal is open, as around every BARN goal); 0 (no SPL) without one."""
        return max(shortest_path_length(scenario) - BARN_SUCCESS_RADIUS, 0.0)

    def score(self, key: str, record: EpisodeRecord, result: dict[str, Any]) -> dict[str, Any]:
        """BARN's success and score on the episode as `BarnEnding` ended it, its clock started as BARN's is (once
        the robot has moved BARN_CLOCK_START_M)."""
        poses, _, _ = record.trajectory()
        success = record.outcome == "success"
        moved = time_to_leave(poses, BARN_CLOCK_START_M, record.dt)
        time_s = len(record.commands) * record.dt - (moved or 0.0)
        reference = barn_reference_length(key.partition(":")[2])
        return {"score": barn_score(success, time_s, reference), "barn_success": success}


class DynamicSuite(Suite):
    name = "dynamic"
    walkers = "yield"
    """The pedestrians' own behaviour toward the robot (`WALKER_MODES`)."""

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        return [
            (with_walker_mode(f"dynamic:{base}:{seed + i}", options, self.walkers), seed + i)
            for base in ("static", "obstacle")
            for i in range(runs)
        ]

    def scenario(self, key: str) -> Scenario:
        key, attention = walker_mode(key, self.walkers)
        base, seed = key.split(":")[1:]
        return with_walkers(load_scenario(base), 2 + int(seed) % 7, np.random.default_rng(int(seed)), **attention)


class CrowdSuite(SampledSuite):
    name = "crowd"
    walkers = "yield"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        return [
            (with_walker_mode(f"crowd:{('office', 'hall')[i % 2]}:{seed + i}", options, self.walkers), seed + i)
            for i in range(runs)
        ]

    def scenario_for(self, key: str, robot: str) -> Scenario:
        key, attention = walker_mode(key, self.walkers)
        family, seed = key.split(":")[1:]
        base = random_scenario(family, int(seed), min_length=5.0, max_length=12.0, robot=robot)
        return with_crowd(base, 10 + int(seed) % 21, np.random.default_rng(int(seed)), **attention)


class BarnDynamicSuite(BarnSuite):
    name = "barn_dynamic"
    walkers = "ignore"

    def keys(self, runs: int, seed: int, options: SuiteOptions) -> list[tuple[str, int]]:
        worlds = barn_worlds(options.barn_dir, options.worlds)
        return [
            (with_walker_mode(f"barn_dynamic:{f}:{seed + i}", options, self.walkers), seed + i)
            for f in worlds
            for i in range(runs)
        ]

    def scenario(self, key: str) -> Scenario:
        key, attention = walker_mode(key, self.walkers)
        path, seed = key.partition(":")[2].rsplit(":", 1)
        return with_barn_movers(super().scenario(f"barn:{path}"), np.random.default_rng(int(seed)), **attention)

    def score(self, key: str, record: EpisodeRecord, result: dict[str, Any]) -> dict[str, Any]:
        return super().score(walker_mode(key, self.walkers)[0].rsplit(":", 1)[0], record, result)


class BarnEnding:
    """BARN's `run.py` ending of a run (`EndRule`), so that every metric of the run stops where
    BARN's does: a collision first (the episode's own), then a timeout once 100 s
    (BARN_TIME_LIMIT) have passed since the robot first moved BARN_CLOCK_START_M (its clock), or
    at BARN_WAIT_LIMIT_S if it has not, then a success at the first state within
    BARN_SUCCESS_RADIUS of the goal. States come every `dt` [s]."""

    def __init__(self, start: Sequence[float], goal: Sequence[float], dt: float) -> None:
        self.start, self.goal = np.asarray(start[:2], float), np.asarray(goal[:2], float)
        self.wait, self.clock = round(BARN_WAIT_LIMIT_S / dt), round(BARN_TIME_LIMIT / dt)
        self.moved_at: int | None = None
        """The first state at least BARN_CLOCK_START_M from the start (its clock's 0)."""

    def __call__(self, pose: NDArray[np.float64], k: int) -> str | None:
        """The outcome at state k (pose after k cycles), or None to go on."""
        if self.moved_at is None and np.hypot(*(pose[:2] - self.start)) >= BARN_CLOCK_START_M:
            self.moved_at = k
        if k >= (self.wait if self.moved_at is None else self.moved_at + self.clock):
            return "timeout"  # run.py: "timeout" once its clock reads 100 s, within 1 m or not
        return "success" if np.hypot(*(pose[:2] - self.goal)) <= BARN_SUCCESS_RADIUS else None


def barn_worlds(barn_dir: str | Path | None, worlds: Sequence[int] | None) -> list[Path]:
    """Grid files of a BARN directory, sorted by world id, optionally only the given ids."""
    if barn_dir is None:
        raise ConfigError("the barn suite needs --barn-dir DIR (a folder with grid_files/ and path_files/)")
    grids = Path(barn_dir) / "grid_files"
    if not grids.is_dir():
        raise ConfigError(f"{barn_dir}: no grid_files/ folder (BARN layout: grid_files/grid_<id>.npy)")
    found = {int(p.stem[5:]): p for p in grids.glob("grid_*.npy") if p.stem[5:].isdigit()}  # not grid_abc.npy
    if worlds is not None:
        missing = sorted(set(worlds) - set(found))
        if missing:
            raise ConfigError(f"{barn_dir}: no BARN world(s) {missing}; available ids {sorted(found)[:10]}...")
        chosen = [found[i] for i in worlds]
    elif not found:
        raise ConfigError(f"{grids}: no grid_<id>.npy files")
    else:
        chosen = [found[i] for i in sorted(found)]
    if unscored := [p for p in chosen if not _barn_path_file(p).is_file()]:  # found now, not after every run
        raise ConfigError(f"{barn_dir}: no reference path {_barn_path_file(unscored[0])} (BARN's path_files/)")
    return chosen


def _barn_path_file(grid_file: str | Path) -> Path:
    """The reference path file of a BARN world's grid file (path_files/path_<id>.npy beside grid_files/)."""
    grid_file = Path(grid_file)
    return grid_file.parent.parent / "path_files" / grid_file.name.replace("grid_", "path_", 1)


def barn_reference_length(grid_file: str | Path) -> float:
    """BARN's reference path length [m], as its `run.py` measures it: start -> the path cells at
    `BARN_PATH_ORIGIN` + 0.15 m per cell -> goal."""
    cells = read_barn_path(_barn_path_file(grid_file), barn_grid_shape(grid_file))  # (row, col) = BARN's (y, x)
    points = np.column_stack(
        [BARN_PATH_ORIGIN[0] + cells[:, 1] * BARN_RESOLUTION, BARN_PATH_ORIGIN[1] + cells[:, 0] * BARN_RESOLUTION]
    )
    return path_length(np.vstack([BARN_START[:2], points, BARN_GOAL]))


def shortest_path_length(scenario: Scenario) -> float:
    """Length [m] of the shortest collision-free path in the true world (the known map and the
    unmapped obstacles; not the movers): A* with no cost or turn penalty on the costmap of the
    robot's radius plus half a cell's diagonal (the robot's disc at every cell centre on the path
    clears every occupied square; where the start or goal lies within that margin of a wall, the
    radius alone), pulled taut (`taut_length`: within a few % of the any-angle shortest; the
    8-connected path itself is up to 8 % longer than the straight lines a robot drives). 0 when
    there is none."""
    known = scenario.grid
    true = GridMap(np.where(true_occupancy(known, scenario.obstacles), 100, known.data), known.resolution, known.origin)
    radius = robot_profile(scenario.robot).radius
    planner = AStarPlanner(AStarConfig(cost_weight=0.0, turn_weight=0.0))
    for margin in (known.resolution * np.sqrt(0.5), 0.0):
        costmap = Costmap.from_grid(true, robot_radius=radius + margin)
        result = planner.plan(costmap, scenario.start[:2], scenario.goal)
        if result.ok:
            return taut_length(costmap.data, result.cells) * costmap.resolution
    return 0.0
