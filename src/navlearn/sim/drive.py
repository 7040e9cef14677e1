"""The realistic base of a realism profile (`navlearn.sim.realism`): latency, motor lag, wheel
errors, odometry and its localisation correction.

Each control period is split into the profile's `substeps` sub-periods of length h. In each:
1. the command in force is the last one issued at least `latency` before the sub-period's
   middle (none yet: stop);
2. the motor's (v, w) moves toward it as a first-order lag, (u - v) (1 - exp(-h / tau)), but by
   no more than the acceleration limits allow in h (tau = 0: straight to it within those limits);
   this (v, w) is what the wheel encoders report, the odometry velocity;
3. the wheels turn at v -+ w b / 2 (b the track); their ground speeds are scaled by the episode's
   wheel-scale errors times this period's slip, which gives the true (v, w);
4. the true pose moves along the exact arc of the true (v, w), the odometry estimate along that of
   the encoders' (v, w).
Every `LocalisationConfig.period` the estimate is reset to the true pose plus Gaussian error,
as a localiser (AMCL) does.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from navlearn._jit import inline_kernel, kernel
from navlearn.control.kinematics import RobotProfile
from navlearn.geometry import wrap_angle
from navlearn.sim.realism import RealismConfig, RobotRealism


@inline_kernel
def _arc(pose, v, w, h):
    """Move pose (3,) in place along the arc of constant (v, w) for h [s]."""
    th = pose[2]
    if abs(w) < 1e-9:
        pose[0] += v * h * np.cos(th)
        pose[1] += v * h * np.sin(th)
    else:
        pose[0] += v / w * (np.sin(th + w * h) - np.sin(th))
        pose[1] -= v / w * (np.cos(th + w * h) - np.cos(th))
    pose[2] = th + w * h


@kernel
def drive_period(poses, estimates, motor, history, wheels, limits, track, latency, tau, dt, substeps):
    """One control period of N robots, in place (module docstring).

    poses, estimates (N, 3) true and estimated poses; motor (N, 2) encoder (v, w); history
    (N, M, 2) clipped commands, history[:, j] issued j periods ago; wheels (N, 2) left and right
    ground-speed factors; limits (2,) acc_v, acc_w; track [m]; latency, tau, dt [s].
    """
    h = dt / substeps
    gain = 1.0 - np.exp(-h / tau) if tau > 0 else 1.0
    for n in range(poses.shape[0]):
        for i in range(substeps):
            lag = latency - (i + 0.5) * h
            j = int(np.ceil(lag / dt - 1e-9)) if lag > 0 else 0
            u_v, u_w = (history[n, j, 0], history[n, j, 1]) if j < history.shape[1] else (0.0, 0.0)
            dv = min(max((u_v - motor[n, 0]) * gain, -limits[0] * h), limits[0] * h)
            dw = min(max((u_w - motor[n, 1]) * gain, -limits[1] * h), limits[1] * h)
            v0, w0 = motor[n, 0], motor[n, 1]
            motor[n, 0] += dv
            motor[n, 1] += dw
            v, w = 0.5 * (v0 + motor[n, 0]), 0.5 * (w0 + motor[n, 1])  # over the sub-period's ramp
            left = (v - 0.5 * w * track) * wheels[n, 0]
            right = (v + 0.5 * w * track) * wheels[n, 1]
            _arc(poses[n], 0.5 * (left + right), (right - left) / track, h)
            _arc(estimates[n], v, w, h)


class Drive:
    """The realistic base of one robot: its true pose, odometry estimate and motor state."""

    def __init__(
        self,
        profile: RobotProfile,
        realism: RealismConfig,
        pose: NDArray[np.float64],
        rng: np.random.Generator,
    ) -> None:
        self.profile = profile
        self.realism = realism
        self.robot: RobotRealism = realism.robot(profile.platform)
        self.rng = rng
        act = realism.actuation
        self.pose = np.array(pose, dtype=np.float64)
        self.estimate = self.pose.copy()
        self.motor = np.zeros(2)
        self.true_velocity = np.zeros(2)
        self.history = np.zeros((int(np.ceil(act.latency / profile.dt + 1e-9)) + 1, 2))
        spread = act.wheel_scale_std  # over the track of the robot the profile names (`RealismConfig.robot`)
        self.scales = 1.0 + (rng.normal(0.0, spread, 2) if spread > 0 else np.zeros(2))
        self._limits = np.array([profile.acc_v, profile.acc_w])
        self._next_fix = realism.localisation.period

    def step(self, command: NDArray[np.float64]) -> None:
        """Issue a command [v, w] and run one control period."""
        act, prof = self.realism.actuation, self.profile
        self.history = np.roll(self.history, 1, axis=0)
        self.history[0] = prof.clip_command(command, reverse=True)
        slip = act.slip_std
        wheels = self.scales * (1.0 + (self.rng.normal(0.0, slip, 2) if slip > 0 else 0.0))
        before = self.pose.copy()
        poses, estimates = self.pose[None].copy(), self.estimate[None].copy()
        motor = self.motor[None].copy()
        drive_period(
            poses, estimates, motor, self.history[None], wheels[None], self._limits,
            self.robot.track_width, act.latency, act.motor_tau, prof.dt, prof.substeps,
        )  # fmt: skip
        poses[:, 2], estimates[:, 2] = wrap_angle(poses[:, 2]), wrap_angle(estimates[:, 2])
        self.pose, self.estimate, self.motor = poses[0], estimates[0], motor[0]
        moved = self.pose[:2] - before[:2]
        heading = np.array([np.cos(before[2]), np.sin(before[2])])
        turn = float(wrap_angle(self.pose[2] - before[2]))
        self.true_velocity = np.array([float(moved @ heading), turn]) / prof.dt

    def localise(self, now: float) -> None:
        """The localiser's correction, when one is due at `now` [s]."""
        loc = self.realism.localisation
        if loc.period <= 0 or now + 1e-9 < self._next_fix:
            return
        self._next_fix += loc.period
        error = self.rng.normal(0.0, 1.0, 3) * (loc.position_std, loc.position_std, loc.heading_std)
        self.estimate = self.pose + error
        self.estimate[2] = float(wrap_angle(self.estimate[2]))
