"""Moving obstacles: pedestrians driven by the social-force model, carts, sliding and hinged doors.

A scenario's `MoverSet` says who moves and how; `Movers` is their state during an episode,
stepped with the robot every control period. Everything is deterministic: the randomness of a
crowd is drawn once, when its `MoverSet` is built (`navlearn.sim.crowds`), from the scenario's seed.

- `Pedestrian`: a disc that walks its route of waypoints in a loop, steered by the social
  force (`navlearn.sim._social_force`: Helbing & Molnar 1995 with the pedestrian interaction of
  Moussaid et al. 2009 and the group forces of Moussaid et al. 2010), toward its next waypoint,
  away from walls, boxes and the other pedestrians, held together with its group, and (with
  `SocialForceConfig.react_to_robot`, unless the person is `distracted`) treating the robot as
  one more pedestrian.
- `Cart`: a box shuttling at constant speed back and forth between two points, facing along
  the line; it reacts to nothing.
- `Door`: a door leaf that starts opening at a given time and either slides its own width along
  its axis or, hinged at one end, swings open by a given angle.

The robot senses movers only through its lidar (they occlude, `Lidar.scan`); a footprint that
overlaps one is a collision with a mover.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt

from navlearn.config import check_finite, check_range
from navlearn.errors import ConfigError
from navlearn.maps.grid import GridSpec
from navlearn.sim import _kernels, _social_force

MIN_SOCIAL_STEP = 0.001
"""Shortest social-force integration step [s]: 100 steps per 0.1 s control period (the default
0.025 s takes 4); the cost grows with 1 / step (at 1e-9 s one period never ended)."""


@dataclass(frozen=True)
class SocialForceConfig:
    """Parameters of the social-force model, with the published values."""

    tau: float = 0.5
    """Relaxation time of the goal force [s] (Helbing & Molnar 1995)."""
    interaction_strength: float = 4.5
    """A of the pedestrian interaction [m/s^2] (Moussaid et al. 2009, fitted to experiments)."""
    gamma: float = 0.35
    """gamma of the interaction range B = gamma |D| [-] (Moussaid et al. 2009)."""
    lambda_velocity: float = 2.0
    """lambda, weight of the relative velocity in D [s] (Moussaid et al. 2009)."""
    n: float = 2.0
    """n, angular width of the sideways force [-] (Moussaid et al. 2009)."""
    n_prime: float = 3.0
    """n', angular width of the decelerating force [-] (Moussaid et al. 2009)."""
    wall_strength: float = 10.0
    """U0 of the wall potential [m^2/s^2] (Helbing & Molnar 1995)."""
    wall_range: float = 0.2
    """R of the wall potential [m] (Helbing & Molnar 1995)."""
    group_coherence: float = 3.0
    """beta_c, pull toward the group's centre of mass [m/s^2] (Moussaid et al. 2010: beta_2 = 3)."""
    group_repulsion: float = 1.0
    """beta_r, push between group members closer than group_distance [m/s^2] (Moussaid et al.
    2010: beta_3 = 1)."""
    group_distance: float = 0.55
    """d0, centre distance under which group members repel [m] (Moussaid et al. 2010)."""
    max_speed_factor: float = 1.3
    """Speed cap as a multiple of the desired speed [-] (Helbing & Molnar 1995: v_max = 1.3 v0)."""
    step: float = 0.025
    """Integration step [s], 0.001..1; the control period is split into steps no longer than this."""
    waypoint_radius: float = 0.3
    """Distance to a waypoint at which a pedestrian heads for the next one [m]."""
    react_to_robot: bool = True
    """Whether pedestrians treat the robot as a pedestrian (yield to it) or ignore it."""
    notice_distance: float | None = None
    """With `react_to_robot`, the distance between centres [m] under which a pedestrian notices
    the robot (a distracted walker); None: from any distance."""

    def __post_init__(self) -> None:
        check_finite("SocialForceConfig", self)
        for name in ("tau", "gamma", "wall_range", "waypoint_radius", "max_speed_factor"):
            check_range("SocialForceConfig", name, getattr(self, name), 0.0, low_open=True)
        check_range("SocialForceConfig", "step", self.step, MIN_SOCIAL_STEP, 1.0)
        for name in ("interaction_strength", "lambda_velocity", "n", "n_prime", "wall_strength"):
            check_range("SocialForceConfig", name, getattr(self, name), 0.0)
        for name in ("group_coherence", "group_repulsion", "group_distance"):
            check_range("SocialForceConfig", name, getattr(self, name), 0.0)
        if self.notice_distance is not None:
            check_range("SocialForceConfig", "notice_distance", self.notice_distance, 0.0, low_open=True)

    def robot_notice(self) -> float:
        """The kernel's `notice`: the distance [m] under which pedestrians react to the robot
        (inf: always, -1: never)."""
        if not self.react_to_robot:
            return -1.0
        return np.inf if self.notice_distance is None else self.notice_distance

    def params(self) -> NDArray[np.float64]:
        """The kernel's parameter vector (`_social_force.social_forces`)."""
        return np.array(
            [
                self.tau,
                self.interaction_strength,
                self.gamma,
                self.lambda_velocity,
                self.n,
                self.n_prime,
                self.wall_strength,
                self.wall_range,
                self.group_coherence,
                self.group_repulsion,
                self.group_distance,
            ]
        )


def _point(owner: str, name: str, value: tuple[float, ...]) -> None:
    """ConfigError unless `value` is a point [x, y] of finite numbers [m]."""
    if not isinstance(value, tuple | list) or len(value) != 2:
        raise ConfigError(f"{owner}.{name} must be a point [x, y], got {value!r}")
    for v in value:
        check_range(owner, name, v)


@dataclass(frozen=True)
class Pedestrian:
    """A person walking `route` (waypoints [m], in a loop) from its first waypoint; a route of
    one waypoint is a person standing there (its goal force holds it within a few cm: others walk
    around it)."""

    route: tuple[tuple[float, float], ...]
    speed: float = 1.34
    """Desired walking speed v0 [m/s] (Helbing & Molnar 1995: mean 1.34, std 0.26)."""
    radius: float = 0.25
    """Body radius [m] (shoulder width ~0.45-0.5 m)."""
    group: int = -1
    """Group id: members of a group walk together (-1: alone)."""
    distracted: bool = False
    """Whether this person never notices the robot (on a phone, in conversation), whatever
    `SocialForceConfig.react_to_robot` says of the others."""

    def __post_init__(self) -> None:
        if not isinstance(self.route, tuple | list) or not self.route:
            raise ConfigError(f"Pedestrian.route needs a list of waypoints [[x, y], ...], got {self.route!r:.60}")
        for p in self.route:
            _point("Pedestrian", "route", p)
        check_range("Pedestrian", "speed", self.speed, 0.0, 3.0)
        check_range("Pedestrian", "radius", self.radius, 0.05, 1.0)
        check_range("Pedestrian", "group", self.group, -1)
        if not isinstance(self.distracted, bool):
            raise ConfigError(f"Pedestrian.distracted must be true or false, got {self.distracted!r}")


@dataclass(frozen=True)
class Cart:
    """A box `length` x `width` [m] shuttling between a and b [m] at `speed` [m/s], starting
    `phase` [m] along the way from a."""

    a: tuple[float, float]
    b: tuple[float, float]
    speed: float = 0.5
    length: float = 0.9
    width: float = 0.6
    phase: float = 0.0

    def __post_init__(self) -> None:
        _point("Cart", "a", self.a)
        _point("Cart", "b", self.b)
        if np.hypot(self.b[0] - self.a[0], self.b[1] - self.a[1]) < 1e-6:
            raise ConfigError(f"Cart: a and b must differ, got {self.a} twice")
        check_range("Cart", "speed", self.speed, 0.0, 5.0)
        check_range("Cart", "length", self.length, 0.0, 5.0, low_open=True)
        check_range("Cart", "width", self.width, 0.0, 5.0, low_open=True)
        check_range("Cart", "phase", self.phase, 0.0)

    def box(self, t: float) -> tuple[float, float, float, float, float]:
        """(x, y, heading, half length, half width) at time t [s]: a triangle wave along a-b."""
        d = np.subtract(self.b, self.a)
        span = float(np.hypot(*d))
        u = (self.speed * t + self.phase) % (2.0 * span)
        s = u if u <= span else 2.0 * span - u
        x, y = np.add(self.a, d * (s / span))
        return float(x), float(y), float(np.arctan2(d[1], d[0])), self.length / 2, self.width / 2


@dataclass(frozen=True)
class Door:
    """A door leaf `width` x `thickness` [m], closed centred at (x, y) along `heading` [rad]. From
    `opens_at` [s] it opens at `speed` [m/s] and stays open: with `swing` 0 it slides along
    +heading by its width; otherwise it is hinged at its -heading end and turns by `swing` [rad]
    (positive counter-clockwise), its free end moving at `speed`."""

    x: float
    y: float
    heading: float = 0.0
    width: float = 0.9
    thickness: float = 0.05
    opens_at: float = 0.0
    speed: float = 0.3
    swing: float = 0.0

    def __post_init__(self) -> None:
        check_finite("Door", self)
        check_range("Door", "width", self.width, 0.0, 5.0, low_open=True)
        check_range("Door", "thickness", self.thickness, 0.0, 1.0, low_open=True)
        check_range("Door", "opens_at", self.opens_at, 0.0)
        check_range("Door", "speed", self.speed, 0.0, 5.0, low_open=True)
        check_range("Door", "swing", self.swing, -np.pi, np.pi)

    def box(self, t: float) -> tuple[float, float, float, float, float]:
        """(x, y, heading, half length, half width) at time t [s]."""
        opened = max(0.0, t - self.opens_at) * self.speed  # [m] the free end has travelled
        c, s = np.cos(self.heading), np.sin(self.heading)
        if self.swing == 0.0:
            slide = min(opened, self.width)
            return self.x + slide * c, self.y + slide * s, self.heading, self.width / 2, self.thickness / 2
        angle = self.heading + np.copysign(min(opened / self.width, abs(self.swing)), self.swing)
        hinge_x, hinge_y = self.x - self.width / 2 * c, self.y - self.width / 2 * s
        centre_x = hinge_x + self.width / 2 * np.cos(angle)
        centre_y = hinge_y + self.width / 2 * np.sin(angle)
        return float(centre_x), float(centre_y), float(angle), self.width / 2, self.thickness / 2


@dataclass(frozen=True)
class MoverSet:
    """Who moves in a scenario (module docstring)."""

    pedestrians: tuple[Pedestrian, ...] = ()
    carts: tuple[Cart, ...] = ()
    doors: tuple[Door, ...] = ()
    social: SocialForceConfig = field(default_factory=SocialForceConfig)

    def __bool__(self) -> bool:
        return bool(self.pedestrians or self.carts or self.doors)


class Movers:
    """The movers of one episode on a world's true occupancy grid (for the pedestrians' walls)."""

    def __init__(self, movers: MoverSet, occupied: NDArray[np.bool_], spec: GridSpec) -> None:
        self.spec = movers
        peds = movers.pedestrians
        self.time = 0.0
        self.radii = np.array([p.radius for p in peds], dtype=np.float64)
        self.v0 = np.array([p.speed for p in peds], dtype=np.float64)
        self.groups = np.array([p.group for p in peds], dtype=np.int64)
        self.pos = np.array([p.route[0] for p in peds], dtype=np.float64).reshape(-1, 2)
        self.vel = np.zeros_like(self.pos)
        self.routes = [np.asarray(p.route, dtype=np.float64) for p in peds]
        self.target = np.array([min(1, len(r) - 1) for r in self.routes], dtype=np.int64)
        self._params = movers.social.params()
        self._notice = np.array([-1.0 if p.distracted else movers.social.robot_notice() for p in peds])
        """Each pedestrian's `social_forces` notice distance [m]."""
        ox, oy, yaw = spec.origin
        self._grid = np.array([ox, oy, np.cos(yaw), np.sin(yaw), spec.resolution, spec.resolution / 2])
        self._walls = _nearest_walls(occupied, spec) if peds else np.full((1, 1, 2), np.nan)

    def discs(self) -> NDArray[np.float64]:
        """People as discs (P, 3): x, y, radius [m]."""
        return np.column_stack([self.pos, self.radii])

    def boxes(self) -> NDArray[np.float64]:
        """Carts and doors now (R, 5): x, y, heading, half length, half width [m, rad]."""
        return self.boxes_at(self.time)

    def boxes_at(self, t: float) -> NDArray[np.float64]:
        """Carts and doors at time t [s] (R, 5)."""
        boxes = [c.box(t) for c in self.spec.carts] + [d.box(t) for d in self.spec.doors]
        return np.array(boxes, dtype=np.float64).reshape(-1, 5)

    def step(self, dt: float, robot: NDArray[np.float64]) -> None:
        """Advance dt [s]; robot (5,): x, y, vx, vy [m, m/s] and radius [m] of the robot now."""
        if len(self.pos):
            social = self.spec.social
            n = max(1, int(np.ceil(dt / social.step - 1e-9)))
            h = dt / n
            cap = social.max_speed_factor * self.v0
            for i in range(n):
                rects = self.boxes_at(self.time + i * h)
                targets = np.array([r[k] for r, k in zip(self.routes, self.target, strict=True)])
                force = _social_force.social_forces(
                    self.pos, self.vel, self.v0, targets, self.groups, robot,
                    self._notice, self._walls, self._grid, rects, self._params,
                )  # fmt: skip
                _social_force.integrate(self.pos, self.vel, force, cap, h)
            self._advance_waypoints()
        self.time += dt

    def _advance_waypoints(self) -> None:
        radius = self.spec.social.waypoint_radius
        for i, route in enumerate(self.routes):
            if len(route) > 1 and np.hypot(*(route[self.target[i]] - self.pos[i])) < radius:
                self.target[i] = (self.target[i] + 1) % len(route)

    def distances(self, xy: NDArray[np.float64], radius: float) -> tuple[float, float]:
        """(surface distance [m] from a disc of `radius` at xy (2,) to the nearest person,
        to the nearest mover of any kind); inf with none; negative when overlapping."""
        people = np.inf
        if len(self.pos):
            people = float((np.hypot(*(self.pos - xy).T) - self.radii).min()) - radius
        boxes = self.boxes()
        nearest = people
        if len(boxes):
            nearest = min(nearest, float(_kernels.rect_distances(np.asarray(xy, float)[None], boxes).min()) - radius)
        return people, nearest


def _nearest_walls(occupied: NDArray[np.bool_], spec: GridSpec) -> NDArray[np.float64]:
    """World xy (rows, cols, 2) [m] of the occupied cell centre nearest each cell (NaN: none)."""
    if not occupied.any():
        return np.full((*occupied.shape, 2), np.nan)
    _, (rows, cols) = distance_transform_edt(~occupied, return_indices=True)
    return spec.cell_to_world(np.stack([rows, cols], axis=-1)).reshape(*occupied.shape, 2)
