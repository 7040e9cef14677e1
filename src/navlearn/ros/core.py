"""The ROS-free side of the navigation node: its `Navigator` from the node's parameters.

The per-cycle logic is the one navigation loop (`navlearn.navigation.Navigator`); the rospy node
(`navlearn.ros.node`) only converts messages and calls it, so a ROS 2 node is a thin layer too.
On a robot the loop stops instead of running DWA's rotate-in-place recovery when no candidate is
valid ("no_valid_candidate"), and a failed neural plan falls back to A* so the robot is not
stranded.
"""

from __future__ import annotations

from pathlib import Path

from navlearn.config import load_yaml
from navlearn.control.base import LocalPlanner
from navlearn.control.dwa import DWAConfig
from navlearn.control.kinematics import RobotProfile, robot_profile
from navlearn.errors import ConfigError, InputError, require_file
from navlearn.maps import CostmapConfig
from navlearn.navigation import Navigator, NavigatorConfig
from navlearn.planning.neural import DEFAULT_MAX_SIZE
from navlearn.registry import make_global_planner, make_local_planner
from navlearn.ros.config import NodeConfig


def robot_local_planner(name: str, profile: RobotProfile, dwa: DWAConfig | None, model: str) -> LocalPlanner:
    """The local planner of the node's and replay's parameters: a registered name or a model file
    (`navlearn.registry`), "learned" without a model being the shipped PPO-refined model."""
    name = "ppo" if name == "learned" and not model else name
    return make_local_planner(name, profile, dwa, model or None)


def check_rate(rate: float, profile: RobotProfile) -> None:
    """ConfigError unless the control rate [Hz] is the robot's 1 / dt: the planners keep the
    acceleration limits per dt, so at twice the rate the base accelerated twice as hard."""
    if abs(rate * profile.dt - 1.0) > 0.01:
        raise ConfigError(
            f"rate {rate:g} Hz is not the robot profile's 1 / dt = {1.0 / profile.dt:g} Hz: the planners keep "
            f"acc_v and acc_w per dt ({profile.dt:g} s); set rate {1.0 / profile.dt:g} or a profile with "
            f"dt {1.0 / rate:g}"
        )


def check_node_files(config: NodeConfig, rate: bool = True) -> None:
    """The robot profile, DWA config and model files the settings name, and (with `rate`) the
    rate against the robot's dt: read before the node waits for the ROS master (a bad one was
    named only once a master answered)."""
    profile = robot_profile(config.robot)
    if rate:
        check_rate(config.rate, profile)
    if config.dwa_config:
        load_yaml(DWAConfig, config.dwa_config)
    for model in (config.local_model, config.global_model):
        if model:
            require_file(Path(model), "model", InputError)


def node_navigator(config: NodeConfig | None = None) -> Navigator:
    """The navigation loop of the node's parameters: planners resolved through
    `navlearn.registry` (see `robot_local_planner`), the neural
    planner with its A* fallback, no rotate-in-place recovery."""
    cfg = config or NodeConfig()
    profile = robot_profile(cfg.robot)
    check_rate(cfg.rate, profile)
    dwa = load_yaml(DWAConfig, cfg.dwa_config) if cfg.dwa_config else None
    local = robot_local_planner(cfg.local_planner, profile, dwa, cfg.local_model)
    max_window = None if cfg.global_max_window == DEFAULT_MAX_SIZE else cfg.global_max_window
    global_planner = make_global_planner(cfg.global_planner, cfg.global_model or None, True, max_window)
    loop = NavigatorConfig(
        replan_period=cfg.replan_period,
        progress_timeout=cfg.progress_timeout,
        backup_distance=cfg.backup_distance,
        scan_timeout=cfg.scan_timeout,
        odom_timeout=cfg.odom_timeout,
        costmap=CostmapConfig(cfg.inflation_radius, cfg.cost_scaling),
        on_no_valid="stop",
        movers=cfg.movers,
    )
    return Navigator(global_planner, local, profile, loop, background_replans=cfg.background_replans)
