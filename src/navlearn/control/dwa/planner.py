"""The conventional DWA local planner (the paper's baseline and the expert of the learned DWA).

Each cycle: dynamic window -> fixed lattice of n_v x n_w candidates -> constant-command rollouts
(K, T, 3) -> critics (the table of `DWAConfig.critics`: obstacle, goal, speed, path and the
teacher's smoothness, `navlearn.control.dwa.critics`) -> raw cost matrix (K, C) and validity mask
-> selector (min-max normalisation, weighted sum, argmin over the valid candidates). Valid =
collision-free over the horizon (clearance > safety_margin at every rollout point) and able to
stop within the clearance (v^2 / (2 acc_v) <= minimum clearance, Fox et al.'s admissible
velocities). A robot already within the margin may take any move that does not bring
it closer than it is. `evaluate` exposes these objects (a `DWACycle`); the learned selector
reuses them and replaces only the selection.

Special cases, in order: within goal_tolerance of the goal the command is (0, 0) (mode "goal");
when no candidate is valid the recovery rotates in place toward the lookahead point, w =
recovery_gain x heading error within the window, v = 0 (mode "recovery"; a circular robot cannot
collide by turning in place).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navlearn.config import check_kinds, check_range
from navlearn.control.base import Command, RobotState, Scan
from navlearn.control.dwa import _kernels
from navlearn.control.dwa.critics import Critic
from navlearn.control.dwa.fused import kernels
from navlearn.control.dwa.selector import valid_argmin
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile
from navlearn.errors import ConfigError, InputError
from navlearn.geometry import arc_lengths, wrap_angle
from navlearn.registry import CRITICS

MAX_GOAL_TOLERANCE = 1.0
"""Largest goal tolerance [m] (BARN's success radius): a larger one ends a run as a success
before the robot has come near its goal (15 meant as cm: at the start)."""
DWA_CRITICS = ("obstacle", "goal", "speed", "path", "smooth_v", "smooth_w")
"""The critics of the default table, in column order: the paper's four, then the teacher's
smoothness (weight 0 in the DWA): the learned DWA's `paper` observation (511 values)."""
MOTION_CRITICS = (*DWA_CRITICS, "dynamic", "mover_distance", "mover_time")
"""The learned DWA's `motion` observation: the default table plus the dynamic critic (which the
teacher then weighs) and, per candidate, the predicted closest approach to the movers and its time
(7 + 63 x 11 = 700 values)."""
OBSERVATION_VARIANTS = {"paper": DWA_CRITICS, "motion": MOTION_CRITICS}
"""Critic tables by the name of the observation they give the learned DWA (`--dwa-config NAME`)."""


MAX_ROLLOUT_POINTS = 1000
"""Most points per candidate's rollout (horizon / rollout_dt; 17 by default): a bound on the
cycle's arrays, 63 candidates x points x beams."""


@dataclass(frozen=True)
class DWAConfig:
    """DWA settings."""

    n_v: int = 7
    """Linear-velocity samples of the lattice [-]."""
    n_w: int = 9
    """Angular-velocity samples of the lattice [-]."""
    horizon: float = 1.7
    """Rollout horizon [s]."""
    rollout_dt: float = 0.1
    """Time between rollout points [s]."""
    critics: tuple[str, ...] = DWA_CRITICS
    """The critics summed, by their names in `navlearn.registry.CRITICS`, in column order; those
    with a feature name are the learned DWA's observed costs, in this order."""
    critic_settings: dict[str, dict[str, float]] = field(default_factory=dict)
    """Per critic, its "weight" [-] and parameters where they differ from the table's defaults,
    e.g. {"speed": {"weight": 0.2}, "goal": {"heading_weight": 0.3}}; finite, >= 0."""
    lookahead: float = 0.6
    """Arc length along the path from its closest point to the lookahead target [m], at least."""
    lookahead_time: float = 0.6
    """The lookahead is at least the robot's top speed times this [s]: the goal critic pulls a
    rollout's end toward the target, so a target nearer than v_max x horizon caps the speed the
    DWA prefers at about lookahead / horizon (0.35 m/s at the defaults). 0.6 s leaves the
    TurtleBot3 (0.22 m/s) and BARN's Jackal (0.5 m/s) at 0.6 m and gives the Jackal at its real
    2 m/s 1.2 m."""
    safety_margin: float = 0.02
    """Clearance below which a rollout point counts as a collision [m]."""
    clearance_cap: float = 1.0
    """Clearances beyond this do not change the obstacle cost [m]."""
    path_window: float = 2.0
    """Length of path after the closest point used by the path critic [m]."""
    goal_tolerance: float = 0.15
    """Distance to the goal that counts as arrived [m]."""
    recovery_gain: float = 1.5
    """Angular speed per radian of heading error in recovery [1/s]."""

    def __post_init__(self) -> None:
        check_kinds("DWAConfig", self)
        check_range("DWAConfig", "n_v", self.n_v, 1, 50)
        check_range("DWAConfig", "n_w", self.n_w, 1, 50)
        check_range("DWAConfig", "horizon", self.horizon, 0.0, 10.0, low_open=True)
        check_range("DWAConfig", "rollout_dt", self.rollout_dt, 0.0, self.horizon, low_open=True)
        if round(self.horizon / self.rollout_dt) > MAX_ROLLOUT_POINTS:  # as the planner counts them
            raise ConfigError(
                f"DWAConfig.rollout_dt must be >= horizon / {MAX_ROLLOUT_POINTS} = "
                f"{self.horizon / MAX_ROLLOUT_POINTS:g} s (at most {MAX_ROLLOUT_POINTS} points per rollout), "
                f"got {self.rollout_dt:g}"
            )
        for name in ("safety_margin", "recovery_gain", "lookahead_time"):
            check_range("DWAConfig", name, getattr(self, name), 0.0)
        for name in ("lookahead", "clearance_cap", "path_window"):
            check_range("DWAConfig", name, getattr(self, name), 0.0, low_open=True)
        check_range("DWAConfig", "goal_tolerance", self.goal_tolerance, 0.0, MAX_GOAL_TOLERANCE, low_open=True)
        if not isinstance(self.critics, list | tuple) or not all(isinstance(c, str) for c in self.critics):
            shown = list(self.critics) if isinstance(self.critics, tuple) else self.critics
            raise ConfigError(f"DWAConfig.critics must be a list of critic names, got {shown!r:.80}")
        object.__setattr__(self, "critics", tuple(self.critics))
        table = self.table
        if not table or len(set(self.critics)) != len(self.critics):
            raise ConfigError(f"DWAConfig.critics must name distinct critics, got {list(self.critics)}")
        if not isinstance(self.critic_settings, dict):
            raise ConfigError(f"DWAConfig.critic_settings must be a mapping, got {self.critic_settings!r}")
        by_name = {c.name: c for c in table}
        for name, values in self.critic_settings.items():
            if name not in by_name:
                raise ConfigError(f"DWAConfig.critic_settings: {name!r} is not one of the critics {list(self.critics)}")
            known = ["weight", *(p for p, _ in by_name[name].params)]
            if not isinstance(values, dict) or set(values) - set(known):
                raise ConfigError(f"DWAConfig.critic_settings.{name} takes the keys {known}, got {values!r}")
            for key, value in values.items():
                check_range("DWAConfig", f"critic_settings.{name}.{key}", value, 0.0)

    @property
    def n_candidates(self) -> int:
        """K = n_v * n_w."""
        return self.n_v * self.n_w

    @property
    def table(self) -> tuple[Critic, ...]:
        """The critics of `critics`, resolved in the registry."""
        return tuple(critic_named(name) for name in self.critics)

    def setting(self, critic: str, key: str) -> float:
        """A critic's weight (`key` "weight") or parameter: the override, else the table's default."""
        entry = critic_named(critic)
        default = entry.weight if key == "weight" else dict(entry.params)[key]
        return float(self.critic_settings.get(critic, {}).get(key, default))

    @property
    def observed(self) -> tuple[int, ...]:
        """Columns of the critics the learned DWA observes (those with a feature name)."""
        return tuple(i for i, c in enumerate(self.table) if c.feature is not None)

    @property
    def weights(self) -> NDArray[np.float64]:
        """Critic weights (C,) in the order of `critics`."""
        return np.array([self.setting(name, "weight") for name in self.critics])

    @property
    def params(self) -> NDArray[np.float64]:
        """Critic parameters (C, P), row c those of critic c in their order (zero-padded)."""
        table = self.table
        out = np.zeros((len(table), max(1, *(len(c.params) for c in table))))
        for i, critic in enumerate(table):
            for j, (key, _) in enumerate(critic.params):
                out[i, j] = self.setting(critic.name, key)
        return out


def critic_named(name: str) -> Critic:
    """The critic registered as `name` (`navlearn.registry.CRITICS`)."""
    critic = CRITICS.entry(name).load()
    if not isinstance(critic, Critic):
        raise ConfigError(f"DWA critic {name!r} is registered as {critic!r}, not a Critic")
    return critic


@dataclass
class DWACycle:
    """Everything one DWA cycle computed; `index` is the chosen candidate (-1: none, see mode)."""

    commands: NDArray[np.float64]
    """Candidate commands (K, 2) [v, w]."""
    trajectories: NDArray[np.float64]
    """Rollouts (K, T, 3)."""
    raw: NDArray[np.float64]
    """Raw critic costs (K, C) in the order of `DWAConfig.critics`."""
    normalised: NDArray[np.float64]
    """The costs (K, C) as summed: min-max normalised over the valid candidates, in [0, 1], for
    the normalised critics, raw for the others."""
    total: NDArray[np.float64]
    """Weighted sums of the observed critics' costs (K,) (the observation's c_total)."""
    score: NDArray[np.float64]
    """`total` plus the weighted costs of the other critics (K,): what the DWA minimises."""
    observed: tuple[int, ...]
    """Columns of the observed critics (those with a feature name)."""
    valid: NDArray[np.bool_]
    """Validity mask (K,)."""
    min_clearance: NDArray[np.float64]
    """Smallest footprint clearance along each rollout (K,) [m]."""
    target: NDArray[np.float64]
    """Lookahead point (2,) [m]."""
    index: int = -1
    command: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    mode: str = "select"
    """"select" (a lattice candidate), "recovery" or "goal"."""
    shielded: bool = False
    """A learned selector's shield replaced its (invalid) choice this cycle."""


class DWAPlanner:
    """Conventional DWA (see the module docstring); implements `LocalPlanner`."""

    def __init__(self, profile: RobotProfile = TURTLEBOT3_BURGER, config: DWAConfig | None = None) -> None:
        self.profile = profile
        self.config = config or DWAConfig()
        n_t = max(1, round(self.config.horizon / self.config.rollout_dt))
        self.times: NDArray[np.float64] = self.config.rollout_dt * np.arange(1, n_t + 1, dtype=np.float64)
        p = profile
        self._limits = np.array([p.v_min, p.v_max, p.w_max, p.acc_v, p.acc_w, p.dt, p.radius])
        self.lookahead = max(self.config.lookahead, self.config.lookahead_time * p.v_max)
        """Arc length to the lookahead target [m] (`DWAConfig.lookahead`, `lookahead_time`)."""
        self._evaluate_cycle, self.batch_kernel = kernels(self.config.table)
        """The cycle kernel and its batched form (`navlearn.control.dwa.batch`)."""
        self._weights = self.config.weights
        self._params = self.config.params
        self.observed = self.config.observed
        self.path = np.zeros((0, 2))
        self.goal = np.zeros(2)
        self.movers = np.zeros((0, 5))
        """Moving obstacles (M, 5) [x, y, vx, vy, radius] (m, m/s) the critics may read
        (`set_movers`; none by default)."""
        self._closest = 0
        self.last_cycle: DWACycle | None = None

    def fresh(self) -> DWAPlanner:
        """A planner of these settings with no plan yet (what its factory would make again); a
        subclass with other state says how (`navlearn.evaluation.batched` reuses planners so)."""
        return DWAPlanner(self.profile, self.config)

    def set_plan(self, path: NDArray[np.float64], goal_xy: NDArray[np.float64] | None = None) -> None:
        """Follow the global path (N, 2) [m]; the goal defaults to its last point."""
        p = np.asarray(path, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0 or not np.isfinite(p).all():
            raise InputError(f"path must be a finite (N, 2) array with N >= 1, got shape {p.shape}")
        goal = np.asarray(goal_xy if goal_xy is not None else p[-1], dtype=np.float64)
        if goal.shape != (2,) or not np.isfinite(goal).all():
            raise InputError(f"goal must be two finite numbers (x, y) [m], got {goal.tolist()}")
        self.path, self.goal = p, goal
        self._arc = arc_lengths(p)
        self._closest = 0

    def set_movers(self, movers: NDArray[np.float64]) -> None:
        """The moving obstacles (M, 5) [x, y, vx, vy, radius] (m, m/s) seen now (a tracker's
        estimate or a simulator's truth), for the critics of the cycles that follow."""
        m = np.asarray(movers, dtype=np.float64)
        if m.ndim != 2 or m.shape[1] != 5 or not np.isfinite(m).all() or (m[:, 4] < 0).any():
            raise InputError(f"movers must be finite (M, 5) rows [x, y, vx, vy, radius >= 0], got shape {m.shape}")
        self.movers = np.ascontiguousarray(m)

    def remaining_distance(self, xy: NDArray[np.float64]) -> float:
        """Distance [m] left along the path: from xy to its nearest point on the two segments
        beside the path point tracked last cycle, then along the path to its end (to the point
        itself, as before, a robot driving past it was measured moving away: a sawtooth)."""
        if len(self.path) == 0:
            return float("inf")
        k, p = self._closest, np.asarray(xy, dtype=np.float64)
        off, along = float(np.hypot(*(self.path[k] - p))), float(self._arc[k])
        for j in (k - 1, k):
            if 0 <= j < len(self.path) - 1:
                a, ab = self.path[j], self.path[j + 1] - self.path[j]
                u = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
                if (d := float(np.hypot(*(a + u * ab - p)))) < off:
                    off, along = d, float(self._arc[j] + u * (self._arc[j + 1] - self._arc[j]))
        return float(self._arc[-1] - along + off)

    def goal_reached(self, state: RobotState) -> bool:
        """Within goal_tolerance [m] of the goal."""
        return bool(np.hypot(*(state.pose[:2] - self.goal)) <= self.config.goal_tolerance)

    def _track(self, xy: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Advance the closest path index (never back by more than the lookahead) and return
        (lookahead target (2,), path window (S, 2))."""
        cfg = self.config
        self._closest, target, end = _kernels.track_path(
            self.path, self._arc, self._closest, self.lookahead, cfg.path_window, float(xy[0]), float(xy[1])
        )
        return self.path[target], self.path[self._closest : end]

    def kernel_inputs(self, state: RobotState, scan: Scan) -> tuple[Any, ...]:
        """The cycle kernel's arguments for this state and scan (advances the tracked path index)."""
        if len(self.path) == 0:
            raise InputError("DWAPlanner has no plan: call set_plan(path) first")
        pose, velocity = np.asarray(state.pose, dtype=np.float64), np.asarray(state.velocity, dtype=np.float64)
        if pose.shape != (3,) or velocity.shape != (2,):
            raise InputError(f"a robot state is a pose (3,) and a velocity (2,), got {pose.shape} and {velocity.shape}")
        pose = np.where(np.isfinite(pose), pose, 0.0)
        velocity = np.where(np.isfinite(velocity), velocity, 0.0)
        ranges, angles = scan.arrays()
        target, window = self._track(pose[:2])
        cfg = self.config
        return (
            pose, velocity, ranges, angles,
            self._limits, self.times, cfg.n_v, cfg.n_w, cfg.clearance_cap + self.profile.radius, cfg.safety_margin,
            self._weights, self._params, target, np.ascontiguousarray(window), self.movers,
        )  # fmt: skip

    def evaluate(self, state: RobotState, scan: Scan) -> DWACycle:
        """Candidates, rollouts, raw and normalised costs and validity of one cycle (no choice)."""
        inputs = self.kernel_inputs(state, scan)
        commands, traj, raw, norm, total, score, valid, min_clear = self._evaluate_cycle(*inputs)
        return DWACycle(commands, traj, raw, norm, total, score, self.observed, valid, min_clear, inputs[12])

    @property
    def choice_key(self) -> Hashable:
        """Planners of one class with equal keys choose together (`choose`)."""
        return None

    @staticmethod
    def choose(
        planners: Sequence[DWAPlanner], cycles: Sequence[DWACycle], states: Sequence[RobotState], scans: Sequence[Scan]
    ) -> list[tuple[int, bool]]:
        """(chosen candidate or -1, whether a shield overrode the choice) of each cycle, for
        planners of this class with one `choice_key`: the valid candidate of least score."""
        return [(int(valid_argmin(c.score, c.valid)), False) for c in cycles]

    def finish(self, cycle: DWACycle, state: RobotState, index: int, shielded: bool = False) -> DWACycle:
        """Turn a chosen index (or -1) into the cycle's command, applying the special cases;
        `shielded`: a shield overrode the choice."""
        if self.goal_reached(state):
            cycle.index, cycle.mode, cycle.command = -1, "goal", np.zeros(2)
        elif index < 0 or not cycle.valid[index]:
            cycle.index, cycle.mode = -1, "recovery"
            err = float(wrap_angle(np.arctan2(*(cycle.target - state.pose[:2])[::-1]) - state.pose[2]))
            lo, hi = cycle.commands[:, 1].min(), cycle.commands[:, 1].max()
            cycle.command = np.array([0.0, float(np.clip(self.config.recovery_gain * err, lo, hi))])
        else:
            cycle.index, cycle.mode, cycle.command = index, "select", cycle.commands[index].copy()
        cycle.command = self.profile.clip_command(cycle.command)
        cycle.shielded = shielded
        self.last_cycle = cycle
        return cycle

    def cycle(self, state: RobotState, scan: Scan) -> DWACycle:
        """One full cycle: evaluate, choose (`choose`), apply the special cases."""
        cycle = self.evaluate(state, scan)
        ((index, shielded),) = self.choose([self], [cycle], [state], [scan])
        return self.finish(cycle, state, index, shielded)

    def compute(self, state: RobotState, scan: Scan) -> Command:
        """The command of one cycle, with its cycle as the `Command.cycle` hook."""
        return command_of(self.cycle(state, scan))


def command_of(cycle: DWACycle) -> Command:
    """The `Command` of a finished cycle, the cycle as its hook."""
    return Command(float(cycle.command[0]), float(cycle.command[1]), cycle.mode, cycle)


def dwa_planner(profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None) -> DWAPlanner:
    """The registry's `dwa` (`navlearn.registry`): the conventional DWA; it takes no model file."""
    if model:
        raise ConfigError(f"the dwa local planner takes no model file, got {model!r}")
    return DWAPlanner(profile, config)


def dwa_dynamic_planner(profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None) -> DWAPlanner:
    """The registry's `dwa_dynamic`: the DWA with the dynamic-obstacle critic added to its table
    (it scores candidates against the movers the navigation loop follows: NavigatorConfig.movers
    "lidar" or "oracle"); it takes no model file."""
    if model:
        raise ConfigError(f"the dwa_dynamic local planner takes no model file, got {model!r}")
    config = config or DWAConfig()
    critics = config.critics if "dynamic" in config.critics else (*config.critics, "dynamic")
    return DWAPlanner(profile, replace(config, critics=critics))
