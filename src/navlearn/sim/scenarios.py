"""Navigation scenarios: a map, a start pose, a goal, unmapped obstacles, movers and a time limit.

Shipped scenarios live in navlearn/data/scenarios/*.yaml (`load_scenario("static")`); a YAML file
path works too, with the map path relative to the file. `random_scenario` draws seeded
scenarios on generated maps of either family, for training and evaluation.

YAML fields: name, map (a built-in map name or a path), start [x, y, theta], goal [x, y],
time_limit [s], robot (a profile name, or a YAML file of RobotProfile fields beside it),
obstacles: list of {circle: [x, y, r]} or {box: [x, y, width, height]}, movers: a mapping of
`MoverSet` fields (pedestrians: list of {route: [[x, y], ...], speed, radius, group}; carts: list
of {a: [x, y], b: [x, y], speed, length, width, phase}; doors: list of {x, y, heading, width,
thickness, opens_at, speed, swing}; social: the `SocialForceConfig` fields).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from navlearn.config import check_range, from_dict, read_yaml, to_dict
from navlearn.control.kinematics import PROFILE_SUFFIXES, robot_profile
from navlearn.errors import ConfigError, naming_file
from navlearn.geometry import route_point
from navlearn.maps import BUILTIN_MAPS, Costmap, GridMap, MapGenConfig, generate_map, resolve_map
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.planning.lines import line_traversable
from navlearn.sim.movers import Cart, Door, MoverSet, Pedestrian, SocialForceConfig
from navlearn.sim.world import Obstacle

MAX_TIME_LIMIT = 3600.0
"""Longest episode a scenario may ask for [s] (the paper's are 120 s; each step is recorded)."""
MAX_MOVERS = 500
"""Most pedestrians, carts or doors a scenario file may hold (the crowd suite has up to 30)."""


@dataclass(frozen=True)
class Scenario:
    """One navigation task."""

    name: str
    grid: GridMap
    start: tuple[float, ...]
    """Start pose (x [m], y [m], theta [rad])."""
    goal: tuple[float, ...]
    """Goal position [m]."""
    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
    time_limit: float = 120.0
    """Episode time limit [s]."""
    robot: str = "turtlebot3_burger"
    """Robot profile name."""
    movers: MoverSet = field(default_factory=MoverSet)
    """Pedestrians, carts and doors (`navlearn.sim.movers`)."""

    def __post_init__(self) -> None:
        check_range("Scenario", "time_limit", self.time_limit, 0.0, MAX_TIME_LIMIT, low_open=True)
        robot_profile(self.robot)
        if len(self.start) != 3 or len(self.goal) != 2 or not np.isfinite([*self.start, *self.goal]).all():
            raise ConfigError(f"scenario {self.name!r}: start must be [x, y, theta] and goal [x, y], finite")
        for what, point in (("start", self.start[:2]), ("goal", self.goal)):
            if not self.grid.world_to_cell(point)[1][0]:
                raise ConfigError(f"scenario {self.name!r}: the {what} {_off_map(self.grid, point)}")


def scenario_digest(scenario: Scenario) -> str:
    """16 hex digits of everything a run of `scenario` depends on beside its seed and planners:
    the map's cells, resolution and origin, the start, goal, obstacles, movers, time limit and
    the robot profile's values (not only its name)."""
    grid = scenario.grid
    spec = {
        "map": [grid.resolution, list(grid.origin), list(grid.data.shape)],
        "start": list(scenario.start),
        "goal": list(scenario.goal),
        "obstacles": [to_dict(o) for o in scenario.obstacles],
        "movers": to_dict(scenario.movers),
        "time_limit": scenario.time_limit,
        "robot": to_dict(robot_profile(scenario.robot)),
    }
    text = json.dumps(spec, sort_keys=True, default=float).encode()
    return hashlib.sha256(grid.data.tobytes() + text).hexdigest()[:16]


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped in the package."""
    return sorted(
        p.name.removesuffix(".yaml")
        for p in (files("navlearn") / "data" / "scenarios").iterdir()
        if p.name.endswith(".yaml")
    )


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name, or a scenario YAML file."""
    text = str(name_or_path)
    path = Path(text)
    if not path.suffix and text in builtin_scenarios():
        path = Path(str(files("navlearn") / "data" / "scenarios" / f"{text}.yaml"))
    elif not path.is_file():
        raise ConfigError(
            f"unknown scenario {text!r}: not a file, and the built-in scenarios are {builtin_scenarios()}"
        )
    spec = read_yaml(path)
    if not isinstance(spec, dict):
        raise ConfigError(f"{path}: a scenario is a YAML mapping")
    with naming_file(path):
        return _from_spec(spec, path)


def _from_spec(spec: dict[str, Any], path: Path) -> Scenario:
    unknown = sorted(
        set(spec) - {"name", "map", "start", "goal", "obstacles", "time_limit", "robot", "movers"}, key=str
    )
    if unknown:
        raise ConfigError(f"{path}: unknown scenario field(s) {unknown}")
    for key in ("map", "start", "goal"):
        if key not in spec:
            raise ConfigError(f"{path}: missing scenario field {key!r}")
    if not isinstance(spec["map"], str):
        raise ConfigError(f"{path}: map must be a built-in map name or a path, got {spec['map']!r:.60}")
    map_ref = spec["map"]
    map_path = path.parent / map_ref  # relative to the scenario file, never to the cwd
    grid = resolve_map(map_ref if map_ref in BUILTIN_MAPS and not map_path.is_file() else map_path)
    items = spec.get("obstacles") or []
    if not isinstance(items, list):
        raise ConfigError(f"{path}: obstacles must be a list of {{circle: [x, y, r]}} or {{box: [x, y, w, h]}}")
    obstacles = []
    for i, item in enumerate(items):
        if not isinstance(item, dict) or len(item) != 1:
            raise ConfigError(f"{path}: obstacle {i} must be {{circle: [x, y, r]}} or {{box: [x, y, w, h]}}")
        kind, values = next(iter(item.items()))
        if kind not in ("circle", "box"):
            raise ConfigError(f"{path}: obstacle {i}: unknown kind {kind!r} (circle or box)")
        if not _all_numbers(values):
            raise ConfigError(f"{path}: obstacle {i}: bad values {values!r:.60} (numbers, not text or booleans)")
        numbers = [float(v) for v in values]
        if len(numbers) != (3 if kind == "circle" else 4):
            raise ConfigError(
                f"{path}: obstacle {i}: {kind} needs {'[x, y, r]' if kind == 'circle' else '[x, y, w, h]'}"
            )
        if kind == "circle":
            obstacles.append(Obstacle("circle", numbers[0], numbers[1], radius=numbers[2]))
        else:
            obstacles.append(Obstacle("box", numbers[0], numbers[1], width=numbers[2], height=numbers[3]))
    for key, form in (("start", "[x, y, heading]"), ("goal", "[x, y]")):  # text is a sequence too: '123'
        if not _all_numbers(spec.get(key)):  # would read as (1, 2, 3); true as 1.0, '5.6' as 5.6
            raise ConfigError(f"{path}: {key} must be a list of numbers {form}, got {spec.get(key)!r:.60}")
    if not _all_numbers([spec.get("time_limit", 120.0)]):
        raise ConfigError(f"{path}: time_limit must be a number [s], got {spec.get('time_limit')!r:.60}")
    start = tuple(float(v) for v in spec["start"])
    goal = tuple(float(v) for v in spec["goal"])
    time_limit = float(spec.get("time_limit", 120.0))
    scenario = Scenario(
        str(spec.get("name", path.stem)),
        grid,
        start,
        goal,
        tuple(obstacles),
        time_limit,
        _robot(str(spec.get("robot", "turtlebot3_burger")), path),
        _movers(spec.get("movers") or {}, path),
    )
    _check_on_map(scenario, path)
    _check_routes(scenario, path)
    return scenario


def _all_numbers(values: object) -> bool:
    """Whether `values` is a list of real numbers as YAML writes them (not booleans, not text)."""
    return isinstance(values, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _check_routes(scenario: Scenario, path: Path) -> None:
    """ConfigError naming the first leg of a scenario file's pedestrian route (the loop's closing
    leg too) or a cart's way that runs through a wall of its map: the person would press against
    the wall for the whole run, the cart pass through it."""
    walls = np.where(scenario.grid.data == 100, 254, 0).astype(np.uint8)
    legs = []
    for i, person in enumerate(scenario.movers.pedestrians):
        route = person.route
        closing = [(route[-1], route[0])] if len(route) > 2 else []  # two points: the same leg back
        legs += [
            (f"movers.pedestrians[{i}]: the route", a, b)
            for a, b in [*zip(route[:-1], route[1:], strict=True), *closing]
        ]
    legs += [(f"movers.carts[{i}]: the way", cart.a, cart.b) for i, cart in enumerate(scenario.movers.carts)]
    for what, a, b in legs:
        (ca, cb), _ = scenario.grid.world_to_cell(np.array([a, b], dtype=np.float64))
        if not line_traversable(walls, ca, cb):
            raise ConfigError(f"{path}: {what} from ({a[0]:g}, {a[1]:g}) to ({b[0]:g}, {b[1]:g}) runs through a wall")


def _check_on_map(scenario: Scenario, path: Path) -> None:
    """ConfigError naming the first obstacle centre or mover point of a scenario file that lies
    off its map (a typo there is otherwise a scenario without it)."""
    movers = scenario.movers
    points = [(f"obstacles[{i}]: the centre", (o.x, o.y)) for i, o in enumerate(scenario.obstacles)]
    points += [
        (f"movers.pedestrians[{i}]: the route point", p) for i, m in enumerate(movers.pedestrians) for p in m.route
    ]
    points += [(f"movers.carts[{i}]: the end", p) for i, m in enumerate(movers.carts) for p in (m.a, m.b)]
    points += [(f"movers.doors[{i}]: the closed centre", (m.x, m.y)) for i, m in enumerate(movers.doors)]
    for what, point in points:
        if not scenario.grid.world_to_cell(point)[1][0]:
            raise ConfigError(f"{path}: {what} {_off_map(scenario.grid, point)}")


def _off_map(grid: GridMap, point: Sequence[float]) -> str:
    """The words for `point` [m] off `grid`: its coordinates, and the map's extent where the map
    is not turned."""
    x0, y0, yaw = grid.origin
    h, w = (n * grid.resolution for n in grid.shape)
    extent = f" (x {x0:g} to {x0 + w:g} m, y {y0:g} to {y0 + h:g} m)" if yaw == 0 else ""
    return f"({point[0]:g}, {point[1]:g}) is off the map{extent}"


def _robot(name: str, path: Path) -> str:
    """A scenario file's robot: a profile name, or a profile YAML file, relative to the scenario's folder."""
    if name.endswith(PROFILE_SUFFIXES) and not Path(name).is_absolute():
        return str(path.parent / name)
    return name


def _movers(spec: Any, path: Path) -> MoverSet:
    """The `movers` section of a scenario file."""
    if not isinstance(spec, dict):
        raise ConfigError(f"{path}: movers must be a mapping with pedestrians, carts, doors, social")
    unknown = sorted(set(spec) - {"pedestrians", "carts", "doors", "social"}, key=str)
    if unknown:
        raise ConfigError(f"{path}: unknown movers field(s) {unknown}; known: carts, doors, pedestrians, social")
    kinds: dict[str, type] = {"pedestrians": Pedestrian, "carts": Cart, "doors": Door}
    items: dict[str, list[Any]] = {}
    for key in kinds:
        items[key] = spec.get(key) or []
        if not isinstance(items[key], list):
            raise ConfigError(f"{path}: movers.{key} must be a list of mappings")
        if len(items[key]) > MAX_MOVERS:  # the social force is quadratic in the pedestrians
            raise ConfigError(f"{path}: movers.{key} holds {len(items[key])}, at most {MAX_MOVERS}")
    built: dict[str, list[Any]] = {key: [] for key in kinds}
    try:
        for key, cls in kinds.items():
            for i, item in enumerate(items[key]):
                where = f"movers.{key}[{i}]"
                built[key].append(from_dict(cls, _tuples(item)))
        where = "movers.social"
        social = from_dict(SocialForceConfig, spec.get("social") or {})
    except (TypeError, ValueError) as exc:  # each names the mover it is about
        raise ConfigError(f"{path}: {where}: {exc}") from None
    return MoverSet(tuple(built["pedestrians"]), tuple(built["carts"]), tuple(built["doors"]), social)


def _tuples(item: Any) -> Any:
    """YAML lists as tuples (the movers' points and routes are tuples), recursively."""
    if isinstance(item, dict):
        return {k: _tuples(v) for k, v in item.items()}
    if isinstance(item, list):
        return tuple(_tuples(v) for v in item)
    return item


EVALUATION_STREAM = 0xE7A1_5EED
"""The second seed word of the generated maps of the evaluation suites (`random_scenario`'s
`stream`): every training set draws its maps from single integer seeds below 2^53 (the neural
planner's datasets `SPLIT_MAP_SEED_BASE[split] + seed 10^6 + index`, the learned DWA's splits
from 10^6), so none holds one of these (the random suite drew `default_rng(seed + i)`, i < runs:
seed 0's 100 maps were 100 of the neural planner's `quick` training maps)."""


def random_scenario(
    family: str,
    seed: int,
    *,
    min_length: float = 3.0,
    max_length: float = 10.0,
    n_obstacles: int = 0,
    robot: str = "turtlebot3_burger",
    map_size: tuple[float, float] = (12.0, 9.6),
    stream: int | None = None,
) -> Scenario:
    """A seeded scenario on a generated map of `family` (see `sample_scenario`), drawn from
    `default_rng(seed)`, or with `stream` from `default_rng([seed, stream])`: another namespace
    (`EVALUATION_STREAM` for the evaluation suites, whose maps no training set may hold)."""
    rng = np.random.default_rng(seed if stream is None else [seed, stream])
    grid = generate_map(MapGenConfig.for_family(family, width_m=map_size[0], height_m=map_size[1]), rng)
    return sample_scenario(grid, rng, f"{family}_{seed}", min_length, max_length, n_obstacles, robot)


def sample_scenario(
    grid: GridMap,
    rng: np.random.Generator,
    name: str,
    min_length: float = 3.0,
    max_length: float = 10.0,
    n_obstacles: int = 0,
    robot: str = "turtlebot3_burger",
) -> Scenario:
    """A scenario on `grid`: start and goal on cells with room for the robot (cost < 128 with
    the robot's radius + 5 cm), an A* route between min_length and max_length [m], the start
    facing along the route, `n_obstacles` unmapped circles beside the route (never cutting it off),
    and a time limit of max(60 s, 4 x route / v_max)."""
    profile = robot_profile(robot)
    costmap = Costmap.from_grid(grid, robot_radius=profile.radius + 0.05)
    planner = AStarPlanner(AStarConfig())
    free = np.argwhere(costmap.data < 128)
    if len(free) < 2:
        raise ConfigError(f"map {grid.name!r} has no room for a {profile.radius} m robot")
    for _ in range(500):
        a, b = free[rng.integers(len(free), size=2)]
        result = planner.plan_cells(costmap, a, b)
        if not result.ok or not min_length <= result.length_m <= max_length:
            continue
        path = result.path
        heading = float(np.arctan2(*(path[min(5, len(path) - 1)] - path[0])[::-1]))
        obstacles = _obstacles_beside(path, n_obstacles, rng, costmap, planner, profile.radius)
        if obstacles is None:
            continue
        limit = max(60.0, 4.0 * result.length_m / profile.v_max)
        return Scenario(name, grid, (*path[0], heading), tuple(path[-1]), obstacles, limit, robot)
    raise ConfigError(f"no start/goal pair with a {min_length}-{max_length} m route found on map {grid.name!r}")


def _obstacles_beside(
    path: np.ndarray, n: int, rng: np.random.Generator, costmap: Costmap, planner: AStarPlanner, radius: float
) -> tuple[Obstacle, ...] | None:
    """n circles 0.1-0.2 m in radius centred 0.25-0.5 m to either side of the route, away from
    its ends, such that A* on the map with them still reaches the goal; None if that fails."""
    if n == 0:
        return ()
    for _ in range(20):
        obstacles = []
        for u in rng.uniform(0.25, 0.75, size=n):
            point, normal = route_point(path, float(u))
            centre = point + normal * rng.choice([-1, 1]) * rng.uniform(0.25, 0.5)
            obstacles.append(
                Obstacle("circle", float(centre[0]), float(centre[1]), radius=float(rng.uniform(0.1, 0.2)))
            )
        occ = costmap.data >= 253
        rows, cols = np.indices(costmap.shape)
        centres = costmap.cell_to_world(np.stack([rows.ravel(), cols.ravel()], axis=1))
        for ob in obstacles:
            grown = Obstacle("circle", ob.x, ob.y, radius=ob.radius + radius + 0.05)
            occ = occ | grown.covers(centres).reshape(costmap.shape)
        blocked = Costmap(np.where(occ, 254, costmap.data).astype(np.uint8), costmap.resolution, costmap.origin)
        if planner.plan(blocked, path[0], path[-1]).ok:
            return tuple(obstacles)
    return None


BARN_START = (-2.0, 3.0, np.pi / 2)
"""BARN's start pose in its world frame: 2 m before the grid, facing it (+y)."""
BARN_GOAL = (-2.0, 13.0)
"""BARN's goal: beyond the grid."""
BARN_TIME_LIMIT = 100.0
"""BARN's time limit [s]."""
BARN_EXTENT_Y = (1.0, 15.0)
"""y range [m] of the embedding: the grid (5.1 to 9.6 m) plus room for the start and goal."""


def barn_scenario(grid_file: str | Path, resolution: float = 0.05) -> Scenario:
    """A BARN world as a scenario: the 30 x 30 grid (0.15 m cells, BARN's world frame)
    upsampled to `resolution` and embedded in a corridor x in [-4.5, 0] m, y in [1, 15] m whose
    side walls continue the grid's and whose ends are closed, start and goal as BARN defines
    them, the Jackal profile and BARN's 100 s limit."""
    from navlearn.maps.io import BARN_ORIGIN, BARN_RESOLUTION, read_barn_grid

    barn = read_barn_grid(grid_file)
    factor = round(BARN_RESOLUTION / resolution)
    if not np.isclose(factor * resolution, BARN_RESOLUTION):
        raise ConfigError(f"resolution must divide BARN's 0.15 m cells, got {resolution}")
    fine = np.kron(barn.occupied, np.ones((factor, factor), bool))
    x0, y_grid = BARN_ORIGIN[0], BARN_ORIGIN[1]
    y_lo, y_hi = BARN_EXTENT_Y
    rows = round((y_hi - y_lo) / resolution)
    cols = fine.shape[1]
    occ = np.zeros((rows, cols), bool)
    r0 = round((y_grid - y_lo) / resolution)
    occ[r0 : r0 + fine.shape[0]] = fine
    wall = factor  # one BARN cell thick
    occ[:, :wall] = occ[:, -wall:] = True
    occ[:wall] = occ[-wall:] = True
    grid = GridMap.from_occupancy(occ, resolution, (x0, y_lo, 0.0), name=f"barn_{Path(grid_file).stem}")
    return Scenario(grid.name, grid, BARN_START, BARN_GOAL, (), BARN_TIME_LIMIT, "jackal")
