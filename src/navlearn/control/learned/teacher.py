"""The behaviour-cloning teacher: the DWA with a smoothness critic on the velocity change.

Its choice among the same valid lattice candidates minimises
  total_i + smooth_v * max(0, |dv_i| / (acc_v dt) - deadzone_v)^2
          + smooth_w * max(0, |dw_i| / (acc_w dt) - deadzone_w)^2,
total_i the DWA's weighted normalised cost and (dv_i, dw_i) = candidate command - current
velocity, each change measured in units of the largest change one control period allows. The
quadratic term prefers ramps over single full-window steps, which is what RMS jerk (the second
difference of the velocity) penalises; the dead zone leaves small changes free, so the teacher
never prefers standing still to a gentle start (without it, a robot at rest could stay there:
the DWA's costs barely differ between v = 0 and the first lattice step). The term needs only the
candidate's command and the current velocity, both in the 511-dim observation, so a Markov
policy can imitate it.

With smooth_v = smooth_w = 0 it is exactly the DWA. The default weights were chosen on
validation maps (generated maps, seeds 900000-900011: RMS jerk 0.64x / 0.71x the DWA's, time
1.01x, same successes), never on the paper scenarios, the evaluation seeds or BARN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navlearn.config import check_range
from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa.planner import DWAConfig, DWACycle, DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile
from navlearn.errors import ConfigError


@dataclass(frozen=True)
class TeacherConfig:
    """Weights of the smoothness critic."""

    smooth_v: float = 10.0
    """Weight of the squared normalised linear-velocity change beyond the dead zone [-]."""
    smooth_w: float = 1.0
    """Weight of the squared normalised angular-velocity change beyond the dead zone [-]."""
    deadzone_v: float = 0.3
    """Normalised linear-velocity change that costs nothing [-]."""
    deadzone_w: float = 0.0
    """Normalised angular-velocity change that costs nothing [-]."""

    def __post_init__(self) -> None:
        for name in ("smooth_v", "smooth_w"):
            check_range("TeacherConfig", name, getattr(self, name), 0.0)
        for name in ("deadzone_v", "deadzone_w"):
            check_range("TeacherConfig", name, getattr(self, name), 0.0, 1.0)


def teacher_index(cycle: DWACycle, state: RobotState, profile: RobotProfile, teacher: TeacherConfig) -> int:
    """The teacher's candidate (module docstring), -1 when none is valid."""
    if not cycle.valid.any():
        return -1
    dv = np.abs(cycle.commands[:, 0] - state.velocity[0]) / (profile.acc_v * profile.dt)
    dw = np.abs(cycle.commands[:, 1] - state.velocity[1]) / (profile.acc_w * profile.dt)
    cost = cycle.total + teacher.smooth_v * np.maximum(dv - teacher.deadzone_v, 0.0) ** 2
    cost += teacher.smooth_w * np.maximum(dw - teacher.deadzone_w, 0.0) ** 2
    return int(np.argmin(np.where(cycle.valid, cost, np.inf)))


class TeacherPlanner(DWAPlanner):
    """The teacher as a local planner (the `teacher` controller)."""

    def __init__(
        self,
        profile: RobotProfile = TURTLEBOT3_BURGER,
        config: DWAConfig | None = None,
        teacher: TeacherConfig | None = None,
    ) -> None:
        super().__init__(profile, config)
        self.teacher = teacher or TeacherConfig()

    def cycle(self, state: RobotState, scan: Scan) -> DWACycle:
        """Evaluate, choose by the smoothness-aware cost, apply the special cases."""
        cycle = self.evaluate(state, scan)
        return self.finish(cycle, state, teacher_index(cycle, state, self.profile, self.teacher))


def teacher_planner(profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None) -> TeacherPlanner:
    """The registry's `teacher` (`navlearn.registry`); it takes no model file."""
    if model:
        raise ConfigError(f"the teacher local planner takes no model file, got {model!r}")
    return TeacherPlanner(profile, config)
