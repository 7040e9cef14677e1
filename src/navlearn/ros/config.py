"""Settings of the navigation node: `NodeConfig`, whose fields are the node's ROS parameters and
the options of `navlearn ros navigate` (light to import: no planners, no rospy)."""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass

from navlearn.config import check_kinds, check_range
from navlearn.errors import ConfigError
from navlearn.planning.neural import DEFAULT_MAX_SIZE, check_window_side
from navlearn.registry import GLOBAL_PLANNERS, LOCAL_PLANNERS, check_planner

TOPIC_NAME = re.compile(r"[A-Za-z/~][A-Za-z0-9_/]*")
"""A ROS graph resource name (ROS wiki, Names): rospy fails on others only once the node runs."""

MAX_SIM_SPEED = 100.0
"""The ROS sim's fastest speed [simulated seconds per wall-clock second] (`navlearn ros sim --speed`)."""
POSE_SOURCES = ("odom", "tf")
NODE_MOVERS = ("off", "lidar")
"""The node's sources of moving obstacles (`NavigatorConfig.movers` but "oracle": no truth on a robot)."""


@dataclass(frozen=True)
class NodeConfig:
    """Settings of the navigation node (ROS parameters of the same names)."""

    map_topic: str = "map"
    """nav_msgs/OccupancyGrid in (latched)."""
    odom_topic: str = "odom"
    """nav_msgs/Odometry in: the robot's velocity, and its pose unless `pose_source` is "tf"."""
    scan_topic: str = "scan"
    """sensor_msgs/LaserScan in, from a lidar at the robot's centre facing forward."""
    goal_topic: str = "move_base_simple/goal"
    """geometry_msgs/PoseStamped in (RViz's "2D Nav Goal")."""
    action_topic: str = "move_base"
    """Namespace of the move_base_msgs/MoveBaseAction server (goal, cancel, feedback, result), as
    move_base's; "" for none (move_base itself running beside the node)."""
    cmd_vel_topic: str = "cmd_vel"
    """geometry_msgs/Twist out."""
    plan_topic: str = "~plan"
    """nav_msgs/Path out (latched)."""
    markers_topic: str = "~candidates"
    """visualization_msgs/MarkerArray out: the candidate trajectories and the chosen one."""
    frame_id: str = "map"
    """Frame of the map, the goal, the plan and the markers."""
    base_frame: str = "base_link"
    """The robot's frame (where the lidar sits, facing forward)."""
    pose_source: str = "odom"
    """"odom": the odometry's pose is the robot's pose in `frame_id` (a simulator, or odometry in the
    map frame); "tf": the pose is tf's `frame_id` -> `base_frame` (e.g. a localizer's map -> odom
    chained with odom -> base_link), looked up at each odometry message."""
    rate: float = 10.0
    """Control rate [Hz]: the robot profile's 1 / dt (`core.check_rate`)."""
    scan_timeout: float = 0.5
    """Age of the latest scan beyond which the robot stops [s]."""
    odom_timeout: float = 0.5
    """Age of the latest odometry beyond which the robot stops [s]."""
    replan_period: float = 1.0
    """Re-plan from the current pose this often [s] (0: never)."""
    progress_timeout: float = 10.0
    """Stall check: a robot within 0.5 m of one spot this long [s] is sent another way
    (`NavigatorConfig.progress_timeout`; 0: off)."""
    backup_distance: float = 0.0
    """After a stall, back up this far [m] when the costmap behind is clear, at 0.025 m/s
    (`NavigatorConfig.backup_distance`; 0: off; Nav2's BackUp default: 0.15)."""
    global_planner: str = "astar"
    """A registered global planner (`navlearn.registry`: astar, neural, neural_fallback, ...) or a model file."""
    global_model: str = ""
    """Model file of the global planner ("": its shipped model)."""
    global_max_window: int = DEFAULT_MAX_SIZE
    """Neural global planners: the largest window side tried [coarse cells, 1..1024]; a smaller one
    bounds a re-plan's time and memory on large maps (BENCHMARKS.md, "windows up to 16 S")."""
    background_replans: bool = True
    """A goal's first plan and its re-plans (periodic, after a new map or a stall) in a worker
    thread, so that the control tick keeps its rate while a slow one runs (zero commands while a
    new goal is planned; `Navigator.background_replans`); false: every plan in the tick, which
    then waits for it."""
    local_planner: str = "dwa"
    """A registered local planner (dwa, teacher, bc, ppo, learned, ...) or a model file."""
    local_model: str = ""
    """Model file of the local planner ("learned" without one: the shipped PPO-refined model)."""
    robot: str = "turtlebot3_burger"
    """A built-in robot profile name or a YAML file of RobotProfile fields."""
    dwa_config: str = ""
    """YAML file of DWAConfig fields ("" for the defaults)."""
    movers: str = "off"
    """Moving obstacles the local planner is told of: "off" (none) or "lidar" (the lidar tracker's
    tracks, `NavigatorConfig.movers`), which the motion-aware planners read (dwa_dynamic,
    bc_crowd, ppo_crowd; without it they see no motion)."""
    inflation_radius: float = 0.55
    """Costmap inflation radius [m]."""
    cost_scaling: float = 3.0
    """Costmap cost_scaling_factor [1/m]."""

    def __post_init__(self) -> None:
        check_kinds("NodeConfig", self, (str, bool, int, float))  # every parameter, before its range
        check_range("NodeConfig", "rate", self.rate, 0.0, 1000.0, low_open=True)
        check_range("NodeConfig", "scan_timeout", self.scan_timeout, 0.0, 60.0, low_open=True)  # else no stop
        check_range("NodeConfig", "odom_timeout", self.odom_timeout, 0.0, 60.0, low_open=True)
        check_range("NodeConfig", "replan_period", self.replan_period, 0.0)
        check_range("NodeConfig", "progress_timeout", self.progress_timeout, 0.0)
        check_range("NodeConfig", "backup_distance", self.backup_distance, 0.0, 1.0)
        check_range("NodeConfig", "inflation_radius", self.inflation_radius, 0.0)
        check_range("NodeConfig", "cost_scaling", self.cost_scaling, 0.0)
        check_planner(GLOBAL_PLANNERS, self.global_planner)
        check_window_side("NodeConfig.global_max_window", self.global_max_window)
        if self.pose_source not in POSE_SOURCES:
            raise ConfigError(f"NodeConfig.pose_source must be one of {POSE_SOURCES}, got {self.pose_source!r}")
        if self.movers not in NODE_MOVERS:
            raise ConfigError(f"NodeConfig.movers must be one of {NODE_MOVERS}, got {self.movers!r}")
        check_planner(LOCAL_PLANNERS, self.local_planner)
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name == "action_topic" and value == "":  # no action server
                continue
            if field.name.endswith("_topic") and not TOPIC_NAME.fullmatch(value):
                raise ConfigError(
                    f"NodeConfig.{field.name} must be a ROS topic name (a letter, '/' or '~', then letters, "
                    f"digits, '_' and '/'), got {value!r:.60}"
                )

    @classmethod
    def field_names(cls) -> list[str]:
        """The parameter names."""
        return [f.name for f in dataclasses.fields(cls)]
