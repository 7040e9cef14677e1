"""DWA critics: one table (`Critic` entries), each scoring all K candidates of a cycle at once with
a raw cost (K,); lower is better.

- obstacle: 1 / (clearance + 0.05), clearance [m] = the smallest distance from the footprint
  along the trajectory to a scan return, capped at the clearance cap (open space costs the same);
- goal: distance [m] from the trajectory's end to the lookahead point on the path, plus
  `heading_weight` x |heading error at the end toward that point| / pi;
- speed: v_max - v [m/s];
- path: distance [m] from the trajectory's end to the global path polyline;
- dynamic (not in the default table): 1 / (clearance + 0.05) to the moving obstacles the planner
  was told of, each predicted on at constant velocity over the rollout's times (DWA-RL's idea of
  scoring candidates against the obstacles' motion, Patel et al. 2021), capped;
- mover_distance, mover_time (weight 0, raw: observation features, not costs): the predicted
  closest approach [m] to the moving obstacles along the candidate and the time [s] of it, the
  motion features of the learned DWA's `motion` variant (`MOTION_CRITICS`);
- smooth_v, smooth_w: the behaviour-cloning teacher's smoothness, max(0, |dv| / (acc_v dt) -
  deadzone)^2 (and the same in w): the change from the current velocity in units of the largest
  change one control period allows, squared beyond a dead zone. Weight 0 in the DWA; the teacher
  is the DWA with these weights set (`navlearn.control.learned.teacher`).

Every cost kernel has one signature, `cost(commands (K, 2) [v, w], trajectories (K, T, 3),
times (T,) [s] of the rollout points, min_clearance (K,) [m], velocity (2,) [v, w], target (2,) [m],
window (S, 2) [m], movers (M, 5) [x, y, vx, vy, radius] of the moving obstacles the planner was
told of (m, m/s; none: M = 0), limits (7,) [v_min, v_max, w_max, acc_v, acc_w, dt, radius],
params (P,)) -> (K,)`, `params` the critic's own parameters in the order of `Critic.params`; it
is a numba function, so the fused cycle kernel (`navlearn.control.dwa.fused`) calls it. A new
critic is a kernel plus one `Critic` entry registered in `navlearn.registry.CRITICS` and named in
`DWAConfig.critics`; with a `feature` name it is a column of the learned DWA's observation too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from navlearn._jit import finite_kernel, kernel

OBSTACLE_EPS = 0.05
"""Offset [m] in the obstacle cost 1 / (clearance + eps): finite at contact."""


@dataclass(frozen=True)
class Critic:
    """One entry of the critic table."""

    name: str
    cost: Any
    """The numba cost kernel (module docstring for its signature)."""
    weight: float
    """Default weight in the DWA's sum [-]."""
    params: tuple[tuple[str, float], ...] = ()
    """The kernel's parameters and their defaults, in the order the kernel reads them."""
    normalised: bool = True
    """Min-max normalised over the valid candidates each cycle (else summed raw)."""
    feature: str | None = None
    """Column name in the learned DWA's observation (its normalised cost); None: not observed."""


@finite_kernel
def obstacle_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """1 / (max(clearance, 0) + eps) from each candidate's minimum clearance (K,) [m]."""
    return 1.0 / (np.maximum(min_clearance, 0.0) + OBSTACLE_EPS)


@finite_kernel
def goal_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """Distance [m] and heading error (weight params[0] per pi rad) from each trajectory's end
    (K, T, 3) to the target (2,)."""
    heading_weight = params[0]
    k_n, last = trajectories.shape[0], trajectories.shape[1] - 1
    out = np.empty(k_n)
    for k in range(k_n):
        dx = target[0] - trajectories[k, last, 0]
        dy = target[1] - trajectories[k, last, 1]
        err = np.arctan2(dy, dx) - trajectories[k, last, 2]
        err = abs(np.arctan2(np.sin(err), np.cos(err)))
        out[k] = np.sqrt(dx * dx + dy * dy) + heading_weight * err / np.pi
    return out


@finite_kernel
def speed_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """v_max - v [m/s] of each command (K, 2)."""
    return limits[1] - commands[:, 0]


@finite_kernel
def path_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """Distance [m] from each trajectory's end (K, T, 3) to the path window (S, 2) (a point if S = 1)."""
    k_n, last = trajectories.shape[0], trajectories.shape[1] - 1
    s_n = window.shape[0]
    out = np.empty(k_n)
    for k in range(k_n):
        px = trajectories[k, last, 0]
        py = trajectories[k, last, 1]
        best = (px - window[0, 0]) ** 2 + (py - window[0, 1]) ** 2
        for s in range(s_n - 1):
            ax = window[s, 0]
            ay = window[s, 1]
            abx = window[s + 1, 0] - ax
            aby = window[s + 1, 1] - ay
            u = min(max(((px - ax) * abx + (py - ay) * aby) / max(abx * abx + aby * aby, 1e-12), 0.0), 1.0)
            dx = px - ax - u * abx
            dy = py - ay - u * aby
            best = min(best, dx * dx + dy * dy)
        out[k] = np.sqrt(best)
    return out


@kernel
def smooth_v_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """max(0, |v_i - v| / (acc_v dt) - params[0])^2 [-] (strict IEEE: the teacher's labels)."""
    excess = np.maximum(np.abs(commands[:, 0] - velocity[0]) / (limits[3] * limits[5]) - params[0], 0.0)
    return excess * excess


@kernel
def smooth_w_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """max(0, |w_i - w| / (acc_w dt) - params[0])^2 [-]."""
    excess = np.maximum(np.abs(commands[:, 1] - velocity[1]) / (limits[4] * limits[5]) - params[0], 0.0)
    return excess * excess


@kernel
def closest_approach(trajectories, times, movers, radius, cap):
    """Per candidate, the predicted closest approach to the moving obstacles: each mover (M, 5)
    moves on at its constant velocity; the distance [m] is the least over the rollout points
    (K, T) at their times (T,) of the distance to each mover's predicted centre less both radii,
    capped at `cap` [m], and the time [s] is the first rollout time at which it occurs (the
    horizon's end when no mover comes within the cap). Returns (distance (K,), time (K,))."""
    k_n, t_n = trajectories.shape[0], trajectories.shape[1]
    distance = np.empty(k_n)
    when = np.empty(k_n)
    for k in range(k_n):
        best = cap
        at = times[t_n - 1]
        for t in range(t_n):
            for m in range(movers.shape[0]):
                dx = trajectories[k, t, 0] - (movers[m, 0] + movers[m, 2] * times[t])
                dy = trajectories[k, t, 1] - (movers[m, 1] + movers[m, 3] * times[t])
                gap = np.sqrt(dx * dx + dy * dy) - radius - movers[m, 4]
                if gap < best:
                    best = gap
                    at = times[t]
        distance[k] = best
        when[k] = at
    return distance, when


@finite_kernel
def dynamic_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """1 / (predicted clearance + eps) to the moving obstacles: the clearance [m] is the closest
    approach (`closest_approach`), capped at params[0] [m] (no movers: every candidate costs the
    same)."""
    distance, _ = closest_approach(trajectories, times, movers, limits[6], params[0])
    return 1.0 / (np.maximum(distance, 0.0) + OBSTACLE_EPS)


@finite_kernel
def mover_distance_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """The closest approach [m] to the moving obstacles along the candidate (`closest_approach`,
    capped at params[0] [m]; negative when a predicted footprint overlaps a mover): a motion
    feature of the learned DWA's `motion` observation, not a cost (weight 0)."""
    distance, _ = closest_approach(trajectories, times, movers, limits[6], params[0])
    return distance


@finite_kernel
def mover_time_cost(commands, trajectories, times, min_clearance, velocity, target, window, movers, limits, params):
    """The time [s] into the rollout of the closest approach to the moving obstacles
    (`closest_approach`; the horizon when none comes within params[0] [m]): a motion feature,
    not a cost (weight 0)."""
    _, when = closest_approach(trajectories, times, movers, limits[6], params[0])
    return when


OBSTACLE = Critic("obstacle", obstacle_cost, 0.4, feature="c_obs")
GOAL = Critic("goal", goal_cost, 1.0, (("heading_weight", 0.5),), feature="c_goal")
SPEED = Critic("speed", speed_cost, 0.4, feature="c_speed")
PATH = Critic("path", path_cost, 0.6, feature="c_path")
SMOOTH_V = Critic("smooth_v", smooth_v_cost, 0.0, (("deadzone", 0.3),), normalised=False)
SMOOTH_W = Critic("smooth_w", smooth_w_cost, 0.0, (("deadzone", 0.0),), normalised=False)
DYNAMIC = Critic("dynamic", dynamic_cost, 0.4, (("clearance_cap", 1.5),), feature="c_dyn")
MOVER_DISTANCE = Critic(
    "mover_distance", mover_distance_cost, 0.0, (("distance_cap", 3.0),), normalised=False, feature="d_mover"
)
MOVER_TIME = Critic("mover_time", mover_time_cost, 0.0, (("distance_cap", 3.0),), normalised=False, feature="t_mover")
