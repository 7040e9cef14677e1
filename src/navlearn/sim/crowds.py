"""Seeded movers for a scenario: walkers across and along the robot's route, crowds with groups,
and DynaBARN-style movers on BARN worlds. Every draw comes from the caller's Generator, so a
scenario key and its seed give the same movers every time.

Pedestrians walk A* routes on the true grid (inflated by their radius + 0.1 m) between their
two end points, there and back, with waypoints every ~1 m; desired speeds ~ N(1.34, 0.26) m/s
(Helbing & Molnar 1995) clipped to [0.6, 1.8]; radius 0.2-0.3 m. Nobody starts within
`START_CLEARANCE` of the robot's start or on its goal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from navlearn.config import check_range, fits
from navlearn.control.kinematics import robot_profile
from navlearn.errors import ConfigError
from navlearn.geometry import arc_lengths, route_point
from navlearn.maps import Costmap, GridMap
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.sim.movers import Cart, MoverSet, Pedestrian, SocialForceConfig
from navlearn.sim.scenarios import Scenario
from navlearn.sim.world import World

START_CLEARANCE = 1.0
"""No mover starts closer than this to the robot's start or goal [m]."""
WAYPOINT_SPACING = 1.0
"""Distance between a pedestrian's waypoints along its route [m]."""


class _Routes:
    """A* routes for pedestrians on a scenario's true grid."""

    def __init__(self, scenario: Scenario) -> None:
        world = World(scenario.grid, scenario.obstacles)
        self.grid = GridMap.from_occupancy(world.true_occupied, scenario.grid.resolution, scenario.grid.origin)
        self.costmap = Costmap.from_grid(self.grid, robot_radius=0.4, inflation_radius=0.4)
        self.free = np.argwhere(self.costmap.data < 128)
        self.free_xy = self.costmap.cell_to_world(self.free) if len(self.free) else np.zeros((0, 2))
        self.planner = AStarPlanner(AStarConfig())
        self.avoid = np.array([scenario.start[:2], scenario.goal], dtype=np.float64)

    def usable(self, xy: NDArray[np.float64]) -> bool:
        """Whether a pedestrian may stand at xy: free with room, away from the robot's start and goal."""
        cells, inside = self.costmap.spec.world_to_cell(xy)
        if not inside[0] or self.costmap.data[cells[0, 0], cells[0, 1]] >= 128:
            return False
        return bool(np.hypot(*(self.avoid - xy).T).min() >= START_CLEARANCE)

    def random_point(self, rng: np.random.Generator) -> NDArray[np.float64]:
        return self.free_xy[rng.integers(len(self.free_xy))]

    def snap(self, xy: NDArray[np.float64], reach: float = 0.75) -> NDArray[np.float64] | None:
        """The usable point nearest xy within `reach` [m] (None: none)."""
        d = np.hypot(*(self.free_xy - xy).T)
        for i in np.argsort(d)[: int(np.count_nonzero(d <= reach))]:
            if self.usable(self.free_xy[i]):
                return self.free_xy[i]
        return None

    def route(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[tuple[float, float], ...] | None:
        """Waypoints from a to b and back (None: no route)."""
        result = self.planner.plan(self.costmap, a, b)
        if not result.ok or result.length_m < 1.0:
            return None
        path = result.path
        arc = arc_lengths(path)
        marks = np.linspace(0.0, arc[-1], max(2, int(np.ceil(arc[-1] / WAYPOINT_SPACING)) + 1))
        way = path[np.minimum(np.searchsorted(arc, marks), len(path) - 1)]
        there_and_back = np.vstack([way, way[-2:0:-1]])
        return tuple((float(x), float(y)) for x, y in there_and_back)


def _pedestrian(rng: np.random.Generator, route: tuple[tuple[float, float], ...], group: int = -1) -> Pedestrian:
    speed = float(np.clip(rng.normal(1.34, 0.26), 0.6, 1.8))
    return Pedestrian(route, speed, float(rng.uniform(0.2, 0.3)), group)


def _robot_route(scenario: Scenario) -> NDArray[np.float64]:
    """The A* route of the robot on the known map (what its walkers cross)."""
    costmap = Costmap.from_grid(scenario.grid, robot_radius=robot_profile(scenario.robot).radius)
    result = AStarPlanner(AStarConfig()).plan(costmap, scenario.start[:2], scenario.goal)
    return result.path if result.ok else np.array([scenario.start[:2], scenario.goal], dtype=np.float64)


def with_walkers(
    scenario: Scenario,
    n: int,
    rng: np.random.Generator,
    react: bool = True,
    notice: float | None = None,
    distracted: float = 0.0,
) -> Scenario:
    """The scenario with n pedestrians: in turn one crossing the robot's route (from 0.8-3 m on one
    side to 0.8-3 m on the other), one walking it against the robot (from near its goal toward
    its start) and one walking between random points; a kind that cannot be placed in 10 tries
    (no room to cross a corridor) gives way to the next. Ends snap to the nearest usable point
    within 0.75 m. `react`, `notice` and `distracted` as `with_crowd`."""
    routes, robot_route = _Routes(scenario), _robot_route(scenario)
    people: list[Pedestrian] = []
    for attempt in range(50 * max(n, 1)):
        if len(people) == n:
            break
        kind = (len(people) + attempt // 10) % 3  # a kind that keeps failing gives way to the next
        if kind == 0:
            centre, normal = route_point(robot_route, float(rng.uniform(0.2, 0.8)))
            a = centre + normal * rng.uniform(0.8, 3.0)
            b = centre - normal * rng.uniform(0.8, 3.0)
        elif kind == 1:
            a = route_point(robot_route, float(rng.uniform(0.85, 1.0)))[0] + rng.normal(0.0, 0.5, 2)
            b = route_point(robot_route, float(rng.uniform(0.0, 0.15)))[0] + rng.normal(0.0, 0.5, 2)
        else:
            a, b = routes.random_point(rng), routes.random_point(rng)
        start, end = routes.snap(a), routes.snap(b)
        if start is None or end is None or _crowded(people, start):
            continue
        route = routes.route(start, end)
        if route is not None:
            people.append(_pedestrian(rng, route))
    social = SocialForceConfig(react_to_robot=react, notice_distance=notice)
    movers = MoverSet(_distract(people, distracted, rng), social=social)
    return replace(scenario, name=f"{scenario.name}+{len(people)}walkers", movers=movers)


def walker_range(owner: str, walkers: Sequence[int]) -> tuple[int, int]:
    """`walkers` as (low, high) ints, or a ConfigError naming `owner` unless 0 <= low <= high <= 100."""
    whole = isinstance(walkers, tuple | list) and all(fits(int, n) for n in walkers)  # 1.7 was 1
    if not whole or len(walkers) != 2 or not 0 <= walkers[0] <= walkers[1] <= 100:
        raise ConfigError(f"{owner} must be (low, high) integers with 0 <= low <= high <= 100, got {walkers!r:.60}")
    return int(walkers[0]), int(walkers[1])


def with_walker_count(
    scenario: Scenario, walkers: tuple[int, int], seed: int, react: bool = True, distracted: float = 0.0
) -> Scenario:
    """The scenario with low..high pedestrians (`walkers`, both included; `with_walkers`), their
    number and routes drawn from `seed` (the scenario's own: the same crowd for every planner)."""
    if walkers[1] <= 0:
        return scenario
    rng = np.random.default_rng(seed)
    return with_walkers(scenario, int(rng.integers(walkers[0], walkers[1] + 1)), rng, react, distracted=distracted)


def with_crowd(
    scenario: Scenario,
    n: int,
    rng: np.random.Generator,
    react: bool = True,
    notice: float | None = None,
    distracted: float = 0.0,
) -> Scenario:
    """The scenario with n pedestrians between random points of the map, a third of them in
    groups of 2 or 3 sharing a route (members start 0.7 m apart across it). They give way to the
    robot (`react`) once within `notice` [m] (None: any distance), except a `distracted`
    fraction of them (`_distract`), who never do."""
    routes = _Routes(scenario)
    people: list[Pedestrian] = []
    group = 0
    for _ in range(50 * max(n, 1)):
        if len(people) >= n:
            break
        a, b = routes.random_point(rng), routes.random_point(rng)
        if not (routes.usable(a) and routes.usable(b)) or _crowded(people, a):
            continue
        route = routes.route(a, b)
        if route is None:
            continue
        size = int(rng.integers(2, 4)) if rng.random() < 1 / 3 and n - len(people) >= 2 else 1
        size = min(size, n - len(people))
        start, ahead = np.array(route[0]), np.array(route[1])
        side = (ahead - start)[::-1] * (-1, 1) / max(float(np.hypot(*(ahead - start))), 1e-9)
        members: list[Pedestrian] = []
        for k in range(size):
            offset = side * 0.7 * (k - (size - 1) / 2)
            first = start + offset
            if not routes.usable(first) or _crowded(people, first):
                break
            own = ((float(first[0]), float(first[1])), *route[1:])
            members.append(_pedestrian(rng, own, group if size > 1 else -1))
        if len(members) == size:
            people += members
            group += size > 1
    social = SocialForceConfig(react_to_robot=react, notice_distance=notice)
    movers = MoverSet(_distract(people, distracted, rng), social=social)
    return replace(scenario, name=f"{scenario.name}+{len(people)}crowd", movers=movers)


def with_barn_movers(
    scenario: Scenario,
    rng: np.random.Generator,
    react: bool = False,
    notice: float | None = None,
    distracted: float = 0.0,
) -> Scenario:
    """A BARN world with DynaBARN-style movers in its open space before and after the obstacle
    field: a pedestrian crossing left to right and back in each (y 4.2-4.8 m and 10-12.5 m of
    BARN's frame), ignoring the robot unless `react`, and 1-2 carts 0.6 x 0.4 m shuttling across at 0.2-0.8 m/s
    (y 10.3-12 m); `notice` and `distracted` as `with_crowd`."""
    routes = _Routes(scenario)
    x_lo, x_hi = -3.6, -0.9
    people: list[Pedestrian] = []
    carts: list[Cart] = []
    for y_lo, y_hi in ((4.2, 4.8), (10.0, 12.5)):
        for _ in range(40):
            y = float(rng.uniform(y_lo, y_hi))
            ends = [np.array([x_lo, y]), np.array([x_hi, y + rng.uniform(-0.5, 0.5)])]
            if rng.random() < 0.5:
                ends.reverse()
            a, b = routes.snap(ends[0]), routes.snap(ends[1])
            route = routes.route(a, b) if a is not None and b is not None and not _crowded(people, a) else None
            if route is not None:
                people.append(_pedestrian(rng, route))
                break
    for _ in range(int(rng.integers(1, 3))):
        y = float(rng.uniform(10.3, 12.0))
        speed, phase = float(rng.uniform(0.2, 0.8)), float(rng.uniform(0.0, 3.0))
        carts.append(Cart((x_lo + 0.3, y), (x_hi - 0.3, y), speed, 0.6, 0.4, phase))
    social = SocialForceConfig(react_to_robot=react, notice_distance=notice)
    movers = MoverSet(_distract(people, distracted, rng), tuple(carts), social=social)
    return replace(scenario, name=f"{scenario.name}+movers", movers=movers)


def _distract(people: list[Pedestrian], fraction: float, rng: np.random.Generator) -> tuple[Pedestrian, ...]:
    """The people with round(fraction * count) of them, drawn at random, `distracted`. Draws
    from `rng` only when some are, after everything else: a crowd without distracted people
    is the same as before this option."""
    check_range("crowds", "distracted", fraction, 0.0, 1.0)
    count = round(fraction * len(people))
    if count == 0:
        return tuple(people)
    chosen = set(rng.choice(len(people), count, replace=False).tolist())
    return tuple(replace(p, distracted=True) if i in chosen else p for i, p in enumerate(people))


def _crowded(people: list[Pedestrian], xy: NDArray[np.float64]) -> bool:
    """Whether xy is within 0.8 m of another pedestrian's start."""
    return any(np.hypot(xy[0] - p.route[0][0], xy[1] - p.route[0][1]) < 0.8 for p in people)
