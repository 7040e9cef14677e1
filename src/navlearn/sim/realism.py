"""Realism profiles: how far the simulated robot departs from the perfect world.

`ideal` (the default) is the simulator as it always was: the command reached within the
acceleration limits at once, exact odometry handed to the navigator, and every robot, the Jackal
too, with the default lidar (`LidarConfig()`: the TurtleBot3's LDS-01, 360 degrees to 3.5 m). A
profile is a YAML file of `RealismConfig` fields: the shipped ones are
`navlearn/data/realism/<name>.yaml` (`realism_profile("realistic")`), a user's own a file path.
Every parameter of the shipped `realistic` profile names its source in that file.

What a profile sets (`navlearn.sim.drive` applies it):
- actuation: a latency between a command and its application, a first-order motor lag on top of
  the acceleration limits, per-episode wheel-scale errors and per-period wheel slip;
- localisation: the navigator gets a pose estimate, dead-reckoned from the wheel odometry and
  corrected every `period` to the true pose plus Gaussian error (as AMCL gives; each correction's
  error drawn afresh); collisions are judged on the true pose, the goal's arrival, as the robot
  judges it, on the estimate (the metrics' final goal error is the true pose's);
- per robot profile: the lidar (field of view, beams, range limits, noise, dropouts) and its
  scan period, and the wheel track the wheel errors act over.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

from navlearn.config import check_range, from_dict, read_yaml
from navlearn.errors import ConfigError
from navlearn.sim.lidar import LidarConfig


@dataclass(frozen=True)
class ActuationConfig:
    """How a commanded velocity becomes the robot's motion."""

    latency: float = 0.0
    """Delay from a command to its application [s]."""
    motor_tau: float = 0.0
    """Time constant of the first-order response of (v, w) to the command, within the acceleration
    limits [s] (0: the ideal ramp)."""
    wheel_scale_std: float = 0.0
    """Standard deviation of each wheel's effective radius error, drawn once per episode [-]."""
    slip_std: float = 0.0
    """Standard deviation of each wheel's slip, drawn every control period [-]."""

    def __post_init__(self) -> None:
        check_range("ActuationConfig", "latency", self.latency, 0.0, 2.0)
        check_range("ActuationConfig", "motor_tau", self.motor_tau, 0.0, 5.0)
        check_range("ActuationConfig", "wheel_scale_std", self.wheel_scale_std, 0.0, 0.2)
        check_range("ActuationConfig", "slip_std", self.slip_std, 0.0, 0.5)


@dataclass(frozen=True)
class LocalisationConfig:
    """The pose estimate the navigator gets: wheel odometry, corrected now and then."""

    period: float = 0.0
    """Period of the correction to the true pose [s] (0: never; pure odometry)."""
    position_std: float = 0.0
    """Standard deviation of the corrected estimate's error in x and y [m]."""
    heading_std: float = 0.0
    """Standard deviation of the corrected estimate's heading error [rad]."""

    def __post_init__(self) -> None:
        check_range("LocalisationConfig", "period", self.period, 0.0, 100.0)
        check_range("LocalisationConfig", "position_std", self.position_std, 0.0, 1.0)
        check_range("LocalisationConfig", "heading_std", self.heading_std, 0.0, 1.0)


@dataclass(frozen=True)
class RobotRealism:
    """What is specific to one robot: its lidar and the wheel track."""

    lidar: LidarConfig = field(default_factory=LidarConfig)
    scan_period: float = 0.0
    """Time between two scans [s] (0: a scan every control period); the navigator keeps the last one."""
    track_width: float = 0.16
    """Distance between the wheels [m]."""

    def __post_init__(self) -> None:
        check_range("RobotRealism", "scan_period", self.scan_period, 0.0, 1.0)
        check_range("RobotRealism", "track_width", self.track_width, 0.0, 2.0, low_open=True)


@dataclass(frozen=True)
class RealismConfig:
    """A realism profile (module docstring). `robots` maps a robot platform (`RobotProfile.platform`,
    the profile name of the robot's base profile: "jackal" for both Jackal profiles; a user's robot
    by its own) to its `RobotRealism`. A profile that names robots, or sets wheel errors (which act
    over the wheel track), drives only the robots it names (`robot`)."""

    name: str = "ideal"
    actuation: ActuationConfig = field(default_factory=ActuationConfig)
    localisation: LocalisationConfig = field(default_factory=LocalisationConfig)
    robots: dict[str, RobotRealism] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        if not isinstance(self.robots, dict):
            raise ConfigError(f"RealismConfig.robots must map robot names to settings, got {self.robots!r:.60}")
        for k in self.robots:
            if not (isinstance(k, str) and k.strip()):  # any name a robot file's stem may give
                raise ConfigError(f"RealismConfig.robots: a robot platform is a name, got {k!r}")
        robots = {k: from_dict(RobotRealism, v) if isinstance(v, dict) else v for k, v in self.robots.items()}
        for k, v in robots.items():
            if not isinstance(v, RobotRealism):
                raise ConfigError(f"RealismConfig.robots.{k}: expected a mapping, got {type(v).__name__}")
        object.__setattr__(self, "robots", robots)

    @property
    def ideal(self) -> bool:
        """Whether this is the perfect world (whatever its name)."""
        return dataclasses.replace(self, name="ideal") == IDEAL

    def robot(self, platform: str) -> RobotRealism:
        """The settings of the robot `platform`: ConfigError if this profile names robots or sets
        wheel errors but not this one (its lidar, scan period and wheel track would be guesses);
        the defaults (the ideal lidar, a scan every period) for a profile that needs none."""
        if platform in self.robots:
            return self.robots[platform]
        act = self.actuation
        if self.robots or act.wheel_scale_std > 0 or act.slip_std > 0:
            named = f"names robots {', '.join(self.robots)}" if self.robots else "sets wheel errors"
            raise ConfigError(
                f"realism profile {self.name!r} {named} but not the robot platform {platform!r} (its lidar, scan "
                f"period and wheel track): add robots: {{{platform}: {{track_width: M, lidar: {{...}}}}}} to a copy "
                "of the profile (RobotProfile.platform names the robot)"
            )
        return RobotRealism()


IDEAL = RealismConfig()


def builtin_profiles() -> list[str]:
    """Names of the realism profiles shipped in the package."""
    folder = files("navlearn") / "data" / "realism"
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml"))


def realism_profile(name_or_path: str | Path) -> RealismConfig:
    """A shipped profile by name ("ideal", "realistic") or a profile YAML file."""
    text = str(name_or_path)
    if text in builtin_profiles():
        path = Path(str(files("navlearn") / "data" / "realism" / f"{text}.yaml"))
    elif text.endswith((".yaml", ".yml")) or Path(text).is_file():
        path = Path(text)
    else:
        raise ConfigError(f"unknown realism profile {text!r}: not a YAML file; built-in: {builtin_profiles()}")
    values = read_yaml(path) or {}
    if not isinstance(values, dict):
        raise ConfigError(f"{path}: a realism profile is a YAML mapping of RealismConfig fields")
    try:
        return from_dict(RealismConfig, {"name": path.stem} | values)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except TypeError as exc:
        raise ConfigError(f"{path}: {exc}") from None
