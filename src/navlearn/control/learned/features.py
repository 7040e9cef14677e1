"""The learned DWA's observation of one DWA cycle, built from the very objects the DWA planner
computes (`DWACycle`); with the default critics it is the paper's 511-dim observation.

Layout: 7 context values [dx_g, dy_g, dtheta_g, v, w, d_g, d_min] then, for each of the K
candidates in lattice order, [v_i, w_i, c_1 .. c_n, c_total, m_i], c_1 .. c_n the observed
critics' costs (the critics with a feature name, in the order of `DWAConfig.critics`; the
paper's four: c_obs, c_goal, c_speed, c_path, so 8 values per candidate and 7 + 8 x 63 = 511):
- dx_g, dy_g [m]: the goal in the robot frame (x forward, y left); dtheta_g = atan2(dy_g, dx_g)
  [rad], the heading error to the goal; v [m/s], w [rad/s]: the current velocity; d_g [m]: the
  distance to the goal; d_min [m]: the minimum lidar range within +-30 degrees of the heading
  (range_max when nothing is there);
- v_i, w_i: the candidate's command; c_*: its per-cycle min-max normalised critic costs in
  [0, 1]; c_total: their weighted sum; m_i: 1 if the candidate is valid, else 0.
A new observed critic adds exactly one value per candidate. Values are unscaled; a learned model
stores its own feature scaling.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeVar

import numpy as np
from numpy.typing import NDArray

from navlearn._jit import kernel
from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa.planner import DWACycle

if TYPE_CHECKING:
    import torch

Observations = TypeVar("Observations", NDArray[np.floating], "torch.Tensor")
"""Observations as numpy arrays or torch tensors (the learned model's)."""

N_CONTEXT = 7
CONTEXT_NAMES = ("dx_g", "dy_g", "dtheta_g", "v", "w", "d_g", "d_min")
PAPER_COSTS = ("c_obs", "c_goal", "c_speed", "c_path")
"""The observed critic columns of the paper's observation."""


def candidate_names(costs: tuple[str, ...] = PAPER_COSTS) -> tuple[str, ...]:
    """The values of one candidate: v, w, the observed critics' costs, c_total, m."""
    return ("v", "w", *costs, "c_total", "m")


def per_candidate(n_costs: int = len(PAPER_COSTS)) -> int:
    """Values per candidate with n_costs observed critics (8 for the paper's four)."""
    return n_costs + 4


def feature_index(name: str, candidate: int | None = None, costs: tuple[str, ...] = PAPER_COSTS) -> int:
    """Position of a feature in the observation: a context value (candidate None) or a value of
    candidate `candidate` (0-based, lattice order)."""
    if candidate is None:
        return CONTEXT_NAMES.index(name)
    names = candidate_names(costs)
    return N_CONTEXT + len(names) * candidate + names.index(name)


def validity_of(obs: Observations, n_costs: int = len(PAPER_COSTS)) -> Observations:
    """The validity flags m (..., K) of observations (..., 7 + (n_costs + 4) K) (a view, no copy)."""
    per = per_candidate(n_costs)
    return obs[..., N_CONTEXT + per - 1 :: per]


def observation_size(n_candidates: int = 63, n_costs: int = len(PAPER_COSTS)) -> int:
    """7 + (n_costs + 4) n_candidates (511 for the paper's 63-candidate lattice)."""
    return N_CONTEXT + per_candidate(n_costs) * n_candidates


def build_observation(cycle: DWACycle, state: RobotState, goal: NDArray[np.float64], scan: Scan) -> NDArray[np.float32]:
    """The observation vector (7 + (n + 4) K,) float32 of one cycle; always finite."""
    pose = np.asarray(state.pose, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    return _observation(
        goal[0] - pose[0], goal[1] - pose[1], np.cos(pose[2]), np.sin(pose[2]),
        np.asarray(state.velocity, dtype=np.float64), scan.frontal_min(), cycle.commands, cycle.normalised,
        np.asarray(cycle.observed, dtype=np.int64), cycle.total, cycle.valid,
    )  # fmt: skip


@kernel
def _observation(dx, dy, c, s, velocity, d_min, commands, normalised, observed, total, valid):
    """The observation of `build_observation` in one pass: the goal offset (dx, dy) [m] turned by
    the heading's cos c and sin s into the robot frame; float32, non-finite values as 0."""
    gx = c * dx + s * dy
    gy = -s * dx + c * dy
    n_costs = observed.shape[0]
    per = n_costs + 4
    k_n = commands.shape[0]
    out = np.empty(N_CONTEXT + per * k_n, np.float32)
    out[0] = gx
    out[1] = gy
    out[2] = np.arctan2(gy, gx)
    out[3] = velocity[0]
    out[4] = velocity[1]
    out[5] = np.hypot(gx, gy)
    out[6] = d_min
    for k in range(k_n):
        base = N_CONTEXT + per * k
        out[base] = commands[k, 0]
        out[base + 1] = commands[k, 1]
        for j in range(n_costs):
            out[base + 2 + j] = normalised[k, observed[j]]
        out[base + 2 + n_costs] = total[k]
        out[base + 3 + n_costs] = 1.0 if valid[k] else 0.0
    for i in range(out.shape[0]):
        if not np.isfinite(out[i]):
            out[i] = 0.0
    return out
