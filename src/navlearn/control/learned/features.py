"""The paper's 511-dim observation of one DWA cycle, built from the very objects the DWA
planner computes (`DWACycle`).

Layout: 7 context values [dx_g, dy_g, dtheta_g, v, w, d_g, d_min] then, for each of the 63
candidates in lattice order, [v_i, w_i, c_obs, c_goal, c_speed, c_path, c_total, m_i]:
- dx_g, dy_g [m]: the goal in the robot frame (x forward, y left); dtheta_g = atan2(dy_g, dx_g)
  [rad], the heading error to the goal; v [m/s], w [rad/s]: the current velocity; d_g [m]: the
  distance to the goal; d_min [m]: the minimum lidar range within +-30 degrees of the heading
  (range_max when nothing is there);
- v_i, w_i: the candidate's command; c_*: its per-cycle min-max normalised critic costs in
  [0, 1]; c_total: their weighted sum; m_i: 1 if the candidate is valid, else 0.
Values are unscaled; a learned model stores its own feature scaling.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa.planner import DWACycle
from navlearn.geometry import to_robot_frame

N_CONTEXT = 7
N_PER_CANDIDATE = 8
CONTEXT_NAMES = ("dx_g", "dy_g", "dtheta_g", "v", "w", "d_g", "d_min")
CANDIDATE_NAMES = ("v", "w", "c_obs", "c_goal", "c_speed", "c_path", "c_total", "m")


def feature_index(name: str, candidate: int | None = None) -> int:
    """Position of a feature in the observation: a context value (candidate None) or a value of
    candidate `candidate` (0-based, lattice order)."""
    if candidate is None:
        return CONTEXT_NAMES.index(name)
    return N_CONTEXT + N_PER_CANDIDATE * candidate + CANDIDATE_NAMES.index(name)


def validity_of(obs: NDArray[np.floating]) -> NDArray[np.floating]:
    """The validity flags m (..., K) of observations (..., 7 + 8 K) (a view, no copy)."""
    return obs[..., N_CONTEXT + N_PER_CANDIDATE - 1 :: N_PER_CANDIDATE]


def observation_size(n_candidates: int = 63) -> int:
    """7 + 8 * n_candidates (511 for the 63-candidate lattice)."""
    return N_CONTEXT + N_PER_CANDIDATE * n_candidates


def build_observation(cycle: DWACycle, state: RobotState, goal: NDArray[np.float64], scan: Scan) -> NDArray[np.float32]:
    """The observation vector (7 + 8 K,) float32 of one cycle; always finite."""
    g = to_robot_frame(np.asarray(goal, dtype=np.float64)[None], state.pose)[0]
    context = [
        g[0],
        g[1],
        np.arctan2(g[1], g[0]),
        state.velocity[0],
        state.velocity[1],
        np.hypot(*g),
        scan.frontal_min(),
    ]
    per = np.column_stack([cycle.commands, cycle.normalised, cycle.total, cycle.valid.astype(np.float64)])
    obs = np.concatenate([np.asarray(context, dtype=np.float64), per.ravel()]).astype(np.float32)
    return np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
