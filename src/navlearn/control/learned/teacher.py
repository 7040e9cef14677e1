"""The behaviour-cloning teacher: the DWA with a smoothness critic on the velocity change.

Its choice among the same valid lattice candidates minimises
  total_i + smooth_v * (dv_i / (acc_v dt))^2 + smooth_w * (dw_i / (acc_w dt))^2,
total_i the DWA's weighted normalised cost and (dv_i, dw_i) = candidate command - current
velocity, each change measured in units of the largest change one control period allows. The
quadratic term prefers ramps over single full-window steps, which is what RMS jerk (the second
difference of the velocity) penalises. The term needs only the candidate's command and the
current velocity, both in the 511-dim observation, so a Markov policy can imitate it.

With smooth_v = smooth_w = 0 it is exactly the DWA. The default weights were chosen on
validation maps (generated maps, seeds 900000-900011), never on the paper scenarios, the
evaluation seeds or BARN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navlearn.config import check_range
from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa.planner import DWAConfig, DWACycle, DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile


@dataclass(frozen=True)
class TeacherConfig:
    """Weights of the smoothness critic."""

    smooth_v: float = 3.0
    """Weight of the squared normalised linear-velocity change [-]."""
    smooth_w: float = 1.0
    """Weight of the squared normalised angular-velocity change [-]."""

    def __post_init__(self) -> None:
        check_range("TeacherConfig", "smooth_v", self.smooth_v, 0.0)
        check_range("TeacherConfig", "smooth_w", self.smooth_w, 0.0)


def teacher_index(cycle: DWACycle, state: RobotState, profile: RobotProfile, teacher: TeacherConfig) -> int:
    """The teacher's candidate (module docstring), -1 when none is valid."""
    if not cycle.valid.any():
        return -1
    dv = (cycle.commands[:, 0] - state.velocity[0]) / (profile.acc_v * profile.dt)
    dw = (cycle.commands[:, 1] - state.velocity[1]) / (profile.acc_w * profile.dt)
    cost = cycle.total + teacher.smooth_v * dv**2 + teacher.smooth_w * dw**2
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
