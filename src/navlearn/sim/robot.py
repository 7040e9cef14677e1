"""The acceleration-limited differential-drive motion model of the simulator.

Each control period the commanded (v, w) is clipped to the profile's limits (v down to
-v_reverse: a recovery may back up); the actual velocity
moves toward it by at most accel * dt (the acceleration-limited response of a real base); the
pose integrates exact constant-velocity arcs over `substeps` sub-periods along that ramp.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.control.kinematics import RobotProfile
from navlearn.geometry import integrate_arcs, wrap_angle


def step_robots(
    profile: RobotProfile, poses: NDArray[np.float64], velocities: NDArray[np.float64], commands: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Advance N robots one control period: poses (N, 3), velocities (N, 2), commands (N, 2)
    -> (new poses, new velocities). Batched, no Python loop over robots."""
    target = profile.clip_command(commands, reverse=True)
    max_dv, max_dw = profile.acc_v * profile.dt, profile.acc_w * profile.dt
    dv = np.clip(target[:, 0] - velocities[:, 0], -max_dv, max_dv)
    dw = np.clip(target[:, 1] - velocities[:, 1], -max_dw, max_dw)
    new_vel = np.stack([velocities[:, 0] + dv, velocities[:, 1] + dw], axis=1)
    h = profile.dt / profile.substeps
    pose = poses.copy()
    for i in range(profile.substeps):
        vel = velocities + (i + 0.5) / profile.substeps * (new_vel - velocities)
        pose = integrate_arcs(pose, vel[:, 0], vel[:, 1], h)
    pose[:, 2] = wrap_angle(pose[:, 2])
    return pose, new_vel
