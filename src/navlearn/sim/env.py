"""Gymnasium environment `navlearn/DWASelect-v0`: choose one of the DWA's 63 candidates.

The environment drives the navigation loop (`navlearn.navigation.Navigator`: goal checks,
re-planning on the map plus the lidar returns seen, command limits); the agent takes the local
planner's choice. Each step the DWA planner evaluates its lattice (rollouts, critics, validity);
the observation is the paper's 511-dim vector of that cycle (`navlearn.control.learned.features`); the action
Discrete(63) is the candidate executed for one control period (0.1 s); any other action (a
negative, float or string index) raises `InputError`. The episode terminates at
the goal or on a collision (with the true grid or a mover: `info["mover_collision"]`) and is
truncated at the scenario's time limit. A scenario's movers step with the world; random scenarios
get `walkers` pedestrians (`navlearn.sim.crowds.with_walkers`). Under a realism profile the agent
sees what the navigator sees (the pose estimate, the odometry, the profile's lidar). Importing
this module registers the id:

    import gymnasium as gym, navlearn.sim.env
    env = gym.make("navlearn/DWASelect-v0", scenario="static")

Reward per step (weights in `RewardConfig`):
  progress * (path distance to the goal before - after) [per m]
  - safety * max(0, safe_distance - clearance) [per m of intrusion]
  - smoothness * (|dv| / (acc_v dt) + |dw| / (acc_w dt)) [per unit of the largest change]
  - intrusion * dt within 0.5 m of a person
  - time, + goal on arrival, - collision (+ mover_collision for a mover) on a collision,
  - timeout on truncation.
By default (`RewardConfig.progress_on` "plan", as the shipped models were trained) the path
distance is measured along the navigation loop's current plan from the true pose: a re-plan
(every `replan_period`, around what the lidar has seen) changes it without the robot moving, so
the progress term is not a potential of the state; "map" measures it on the known map
(`MapDistance`), a potential of the true pose. Elapsed time is not observed, so the timeout
penalty is not predictable from the observation (SB3 still bootstraps a truncation);
`RewardConfig(timeout=0)` keeps the reward Markov (the shipped models had timeout 20).
Info: at reset `scenario`, `robot` (the profile drawn) and `valid` (the candidates' validity
mask, also in the observation); each step `was_valid` (the action's), `outcome` (None,
"success", "collision" or "timeout"; success is judged on the pose estimate, and with it
`arrived_true` says whether the true pose is at the goal too), `mover_collision` and `valid`;
`action_masks()` gives `valid` for sb3-contrib's MaskablePPO. `render_mode="rgb_array"`:
`render()` draws the episode now (for Gymnasium's RecordVideo; whole episodes are drawn by
`navlearn simulate --plot` and the GIF writers of `navlearn.sim.render`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from navlearn.config import check_range, fits
from navlearn.control.base import Command, Scan
from navlearn.control.dwa import DWAConfig, DWACycle, DWAPlanner
from navlearn.control.dwa.planner import OBSERVATION_VARIANTS
from navlearn.control.kinematics import robot_profile
from navlearn.control.learned.features import build_observation, observation_size
from navlearn.errors import ConfigError, InputError
from navlearn.maps import FAMILIES, Costmap
from navlearn.maps.costmap import INSCRIBED
from navlearn.navigation import NavigatorConfig, Situation, Step
from navlearn.navigation.navigator import goal_reached
from navlearn.planning.distance import distance_to
from navlearn.registry import make_global_planner
from navlearn.sim.crowds import walker_range, with_walker_count
from navlearn.sim.episode import PERSONAL_SPACE, Simulation
from navlearn.sim.realism import RealismConfig, realism_profile
from navlearn.sim.scenarios import Scenario, load_scenario, random_scenario

ENV_ID = "navlearn/DWASelect-v0"


MAX_OBSTACLES = 100
"""Most unmapped obstacles of a training episode (the presets use 2)."""
NEIGHBOURHOOD = np.array([(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1)], np.int64)
"""The 3 x 3 cells (row, col offsets) around a point's cell."""
PROGRESS_MEASURES = ("plan", "map")
"""What the progress reward measures the distance to the goal on (`RewardConfig.progress_on`)."""


@dataclass(frozen=True)
class RewardConfig:
    """Reward weights (module docstring)."""

    progress: float = 10.0
    """Reward per metre of progress along the path [1/m]."""
    safety: float = 2.0
    """Penalty per metre of clearance below safe_distance, per step [1/m]."""
    safe_distance: float = 0.15
    """Clearance under which the safety penalty applies [m]."""
    smoothness: float = 0.05
    """Penalty per unit of normalised velocity change [-]."""
    time: float = 0.01
    """Penalty per step [-]."""
    goal: float = 20.0
    """Reward on arrival [-]."""
    collision: float = 50.0
    """Penalty on a collision [-]."""
    timeout: float = 20.0
    """Penalty on truncation at the time limit [-]."""
    mover_collision: float = 0.0
    """Extra penalty on a collision with a mover, on top of `collision` [-]."""
    intrusion: float = 0.0
    """Penalty per second spent within personal space (0.5 m) of a person [1/s]."""
    progress_on: str = "plan"
    """What `progress` measures the distance to the goal on: "plan", along the navigation loop's
    current plan (the shipped models'; re-plans move it); "map", the known map's shortest
    distance for the robot's footprint (`MapDistance`: a potential of the true pose, which
    neither re-plans nor the pose estimate change)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name != "progress_on":
                check_range("RewardConfig", f.name, getattr(self, f.name), 0.0)
        if self.progress_on not in PROGRESS_MEASURES:
            raise ConfigError(f"RewardConfig.progress_on must be one of {PROGRESS_MEASURES}, got {self.progress_on!r}")


class MapDistance:
    """The shortest distance [m] to a scenario's goal on its known map, for the robot's footprint:
    8-connected over the cells the robot's centre may take (`planning.distance.distance_to`; up
    to 8 % above the straight line), interpolated bilinearly between the four cell centres around
    a point, so that it is continuous as the robot moves; beside a blocked cell, the least of (a
    reachable neighbour's distance + the straight line to its centre), which may step by a few
    cm where a cell comes into or leaves the 3 x 3 neighbourhood; inf where no cell around the
    point reaches the goal."""

    def __init__(self, scenario: Scenario) -> None:
        radius = robot_profile(scenario.robot).radius
        costmap = Costmap.from_grid(scenario.grid, robot_radius=radius, inflation_radius=radius)
        (goal,), _ = costmap.world_to_cell(np.asarray(scenario.goal, dtype=np.float64))
        self.costmap = costmap
        self.field = distance_to(costmap.data >= INSCRIBED, (int(goal[0]), int(goal[1]))) * costmap.resolution

    def __call__(self, xy: np.ndarray) -> float:
        rows, cols = self.field.shape
        ox, oy, yaw = self.costmap.origin
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy = float(xy[0]) - ox, float(xy[1]) - oy
        col = (c * dx + s * dy) / self.costmap.resolution - 0.5  # in cell-centre units along the grid
        row = (-s * dx + c * dy) / self.costmap.resolution - 0.5
        r0, c0 = int(np.floor(row)), int(np.floor(col))
        if 0 <= r0 < rows - 1 and 0 <= c0 < cols - 1:
            f = self.field[r0 : r0 + 2, c0 : c0 + 2]
            if np.isfinite(f).all():
                fr, fc = row - r0, col - c0
                return float((f[0, 0] * (1 - fc) + f[0, 1] * fc) * (1 - fr) + (f[1, 0] * (1 - fc) + f[1, 1] * fc) * fr)
        return self._beside_blocked(np.asarray(xy, dtype=np.float64))

    def _beside_blocked(self, xy: np.ndarray) -> float:
        """The least of (a cell's distance + the straight line [m] to its centre) over the 3 x 3
        cells around the cell of `xy`; inf where none reaches the goal."""
        rows, cols = self.field.shape
        (cell,), _ = self.costmap.world_to_cell(xy)
        around = cell[None, :] + NEIGHBOURHOOD
        around = around[(around[:, 0] >= 0) & (around[:, 0] < rows) & (around[:, 1] >= 0) & (around[:, 1] < cols)]
        if len(around) == 0:
            return float("inf")
        centres = self.costmap.cell_to_world(around)
        return float(np.min(self.field[around[:, 0], around[:, 1]] + np.hypot(*(centres - xy).T)))


ROBOTS = ("turtlebot3_burger",)
"""The robots of random scenarios by default."""


class DWASelectEnv(gym.Env[np.ndarray, np.int64]):
    """See the module docstring. `scenario` fixes the task (a name, a YAML path or a Scenario);
    without it every reset draws a `random_scenario` on a generated map of `families`, its seed
    (which fixes the map) from [scenario_seeds[0], scenario_seeds[1]) (keep training maps apart
    from evaluation maps). `global_planner`: a registered global planner or a model file
    (`navlearn.registry`) that plans and re-plans the path the candidates follow. `dwa`: the
    DWA whose candidates are chosen from (its observed critics set the observation's size).
    `walkers` (low, high): pedestrians added to each random scenario, drawn from low..high (seeded
    by the scenario's seed); `react_to_robot` whether they yield to the robot, but for a
    `distracted` share of them who never notice it; `realism` a realism profile (a name, a YAML
    path or a `RealismConfig`; default ideal); `movers` what the DWA is told of the moving
    obstacles (`NavigatorConfig.movers`: off, lidar, oracle); `robots` the robot profiles of
    random scenarios, one drawn per reset when there are several (a fixed scenario drives its own
    robot). The navigation loop re-plans every `replan_period` [s] without the stall check
    (`NavigatorConfig.progress_timeout` 0), so that an episode's outcome is the policy's."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Path | Scenario | None = None,
        families: tuple[str, ...] = FAMILIES,
        n_obstacles: int = 2,
        reward: RewardConfig | None = None,
        replan_period: float = 1.0,
        scenario_seeds: tuple[int, int] = (0, 2**31),
        global_planner: str = "astar",
        dwa: str | DWAConfig | None = None,
        walkers: tuple[int, int] = (0, 0),
        react_to_robot: bool = True,
        distracted: float = 0.0,
        realism: str | RealismConfig | None = None,
        movers: str = "off",
        robots: tuple[str, ...] = ROBOTS,
        render_mode: str | None = None,
    ) -> None:
        seeds_ok = isinstance(scenario_seeds, (tuple, list)) and len(scenario_seeds) == 2
        if not (
            seeds_ok
            and all(fits(int, n) for n in scenario_seeds)
            and 0 <= scenario_seeds[0] < scenario_seeds[1] <= 2**31
        ):
            raise ConfigError(f"scenario_seeds must be integers 0 <= low < high <= 2**31, got {scenario_seeds!r}")
        self.scenario_seeds = (int(scenario_seeds[0]), int(scenario_seeds[1]))
        for name, value, kind in (
            ("scenario", scenario, (str, Path, Scenario)),
            ("reward", reward, RewardConfig),
            ("dwa", dwa, (str, DWAConfig)),
            ("realism", realism, (str, RealismConfig)),
        ):
            if value is not None and not isinstance(value, kind):
                raise ConfigError(f"DWASelectEnv {name} must be {_names(kind)} or None, got {value!r:.60}")
        for name, value in (("global_planner", global_planner), ("movers", movers)):
            if not isinstance(value, str):
                raise ConfigError(f"DWASelectEnv {name} must be a name (str), got {value!r:.60}")
        if not isinstance(react_to_robot, bool | np.bool_):  # "no" is a true string
            raise ConfigError(f"DWASelectEnv react_to_robot must be True or False, got {react_to_robot!r:.60}")
        if isinstance(robots, str) or not (
            isinstance(robots, tuple | list) and all(isinstance(r, str) for r in robots)
        ):
            raise ConfigError(f"DWASelectEnv robots must be a tuple of robot profile names, got {robots!r:.60}")
        check_range("DWASelectEnv", "n_obstacles", n_obstacles, 0, MAX_OBSTACLES, integer=True)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"DWASelectEnv render_mode must be 'rgb_array' or None, got {render_mode!r:.60}")
        self.render_mode = render_mode
        self.fixed = load_scenario(scenario) if isinstance(scenario, str | Path) else scenario
        self.walkers = walker_range("walkers", walkers)
        if self.fixed is not None and (self.walkers != (0, 0) or tuple(robots) != ROBOTS):
            raise ConfigError(
                "DWASelectEnv walkers and robots apply to random scenarios; a fixed scenario has its own movers "
                "and robot (edit the scenario, or leave scenario out)"
            )
        if isinstance(dwa, str):
            if dwa not in OBSERVATION_VARIANTS:
                raise ConfigError(
                    f"DWASelectEnv dwa must be {', '.join(OBSERVATION_VARIANTS)} or a DWAConfig, got {dwa!r}"
                )
            dwa = DWAConfig(critics=OBSERVATION_VARIANTS[dwa])
        if any(f not in FAMILIES for f in families) or not families:
            raise ConfigError(f"families must be a non-empty subset of {FAMILIES}, got {families}")
        self.families = tuple(families)
        self.n_obstacles = n_obstacles
        self.react_to_robot = react_to_robot
        check_range("DWASelectEnv", "distracted", distracted, 0.0, 1.0)
        self.distracted = distracted
        self.realism = realism_profile(realism) if isinstance(realism, str) else realism
        self.reward_config = reward or RewardConfig()
        # no stall recovery: the policy's own choices (and the DWA's recovery) decide an episode,
        # as when the shipped models were trained
        self.navigation = NavigatorConfig(replan_period=replan_period, movers=movers, progress_timeout=0.0)
        self.robots = (self.fixed.robot,) if self.fixed else tuple(robots)
        if not self.robots:
            raise ConfigError("robots needs at least one robot profile")
        self.planners = {name: DWAPlanner(robot_profile(name), dwa) for name in self.robots}
        """The DWA of each robot profile; `planner` is the current episode's."""
        self.planner = self.planners[self.robots[0]]
        self.global_planner = make_global_planner(global_planner)
        k = self.planner.config.n_candidates
        size = observation_size(k, len(self.planner.observed))
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
        self.action_space = spaces.Discrete(k)
        self.sim: Simulation | None = None
        self.cycle: DWACycle | None = None
        self.begun: Situation | Step | None = None
        """What the navigation loop made of this cycle: a situation to choose in, or its own step."""
        self.ended = ""
        """How the current episode ended ("" while it runs): step() then needs a reset()."""
        self._distance: MapDistance | None = None
        """The episode's map distances (`RewardConfig.progress_on` "map"), else None."""
        self._scan: Scan | None = None
        """This cycle's scan (for `render`)."""
        self._trail: list[np.ndarray] = []
        """The true poses of the episode so far (for `render`)."""

    def _observe(self) -> np.ndarray:
        """Sense, run the navigation loop's checks and re-planning, and evaluate the DWA's
        candidates: the observation of this cycle (the DWA evaluates even at the goal, for the
        terminal observation and the last progress reward)."""
        assert self.sim is not None
        scan = self._scan = self.sim.sense()
        self.begun = self.sim.navigator.begin(self.sim.robot.time)
        self.cycle = self.planner.evaluate(self.sim.robot.observed_state, scan)
        return build_observation(self.cycle, self.sim.robot.observed_state, self.sim.robot.goal, scan)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        for _ in range(100):
            if self.fixed is not None:
                scenario = self.fixed
            else:
                family = self.families[int(self.np_random.integers(len(self.families)))]
                scenario_seed = int(self.np_random.integers(*self.scenario_seeds))
                robot = (
                    self.robots[int(self.np_random.integers(len(self.robots)))]
                    if len(self.robots) > 1
                    else self.robots[0]
                )
                scenario = random_scenario(family, scenario_seed, n_obstacles=self.n_obstacles, robot=robot)
                self.planner = self.planners[robot]
                scenario = with_walker_count(
                    scenario, self.walkers, scenario_seed, self.react_to_robot, self.distracted
                )
            self.sim = Simulation(
                scenario,
                self.global_planner,
                self.planner,
                int(self.np_random.integers(2**31)),
                navigation=self.navigation,
                realism=self.realism,
            )
            if self.sim.reference_path is not None:
                break
            if self.fixed is not None:
                raise ConfigError(f"scenario {scenario.name!r}: {self.sim.no_path_reason}")
        assert self.sim is not None
        obs = self._observe()
        self.ended = ""
        self._distance = MapDistance(scenario) if self.reward_config.progress_on == "map" else None
        self._trail = [self.sim.robot.pose.copy()]
        self._remaining = self._distance_left()
        info = {"scenario": scenario.name, "robot": self.planner.profile.name, "valid": self.cycle.valid.copy()}  # type: ignore[union-attr]
        return obs, info

    def step(self, action: np.int64) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.sim is None or self.cycle is None or self.begun is None:
            raise InputError("DWASelectEnv.step before reset(): call reset() first")
        if self.ended:
            raise InputError(f"the episode has ended ({self.ended}): call reset() before step()")
        if isinstance(action, (bool, np.bool_)) or not self.action_space.contains(action):
            raise InputError(
                f"action must be an integer candidate index in [0, {self.planner.config.n_candidates}), got {action!r}"
            )
        rc, robot = self.reward_config, self.sim.robot
        prof = robot.profile
        index = int(action)
        v, w = self.cycle.commands[index]
        if isinstance(self.begun, Situation):
            command = self.sim.navigator.finish(self.begun, Command(float(v), float(w), "select", self.cycle)).command
        else:  # the navigator ended the cycle itself (at the goal: a stop)
            command = self.begun.command
        was_valid = bool(self.cycle.valid[index])
        previous = robot.velocity.copy()
        collided = robot.step(command)
        self._trail.append(robot.pose.copy())
        change = robot.velocity - previous
        reward = -rc.time - rc.smoothness * (
            abs(change[0]) / (prof.acc_v * prof.dt) + abs(change[1]) / (prof.acc_w * prof.dt)
        )
        reward -= rc.safety * max(0.0, rc.safe_distance - robot.clearance())
        if rc.intrusion and robot.people_distance() < PERSONAL_SPACE:
            reward -= rc.intrusion * prof.dt
        terminated = truncated = False
        info: dict[str, Any] = {"was_valid": was_valid, "outcome": None, "mover_collision": robot.mover_collision}
        if collided:
            reward -= rc.collision + (rc.mover_collision if robot.mover_collision else 0.0)
            terminated = True
            info["outcome"] = "collision"
            obs = build_observation(self.cycle, robot.observed_state, robot.goal, robot.scan())
        else:
            obs = self._observe()
            remaining = self._distance_left()
            if np.isfinite(remaining) and np.isfinite(self._remaining):  # "map": a point no free cell reaches
                reward += rc.progress * (self._remaining - remaining)
            self._remaining = remaining
            if goal_reached(self.planner, robot.observed_state):
                reward += rc.goal
                terminated = True
                info["outcome"] = "success"
                info["arrived_true"] = goal_reached(self.planner, robot.state)  # the estimate judged it
            elif robot.steps >= robot.max_steps:
                reward -= rc.timeout
                truncated = True
                info["outcome"] = "timeout"
        info["valid"] = self.cycle.valid.copy()
        self.ended = info["outcome"] or ""
        return obs, float(reward), terminated, truncated, info

    def action_masks(self) -> NDArray[np.bool_]:
        """The candidates' validity mask now (63,), as sb3-contrib's MaskablePPO asks for it (the
        same as `info["valid"]`); PPO here keeps every action and masks softly."""
        if self.cycle is None:
            raise InputError("DWASelectEnv.action_masks before reset(): call reset() first")
        return self.cycle.valid.copy()

    def render(self) -> np.ndarray | None:
        """With render_mode "rgb_array": an RGB image (H, W, 3) uint8 of the episode now, over the
        whole map (`render.state_image`: plan, trail, robot, lidar returns, people, carts and
        doors; 0.03 s on the obstacle map); None without a render mode, as Gymnasium's envs answer."""
        if self.render_mode is None:
            return None
        if self.sim is None:
            raise InputError("DWASelectEnv.render before reset(): call reset() first")
        from navlearn.sim.render import state_image

        robot = self.sim.robot
        hits = self._scan.points(robot.pose) if self._scan is not None else np.zeros((0, 2))
        movers = robot.movers
        return state_image(
            robot.scenario,
            robot.pose,
            self.sim.navigator.path,
            np.array(self._trail),
            hits,
            movers.discs() if movers is not None else np.zeros((0, 3)),
            movers.boxes() if movers is not None else np.zeros((0, 5)),
        )

    def _distance_left(self) -> float:
        """The distance [m] to the goal from the true pose that the progress reward measures."""
        assert self.sim is not None
        xy = self.sim.robot.pose[:2]
        return self._distance(xy) if self._distance is not None else self.planner.remaining_distance(xy)


def _names(kind: type | tuple[type, ...]) -> str:
    """'str or Scenario' for (str, Scenario)."""
    return " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))


def make_vector_env(
    n: int, autoreset_mode: gym.vector.AutoresetMode = gym.vector.AutoresetMode.NEXT_STEP, **kwargs: Any
) -> gym.vector.SyncVectorEnv:
    """n environments of `kwargs` stepped together (Gymnasium's SyncVectorEnv), reset as
    `autoreset_mode` says (Gymnasium's default NEXT_STEP; SAME_STEP as SB3's VecEnvs reset)."""
    return gym.vector.SyncVectorEnv([lambda: DWASelectEnv(**kwargs) for _ in range(n)], autoreset_mode=autoreset_mode)


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="navlearn.sim.env:DWASelectEnv")
