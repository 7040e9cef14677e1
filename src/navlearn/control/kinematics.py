"""Robot profiles: kinematic and dynamic limits of a circular differential-drive base, shared by
the simulator and the local planners."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.config import check_kinds, check_range, from_dict, read_yaml
from navlearn.errors import ConfigError, naming_file

PROFILE_SUFFIXES = (".yaml", ".yml")
"""A robot profile named with one of these is a YAML file of RobotProfile fields."""
MAX_RADIUS = 2.0
"""Largest footprint radius [m]: a 4 m wide robot drives no indoor map (120 meant as mm would)."""
MAX_SPEED = 5.0
"""Fastest forward speed [m/s] (indoor robots: up to 2-3 m/s; the fast Jackal's controller 2.0)."""
MAX_TURN_RATE = 10.0
"""Fastest turn [rad/s] (the Burger 2.84, the fast Jackal 4.0; 160 meant as deg/s would pass)."""


@dataclass(frozen=True)
class RobotProfile:
    """Limits of a circular differential-drive robot."""

    name: str = "turtlebot3_burger"
    """Profile name (`robot_profile(name)`)."""
    radius: float = 0.105
    """Footprint radius [m]."""
    v_min: float = 0.0
    """Minimum forward speed [m/s] of the local planners (0: they never reverse)."""
    v_max: float = 0.22
    """Maximum forward speed [m/s]."""
    w_max: float = 2.84
    """Maximum |angular speed| [rad/s]."""
    acc_v: float = 2.5
    """Maximum |linear acceleration| [m/s^2]."""
    acc_w: float = 3.2
    """Maximum |angular acceleration| [rad/s^2]."""
    dt: float = 0.1
    """Control period [s]."""
    substeps: int = 5
    """Simulator integration sub-steps per control period [-]."""
    v_reverse: float = 0.22
    """Fastest reverse speed [m/s] a recovery may command below `v_min` (the navigation loop's
    backup, `NavigatorConfig.backup_distance`); 0: none. The simulated motors take [min(v_min,
    -v_reverse), v_max] (`clip_command(reverse=True)`). The Burger's: turtlebot3_teleop drives it
    back at up to its forward limit; the Jackal profiles keep it (well inside their controller's
    limits)."""
    platform: str = ""
    """The physical robot whose realism settings apply (a realism profile's `robots` key); "" is
    the profile's own name."""

    def __post_init__(self) -> None:
        check_kinds("RobotProfile", self)
        check_range("RobotProfile", "radius", self.radius, 0.0, MAX_RADIUS, low_open=True)
        check_range("RobotProfile", "v_max", self.v_max, 0.0, MAX_SPEED, low_open=True)
        check_range("RobotProfile", "w_max", self.w_max, 0.0, MAX_TURN_RATE, low_open=True)
        check_range("RobotProfile", "acc_v", self.acc_v, 0.0, low_open=True)
        check_range("RobotProfile", "acc_w", self.acc_w, 0.0, low_open=True)
        check_range("RobotProfile", "dt", self.dt, 0.0, 1.0, low_open=True)
        check_range("RobotProfile", "substeps", self.substeps, 1, 100)
        check_range("RobotProfile", "v_min", self.v_min, -self.v_max, self.v_max)
        check_range("RobotProfile", "v_reverse", self.v_reverse, 0.0)
        if not self.platform:
            object.__setattr__(self, "platform", self.name)

    def clip_command(self, command: ArrayLike, reverse: bool = False) -> NDArray[np.float64]:
        """Commands (..., 2) [v, w] clipped to the local planners' velocity limits (v in [v_min,
        v_max]), or, with `reverse`, to what the motors take (v down to -v_reverse: a recovery's
        backup); a command with a NaN or inf in it becomes (0, 0): stop."""
        cmd = np.asarray(command, dtype=np.float64)
        cmd = np.where(np.isfinite(cmd).all(axis=-1, keepdims=True), cmd, 0.0)
        low = np.array([min(self.v_min, -self.v_reverse) if reverse else self.v_min, -self.w_max])
        high = np.array([self.v_max, self.w_max])
        return np.minimum(np.maximum(cmd, low), high)  # np.clip's definition, without its overhead


TURTLEBOT3_BURGER = RobotProfile()
"""ROBOTIS TurtleBot3 Burger: radius 0.105 m, v in [0, 0.22] m/s (back at up to 0.22 m/s in a
recovery), |w| <= 2.84 rad/s, accelerations 2.5 m/s^2 and 3.2 rad/s^2."""

JACKAL = RobotProfile(name="jackal", radius=0.25, v_min=0.0, v_max=0.5, w_max=1.57, acc_v=2.0, acc_w=3.0)
"""Clearpath Jackal as BARN runs it: a 0.25 m disc for its 0.508 x 0.430 m body (circumscribed
radius 0.33 m; half its width and length, 0.22-0.25 m; BARN inflates by two 0.15 m cells),
v <= 0.5 m/s (BARN's move_base limit), |w| <= 1.57 rad/s, accelerations 2.0 m/s^2 and 3.0 rad/s^2
(an estimate of what its motors deliver: no Clearpath source states one; jackal_control's
limiter caps of 20 m/s^2 and 25 rad/s^2 and jackal_navigation's planner limits of 10 and 20 are
far above what a 17 kg base accelerates at)."""

JACKAL_FAST = RobotProfile(
    name="jackal_fast", platform="jackal", radius=0.25, v_min=0.0, v_max=2.0, w_max=4.0, acc_v=2.0, acc_w=3.0
)
"""The Jackal at its real speed limits, those of its velocity controller (Clearpath jackal_control
config/control.yaml: 2.0 m/s, 4.0 rad/s) instead of BARN's move_base limits; footprint and
accelerations as `JACKAL` (the controller's own acceleration caps, 20 m/s^2 and 25 rad/s^2, are a
limiter, not what the motors deliver); the Jackal's realism settings."""

PROFILES = {p.name: p for p in (TURTLEBOT3_BURGER, JACKAL, JACKAL_FAST)}
REQUIRED_FIELDS = ("radius", "v_max", "w_max", "acc_v", "acc_w")
"""Fields a robot profile YAML must state: a robot's own footprint and limits, not the Burger's
defaults (v_min 0, dt 0.1 s and the rest may be left out)."""


def robot_profile(name: str) -> RobotProfile:
    """A built-in profile by name, or a YAML file of RobotProfile fields (`PROFILE_SUFFIXES`),
    named after the file unless it says `name:` (without one it was the Burger's, and took the
    Burger's realism settings)."""
    if name in PROFILES:
        return PROFILES[name]
    if name.endswith(PROFILE_SUFFIXES):
        data = read_yaml(name) or {}
        with naming_file(name):
            missing = [f for f in REQUIRED_FIELDS if f not in data] if isinstance(data, dict) else []
            if missing:
                raise ConfigError(
                    f"RobotProfile: missing field(s) {missing}; a robot file states its limits "
                    f"{list(REQUIRED_FIELDS)} (none is taken from the Burger)"
                )
            return from_dict(RobotProfile, {"name": Path(name).stem, **data} if isinstance(data, dict) else data)
    raise ConfigError(f"unknown robot profile {name!r}; known: {sorted(PROFILES)}, or a YAML file of its fields")
