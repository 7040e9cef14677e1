"""The conventional DWA local planner (the paper's baseline and the expert of the learned DWA).

Each cycle: dynamic window -> fixed lattice of n_v x n_w candidates -> constant-command rollouts
(K, T, 3) -> critics -> raw cost matrix (K, 4) [obstacle, goal, speed, path] and validity mask ->
selector. Valid = collision-free over the horizon (clearance > safety_margin at every rollout
point) and able to stop within the clearance (v^2 / (2 acc_v) <= minimum clearance, Fox et al.'s
admissible velocities). A robot already within the margin may take any move that does not bring
it closer than it is. `evaluate` exposes these objects (a `DWACycle`); the learned selector
reuses them and replaces only the selection.

Special cases, in order: within goal_tolerance of the goal the command is (0, 0) (mode "goal");
when no candidate is valid the recovery rotates in place toward the lookahead point, w =
recovery_gain x heading error within the window, v = 0 (mode "recovery"; a circular robot cannot
collide by turning in place).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from navlearn.config import check_range
from navlearn.control.base import Command, RobotState, Scan
from navlearn.control.dwa import _kernels
from navlearn.control.dwa.selector import weighted_argmin
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile
from navlearn.errors import ConfigError, InputError
from navlearn.geometry import wrap_angle

CRITICS = ("obstacle", "goal", "speed", "path")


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
    w_obstacle: float = 0.4
    """Weight of the normalised obstacle cost [-]."""
    w_goal: float = 1.0
    """Weight of the normalised goal cost [-]."""
    w_speed: float = 0.4
    """Weight of the normalised speed cost [-]."""
    w_path: float = 0.6
    """Weight of the normalised path cost [-]."""
    lookahead: float = 0.6
    """Arc length along the path from its closest point to the lookahead target [m]."""
    heading_weight: float = 0.5
    """Weight of the heading error in the goal cost [m per pi rad]."""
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
        check_range("DWAConfig", "n_v", self.n_v, 1, 50)
        check_range("DWAConfig", "n_w", self.n_w, 1, 50)
        check_range("DWAConfig", "horizon", self.horizon, 0.0, 10.0, low_open=True)
        check_range("DWAConfig", "rollout_dt", self.rollout_dt, 0.0, self.horizon, low_open=True)
        for name in ("w_obstacle", "w_goal", "w_speed", "w_path", "heading_weight", "safety_margin", "recovery_gain"):
            check_range("DWAConfig", name, getattr(self, name), 0.0)
        for name in ("lookahead", "clearance_cap", "path_window", "goal_tolerance"):
            check_range("DWAConfig", name, getattr(self, name), 0.0, low_open=True)

    @property
    def n_candidates(self) -> int:
        """K = n_v * n_w."""
        return self.n_v * self.n_w

    @property
    def weights(self) -> NDArray[np.float64]:
        """Critic weights in the order of CRITICS."""
        return np.array([self.w_obstacle, self.w_goal, self.w_speed, self.w_path])


@dataclass
class DWACycle:
    """Everything one DWA cycle computed; `index` is the chosen candidate (-1: none, see mode)."""

    commands: NDArray[np.float64]
    """Candidate commands (K, 2) [v, w]."""
    trajectories: NDArray[np.float64]
    """Rollouts (K, T, 3)."""
    raw: NDArray[np.float64]
    """Raw critic costs (K, 4) in the order of CRITICS."""
    normalised: NDArray[np.float64]
    """Min-max normalised costs (K, 4) over the valid candidates, in [0, 1]."""
    total: NDArray[np.float64]
    """Weighted sums of the normalised costs (K,)."""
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
        self._weights = self.config.weights
        self.path = np.zeros((0, 2))
        self.goal = np.zeros(2)
        self._closest = 0
        self.last_cycle: DWACycle | None = None

    def set_plan(self, path: NDArray[np.float64], goal_xy: NDArray[np.float64] | None = None) -> None:
        """Follow the global path (N, 2) [m]; the goal defaults to its last point."""
        p = np.asarray(path, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0 or not np.isfinite(p).all():
            raise InputError(f"path must be a finite (N, 2) array with N >= 1, got shape {p.shape}")
        self.path = p
        self.goal = np.asarray(goal_xy if goal_xy is not None else p[-1], dtype=np.float64)
        self._arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
        self._closest = 0

    def remaining_distance(self, xy: NDArray[np.float64]) -> float:
        """Distance [m] left along the path: from xy to the path point tracked last cycle, then
        along the path to its end."""
        if len(self.path) == 0:
            return float("inf")
        return float(self._arc[-1] - self._arc[self._closest] + np.hypot(*(self.path[self._closest] - xy)))

    def goal_reached(self, state: RobotState) -> bool:
        """Within goal_tolerance [m] of the goal."""
        return bool(np.hypot(*(state.pose[:2] - self.goal)) <= self.config.goal_tolerance)

    def _track(self, xy: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Advance the closest path index (never back by more than the lookahead) and return
        (lookahead target (2,), path window (S, 2))."""
        cfg = self.config
        self._closest, target, end = _kernels.track_path(
            self.path, self._arc, self._closest, cfg.lookahead, cfg.path_window, float(xy[0]), float(xy[1])
        )
        return self.path[target], self.path[self._closest : end]

    def evaluate(self, state: RobotState, scan: Scan) -> DWACycle:
        """Candidates, rollouts, raw and normalised costs and validity of one cycle (no choice)."""
        if len(self.path) == 0:
            raise InputError("DWAPlanner has no plan: call set_plan(path) first")
        pose = np.where(np.isfinite(state.pose), state.pose, 0.0)
        velocity = np.where(np.isfinite(state.velocity), state.velocity, 0.0)
        target, window = self._track(pose[:2])
        cfg = self.config
        commands, traj, raw, norm, total, valid, min_clear = _kernels.evaluate_cycle(
            pose, velocity, np.asarray(scan.ranges, dtype=np.float64), np.asarray(scan.angles, dtype=np.float64),
            self._limits, self.times, cfg.n_v, cfg.n_w, cfg.clearance_cap + self.profile.radius, cfg.safety_margin,
            cfg.heading_weight, self._weights, target, np.ascontiguousarray(window),
        )  # fmt: skip
        return DWACycle(commands, traj, raw, norm, total, valid, min_clear, target)

    def finish(self, cycle: DWACycle, state: RobotState, index: int) -> DWACycle:
        """Turn a chosen index (or -1) into the cycle's command, applying the special cases."""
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
        self.last_cycle = cycle
        return cycle

    def cycle(self, state: RobotState, scan: Scan) -> DWACycle:
        """One full DWA cycle: evaluate, choose by the weighted argmin, apply special cases."""
        cycle = self.evaluate(state, scan)
        index, _ = weighted_argmin(cycle.normalised, self._weights, cycle.valid)
        return self.finish(cycle, state, int(index))

    def compute(self, state: RobotState, scan: Scan) -> Command:
        """The command of one cycle, with its cycle as the `Command.cycle` hook."""
        cycle = self.cycle(state, scan)
        return Command(float(cycle.command[0]), float(cycle.command[1]), cycle.mode, cycle)


def dwa_planner(profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None) -> DWAPlanner:
    """The registry's `dwa` (`navlearn.registry`): the conventional DWA; it takes no model file."""
    if model:
        raise ConfigError(f"the dwa local planner takes no model file, got {model!r}")
    return DWAPlanner(profile, config)
