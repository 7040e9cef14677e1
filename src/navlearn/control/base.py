"""What every local planner shares: the robot state, the scan, the command and the interface."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from navlearn._jit import kernel
from navlearn.errors import InputError

if TYPE_CHECKING:
    from navlearn.control.dwa.planner import DWACycle


@dataclass(frozen=True)
class RobotState:
    """Pose (x [m], y [m], theta [rad]) and velocity (v [m/s], w [rad/s]) in the world frame."""

    pose: NDArray[np.float64]
    velocity: NDArray[np.float64]


@dataclass(frozen=True)
class Scan:
    """A 2D lidar scan: ranges (B,) [m] at beam angles (B,) [rad] relative to the heading.
    Non-finite ranges (NaN, inf) are 'no return' and are ignored."""

    ranges: NDArray[np.float64]
    angles: NDArray[np.float64]
    range_max: float = 3.5

    def points(self, pose: NDArray[np.float64]) -> NDArray[np.float64]:
        """World xy (M, 2) [m] of the finite, positive returns, seen from `pose` (3,)."""
        r = np.asarray(self.ranges, dtype=np.float64)
        ok = np.isfinite(r) & (r > 0)
        a = pose[2] + self.angles[ok]
        return np.stack([pose[0] + r[ok] * np.cos(a), pose[1] + r[ok] * np.sin(a)], axis=1)

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(ranges, angles) as float64 (B,) arrays; InputError unless there is one finite angle per
        range, B >= 1 (the kernels that read them check no bounds)."""
        try:
            ranges = np.asarray(self.ranges, dtype=np.float64)
            angles = np.asarray(self.angles, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError("a scan's ranges and angles must be arrays of numbers") from None
        if ranges.shape != angles.shape or ranges.ndim != 1:
            raise InputError(f"a scan needs one angle per range, got {ranges.shape} ranges and {angles.shape} angles")
        if ranges.size == 0:
            raise InputError("a scan needs at least one beam, got none")
        if not np.isfinite(angles).all():
            raise InputError("a scan's beam angles must be finite")
        return ranges, angles

    def frontal_min(self, half_angle: float = np.pi / 6) -> float:
        """Minimum finite positive range [m] within +-half_angle [rad] of the heading (range_max
        if none)."""
        ranges, angles = self.arrays()
        return float(_frontal_min(ranges, angles, float(self.range_max), float(half_angle)))


@dataclass(frozen=True)
class Command:
    """A velocity command: v [m/s], w [rad/s], how it was chosen, and the candidates behind it."""

    v: float
    w: float
    mode: str = "select"
    """"select" (the planner's choice), "recovery" (no valid choice: the planner's fallback) or
    "goal" (arrived: zero)."""
    cycle: DWACycle | None = None
    """The typed hook of the DWA family: the candidate table this command came from (the learned
    DWA's features, behaviour-cloning labels, RViz markers). None for other planners."""


class LocalPlanner(Protocol):
    """A local planner: given the global path (N, 2) [m] and the goal (2,) [m], turn state + scan
    into a command each cycle."""

    def set_plan(self, path: NDArray[np.float64], goal_xy: NDArray[np.float64]) -> None: ...

    def compute(self, state: RobotState, scan: Scan) -> Command: ...

    def goal_reached(self, state: RobotState) -> bool: ...


@runtime_checkable
class MoverAware(Protocol):
    """A local planner that can use the moving obstacles seen (the DWA family: its critics read
    them); the navigation loop tells it of them each cycle when it follows movers."""

    def set_movers(self, movers: NDArray[np.float64]) -> None: ...


@kernel
def _frontal_min(ranges, angles, range_max, half_angle):
    """`Scan.frontal_min` over ranges (B,) [m] at angles (B,) [rad]."""
    best = range_max
    for b in range(ranges.shape[0]):
        r = ranges[b]
        off = abs(np.pi - np.mod(np.pi - angles[b], 2 * np.pi))
        if off <= half_angle and np.isfinite(r) and r > 0.0 and r < best:
            best = r
    return best
