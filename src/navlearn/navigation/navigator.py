"""The one navigation loop: what a robot does each control cycle, over any global and local planner.

`Navigator` takes plain numpy inputs and a `now` [s] from whatever clock its driver uses (the
simulator's step count, ROS time, a test's numbers). The simulator's episodes
(`navlearn.sim.episode`), the Gymnasium environment (`navlearn.sim.env`), behaviour-cloning data
collection and the rospy node all drive it; nothing else implements the cycle.

Per cycle (`step`), in order, each early exit giving a zero command and naming its reason:
1. a goal that waited for the map or the first odometry is planned now; with
   `background_replans`, a goal's first plan runs in the worker thread: "planning" until it is
   ready, then the goal's decision (accepted with its path, or rejected);
2. no goal: "idle"; odometry or scan older than its timeout, or never received: "stale_odom",
   "stale_scan";
3. within the local planner's goal tolerance: "goal_reached" (the goal is dropped);
4. re-planning: every `replan_period` [s] from the current pose, and at once after a new map
   (with `background_replans`, these re-plans run in a worker thread: the cycle goes on with the
   current path and takes the new one at the first cycle after it is ready, re-joined at the
   robot's position then: `rejoined`).
   The re-planner sees the map plus every lidar return seen at a re-plan so far (marked
   occupied; never cleared unless `clear_scans`, which clears the cells each beam passed through,
   as Nav2's obstacle layer does, so that people leave no trails), the same in simulation and on
   a robot, so an unmapped obstacle that blocks the route is planned around. A failed re-plan
   keeps the previous path. Paths are
   spliced to run from the robot's position to the exact goal;
5. with `progress_timeout` > 0, a stall (the robot stayed within `progress_radius` of one spot
   for `progress_timeout` seconds, as Nav2's progress checker judges) keeps the global planner
   off the stretch of the path just ahead (`STALL_KEEPOUT`: marked occupied for the re-planner
   until the goal changes) and re-plans at once (with `background_replans`, in the worker
   thread), from the nearest traversable cell when the
   robot's own is not, so that the robot is sent another way past whatever held it (a passage
   the local planner cannot drive, a local minimum); when no path avoids the marks they are
   dropped and it plans again. On by default (10 s, as Nav2's; 0 turns it off); the learned planners'
   training episodes run without it. With `backup_distance` > 0 (off by default) and a robot
   that may reverse (`RobotProfile.v_reverse`), the stalled robot then first drives straight
   back that far, as Nav2's BackUp behaviour does, when the costmap behind it is clear
   ("backup": a robot wedged between obstacles that no forward candidate can leave);
6. the local planner's command; when its candidate table (`Command.cycle`) has no valid
   candidate, `on_no_valid` decides: "recover" runs the planner's own recovery (DWA: rotate in
   place toward the path), "stop" gives a zero command ("no_valid_candidate");
7. every command passes through the robot profile's limits, NaN and inf becoming 0: "drive".

Goals are checked before planning: off the map, in an occupied, inscribed or unknown cell of the
costmap, or with no path, a goal is rejected with its reason.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from navlearn.config import check_range, finite_number, fits
from navlearn.control.base import Command, LocalPlanner, MoverAware, RobotState, Scan
from navlearn.control.dwa import DWACycle
from navlearn.control.kinematics import RobotProfile
from navlearn.errors import ConfigError, InputError, PluginError
from navlearn.geometry import arc_lengths, polyline_length
from navlearn.maps import Costmap, CostmapConfig, GridMap
from navlearn.maps.costmap import INSCRIBED, NO_INFORMATION, GrowingCostmap
from navlearn.maps.grid import GridSpec
from navlearn.navigation.obstacle_layer import ObstacleLayer
from navlearn.navigation.tracking import LidarTracker, TrackerConfig, track_rows
from navlearn.planning import GlobalPlanner, PlanResult
from navlearn.planning.base import Cancellable, CancelToken, takes_token

ON_NO_VALID = ("recover", "stop")
MOVER_SOURCES = ("off", "lidar", "oracle")
STALL_KEEPOUT = (0.1, 0.5)
"""On a stall, the path is marked occupied, as wide as the robot, from this far beyond twice the
robot's radius to this far beyond it again [m] (along the path from its point nearest the robot):
far enough that the robot's own cell stays outside the marks' inscribed band, long and wide
enough to close a doorway the robot could pass."""
PATH_END_SLACK = 2.0
"""A global path's ends may lie this far from its query's start and goal [cells] (a grid planner's
run from cell centre to cell centre: at most 0.71 cells)."""
TIME_EPS = 1e-9
"""Slack [s] in the re-planning period, so that a clock of n * dt hits every period exactly."""


@dataclass(frozen=True)
class NavigatorConfig:
    """Settings of the navigation loop."""

    replan_period: float = 1.0
    """Re-plan from the current pose this often [s] (0: never)."""
    scan_timeout: float = 0.5
    """Age of the latest scan beyond which the robot stops [s]."""
    odom_timeout: float = 0.5
    """Age of the latest odometry beyond which the robot stops [s]."""
    costmap: CostmapConfig = field(default_factory=CostmapConfig)
    """Inflation of the costmap the goal checks and the global planner see."""
    mark_scans: bool = True
    """Whether re-plans see the lidar returns seen so far (else the map alone)."""
    clear_scans: bool = False
    """Whether a re-plan also clears the marks in the cells its scan's beams passed through before
    their returns (the map's own obstacles stay): moving obstacles leave no trails."""
    on_no_valid: str = "recover"
    """With no valid candidate: "recover" (the local planner's recovery) or "stop"."""
    movers: str = "off"
    """Moving obstacles the local planner is told of (`MoverAware` planners: the DWA family's
    critics): "off" (none), "lidar" (the lidar tracker's confirmed tracks, `tracker`) or "oracle"
    (what the driver hands `update_movers`: the simulator's truth, to tell tracking errors apart)."""
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    """The lidar tracker's settings (movers "lidar")."""
    progress_timeout: float = 10.0
    """A stall: the robot stayed within `progress_radius` of one spot this long [s] (0: never
    checked). Nav2's SimpleProgressChecker defaults: 10 s, 0.5 m. 0 (off) was the default
    until the fresh-seed check in the README's "The progress check"; `navigation:
    {progress_timeout: 0}` gives that loop."""
    progress_radius: float = 0.5
    """Distance the robot must move within `progress_timeout` [m]."""
    backup_distance: float = 0.0
    """After a stall, drive straight back this far [m] before going on, when the costmap behind is
    clear (0: never). Nav2's BackUp behaviour: 0.15 m by default. Needs `RobotProfile.v_reverse` > 0.
    The way back is judged on the map and the returns marked, not on tracked movers, and the loop
    neither re-plans nor marks returns while it lasts (at most twice its time)."""
    backup_speed: float = 0.025
    """Reverse speed of the backup [m/s] (Nav2's BackUp default), at most the robot's `v_reverse`."""

    def __post_init__(self) -> None:
        check_range("NavigatorConfig", "replan_period", self.replan_period, 0.0)
        check_range("NavigatorConfig", "scan_timeout", self.scan_timeout, 0.0, low_open=True)
        check_range("NavigatorConfig", "odom_timeout", self.odom_timeout, 0.0, low_open=True)
        check_range("NavigatorConfig", "progress_timeout", self.progress_timeout, 0.0)
        check_range("NavigatorConfig", "progress_radius", self.progress_radius, 0.0, low_open=True)
        check_range("NavigatorConfig", "backup_distance", self.backup_distance, 0.0, 1.0)
        check_range("NavigatorConfig", "backup_speed", self.backup_speed, 0.0, low_open=True)
        if self.on_no_valid not in ON_NO_VALID:
            raise ConfigError(f"NavigatorConfig.on_no_valid must be one of {ON_NO_VALID}, got {self.on_no_valid!r}")
        if self.movers not in MOVER_SOURCES:
            raise ConfigError(f"NavigatorConfig.movers must be one of {MOVER_SOURCES}, got {self.movers!r}")


SAME_GOAL_M = 0.01
"""A goal within this of the one being driven to, planned or waited for, or of the one reached
while the robot is still there, is that goal [m]: one sent
again and again (a follow-me or behaviour-tree node re-sending it at 10 Hz) keeps its path instead
of stopping to plan anew each time."""


@dataclass(frozen=True)
class GoalDecision:
    """What became of a goal: accepted (and planned), planning (its first plan runs in the worker
    thread; the decision comes in a later cycle's `Step.goal`), waiting (for the map or odometry),
    rejected, with the reason, or unchanged (the goal being driven to or planned, sent again: it
    keeps its path; or the goal reached, sent again while the robot is still there)."""

    status: str
    """"accepted", "planning", "waiting", "rejected" or "unchanged"."""
    reason: str
    path: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class Step:
    """One control cycle's output: the command [v, w] to execute, why, and what to show."""

    command: NDArray[np.float64]
    reason: str
    """"drive", "idle", "planning", "goal_reached", "stale_odom", "stale_scan",
    "no_valid_candidate" or "backup"."""
    cycle: DWACycle | None = None
    """The candidate table behind the command (DWA-family planners), when there is one."""
    new_plan: NDArray[np.float64] | None = None
    """The path (N, 2) [m] when this cycle planned anew."""
    goal: GoalDecision | None = None
    """A decision on the goal made this cycle, or since the last one: on a goal that waited for
    the map or odometry, on one whose first plan ran in the worker thread, or its rejection by a
    new map."""
    mode: str = ""
    """The local planner's mode ("select", "recovery", "goal"); "" when it was not asked."""


@dataclass(frozen=True)
class _Replan:
    """A plan running in the worker thread: its answer to come (the planner's result and its wall
    time [s]) and the token that stops it, the robot's position [m] it was asked at (the path
    starts there), where the planner was asked to plan from [m] (`Navigator._plan_start` for a
    stall's) and the goal [m], when it was asked [s], and whether it is a new goal's first plan or
    a stall's re-plan (else a re-plan of the current goal)."""

    answer: Future[tuple[PlanResult, float]]
    token: CancelToken
    start: NDArray[np.float64]
    origin: NDArray[np.float64]
    goal: NDArray[np.float64]
    asked_at: float
    first: bool = False
    stall: bool = False
    after_map: bool = False
    """The first re-plan of the goal on a new map."""


@dataclass(frozen=True)
class PreparedMap:
    """A map and its costmaps (`Navigator.prepare_map`): the plain one for goal checks, and the
    re-planner's start, which grows as returns are marked (a copy of it: the same one may be set
    again; None with `clear_scans`), with the settings they were built for."""

    grid: GridMap
    costmap: Costmap
    growing: GrowingCostmap | None
    made_for: tuple[float, float, float, bool]
    """Robot radius [m], inflation radius [m], cost scaling and clear_scans."""


def rejoined(path: NDArray[np.float64], position: NDArray[np.float64], reach: float) -> NDArray[np.float64]:
    """`path` (N >= 2, 2) [m] made to start at `position` [m]: from there to the nearest point of
    the segment nearest to it among those beginning within `reach` [m] along the path from its
    start, then on along the path. A re-plan answered in the worker thread starts where the robot
    was when it was asked, and the robot has since moved up to `reach`: the path then neither
    starts behind it nor leads it back, and leaves the planned line only for the step onto it. The
    bound keeps a later stretch that passes close by (beyond a wall, say) from being joined."""
    a, seg = path[:-1], np.diff(path, axis=0)
    length2 = (seg**2).sum(axis=1)
    begins = np.concatenate([[0.0], np.cumsum(np.sqrt(length2))[:-1]])
    t = np.clip(((position - a) * seg).sum(axis=1) / np.maximum(length2, 1e-18), 0.0, 1.0)
    nearest = a + t[:, None] * seg
    distance = np.hypot(*(nearest - position).T)
    distance[begins > reach] = np.inf  # the first segment begins at 0 <= reach
    j = int(np.argmin(distance))
    onto = [] if t[j] >= 1.0 or distance[j] < 1e-9 else [nearest[j]]  # the segment's end follows anyway
    rest = path[j + 1 :]
    if len(rest) > 1 and np.hypot(*(rest[0] - position)) < 1e-9:  # the robot on that vertex
        rest = rest[1:]
    return np.vstack([position[None], *onto, rest])


@dataclass(frozen=True)
class Situation:
    """What a cycle acts on once the checks passed: the robot's state and the latest scan."""

    state: RobotState
    scan: Scan
    new_plan: NDArray[np.float64] | None
    goal: GoalDecision | None


class Navigator:
    """The navigation loop (see the module docstring)."""

    def __init__(
        self,
        global_planner: GlobalPlanner,
        local_planner: LocalPlanner,
        profile: RobotProfile,
        config: NavigatorConfig | None = None,
        background_replans: bool = False,
    ) -> None:
        self.global_planner = global_planner
        self.background_replans = background_replans
        """Whether a goal's first plan and its re-plans (periodic, after a new map) run in a worker
        thread (module docstring, steps 1 and 4), so that a slow planner never holds up the
        commands, as Nav2's planner server runs beside its controller: on in the ROS node; off in
        the simulator, whose runs must not depend on the host's speed. A query still running there
        for a goal or map since replaced, or by a stall's re-plan, is stopped when the planner is
        `Cancellable` (the neural planner: within tens of ms; A*: within 1024 expansions) and
        else finishes first, its answer dropped, while the cycle says "planning" (a new goal) or
        drives on."""
        self._planner_lock = threading.Lock()
        """Held while the global planner plans (planners reuse their buffers: one query at a time)."""
        self._replanner: ThreadPoolExecutor | None = None
        self._replan: _Replan | None = None
        self.local = local_planner
        self.profile = profile
        self.config = config or NavigatorConfig()
        self.grid: GridMap | None = None
        self.costmap: Costmap | None = None
        self.goal: NDArray[np.float64] | None = None
        self.path: NDArray[np.float64] | None = None
        self.replans = 0
        """Periodic re-plans that gave a new path (the first plan of a goal not counted)."""
        self.plan_seconds: list[float] = []
        """Wall time [s] of every global planner answer taken (a background re-plan dropped
        before it was taken is not counted, nor its fallback)."""
        self.fallback_plans = 0
        """Global plans answered by the global planner's fallback (`PlanResult.fallback`)."""
        self.stalls = 0
        """Stalls detected (`NavigatorConfig.progress_timeout`)."""
        self.backups = 0
        """Backups begun after stalls (`NavigatorConfig.backup_distance`)."""
        self._backup: tuple[NDArray[np.float64], float] | None = None
        """While backing up: where it began [m] and when it gives up [s]."""
        self._layer: ObstacleLayer | None = None
        """The map the re-planner sees: the map, the returns seen, the stall marks (from `set_map` on)."""
        self._progress: tuple[NDArray[np.float64], float] | None = None
        """Where the robot was [m] and when [s] it was last seen to move `progress_radius`."""
        self._pending: NDArray[np.float64] | None = None
        """A goal to plan at the next cycle: it waited for the map or odometry, or a new map came
        while its first plan ran."""
        self._pending_again = False
        """The pending goal's "planning" was told already (a new map came while it was planned)."""
        self._map_fresh = False
        """A new map came while a goal was driven to: its first re-plan there is checked (`_ruled_out`)."""
        self._reached: NDArray[np.float64] | None = None
        """The goal last reached, while no other was given: sent again there, it is "unchanged"."""
        self._news: GoalDecision | None = None
        """A decision on the goal made outside a cycle (a new map ruled it out), for the next cycle's Step."""
        self._odom: tuple[NDArray[np.float64], NDArray[np.float64], float] | None = None
        self._scan: tuple[Scan, float] | None = None
        self._planned_at = 0.0
        self._tracker: LidarTracker | None = None
        self.movers = np.zeros((0, 5))
        """The moving obstacles (M, 5) [x, y, vx, vy, radius] (m, m/s) followed now (`config.movers`)."""

    def prepare_map(self, grid: GridMap) -> PreparedMap:
        """`grid` with its costmaps built for `set_map`, the navigator's state untouched (the ROS
        node builds them outside its lock: on a 1600 x 1200 map ~0.2 s its tick would wait)."""
        if not isinstance(grid, GridMap):
            raise InputError(f"set_map needs a GridMap, got {type(grid).__name__}")
        made_for = self._made_for()
        if self.config.clear_scans:  # cells may be unmarked: the re-planner's costmap is built anew each time
            return PreparedMap(grid, self._costmap(grid), None, made_for)
        growing = GrowingCostmap(grid, *made_for[:3])
        return PreparedMap(grid, growing.costmap(grid.name), growing, made_for)  # exactly `_costmap(grid)`

    def _made_for(self) -> tuple[float, float, float, bool]:
        """`PreparedMap.made_for` of this navigator's maps."""
        cfg = self.config.costmap
        return (self.profile.radius, cfg.inflation_radius, cfg.cost_scaling, self.config.clear_scans)

    def set_map(self, grid: GridMap | PreparedMap) -> None:
        """A new map (or one `prepare_map` made ready): its costmap for goal checks and planning;
        forgets the returns seen (the active goal, if any, is checked on it and re-planned next
        cycle, or rejected then). The re-planner's costmap grows from it as returns are marked,
        so no re-plan builds it whole in the cycle."""
        prepared = grid if isinstance(grid, PreparedMap) else self.prepare_map(grid)
        if (made_for := self._made_for()) != prepared.made_for:  # another navigator's: other costmaps
            raise InputError(f"set_map: the map was prepared for {prepared.made_for}, this navigator has {made_for}")
        grid = prepared.grid
        self.grid = grid
        if self._replan is not None and self._replan.first:  # checked and planned again on the new map
            self._pending, self._pending_again = self._replan.goal, True
        self._drop_replan()  # planned on the old map
        self.costmap = prepared.costmap
        growing = None if prepared.growing is None else prepared.growing.copy()
        self._layer = ObstacleLayer(grid, prepared.costmap, growing, self._costmap, self.config.clear_scans)
        self._planned_at = -np.inf
        if self.config.movers == "lidar":
            self._tracker = LidarTracker(grid, self.config.tracker)
            self.movers = np.zeros((0, 5))
        if self.goal is not None and (problem := self.goal_problem(self.goal)):
            self.drop_goal()
            self._news = GoalDecision("rejected", f"on the new map, {problem}")
        self._map_fresh = self.goal is not None  # its re-plan is checked (`_ruled_out`)

    def __getstate__(self) -> dict[str, object]:
        """A copy (`copy.deepcopy`, pickle) of a navigator with no plan in its worker thread: the
        thread and its lock are not copied (the copy starts its own); a dropped query still
        running there is waited for. A shallow `copy.copy` shares the planners: drive one of the
        two only."""
        if self._replan is not None:
            raise InputError("a navigator cannot be copied while its worker thread plans; copy it between plans")
        if self._replanner is not None:  # one FIFO worker: this no-op runs once any dropped query is done
            self._replanner.submit(lambda: None).result()
        state = dict(self.__dict__)
        del state["_planner_lock"], state["_replanner"]
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._planner_lock, self._replanner = threading.Lock(), None

    def _costmap(self, grid: GridMap) -> Costmap:
        cfg = self.config.costmap
        return Costmap.from_grid(grid, self.profile.radius, cfg.inflation_radius, cfg.cost_scaling)

    def update_odometry(self, pose: ArrayLike, velocity: ArrayLike, now: float) -> str:
        """The robot's pose (x [m], y [m], theta [rad]) and velocity (v [m/s], w [rad/s]) at `now`
        [s]. Odometry that is not finite is ignored (the last good one goes stale and the robot
        stops); returns why, or "" when it was taken."""
        p, v = _numbers(pose), _numbers(velocity)
        if p is None or v is None or p.shape != (3,) or v.shape != (2,):
            return f"odometry ignored: pose {pose!r:.60} and velocity {velocity!r:.60} must be 3 and 2 finite numbers"
        if not finite_number(now):
            return f"odometry ignored: its time must be a finite number [s], got {now!r:.30}"
        self._odom = (p, v, float(now))
        return ""

    def update_scan(self, scan: Scan, now: float) -> str:
        """The latest lidar scan, received at `now` [s]. Non-finite ranges are "no return"; a scan
        with no beams, with ranges and angles of different lengths, with non-finite angles or
        range_max, or with every range NaN (REP 117's invalid reading: a blinded or failing lidar
        sees nothing, which is not a clear view) is ignored (the last good one goes stale and the
        robot stops); returns why, or "" when it was taken."""
        if not isinstance(scan, Scan):
            return f"scan ignored: expected a Scan, got {type(scan).__name__}"
        try:
            ranges, _ = scan.arrays()
        except InputError as exc:
            return f"scan ignored: {exc}"
        if np.isnan(ranges).all():
            return "scan ignored: every range is NaN (invalid readings: a blinded or failing lidar)"
        if not (fits(float, scan.range_max) and np.isfinite(scan.range_max) and scan.range_max > 0):
            return f"scan ignored: its range_max must be a finite number > 0, got {scan.range_max!r:.30}"
        if not finite_number(now):
            return f"scan ignored: its time must be a finite number [s], got {now!r:.30}"
        self._scan = (scan, float(now))
        if self._tracker is not None and self._odom is not None:
            self.movers = track_rows(self._tracker.update(self._odom[0], scan, now))
        return ""

    def update_movers(self, movers: ArrayLike) -> str:
        """The moving obstacles (M, 5) [x, y, vx, vy, radius] (m, m/s) now, from the driver (movers
        "oracle"); rows that are not finite are ignored; returns why, or "" when they were taken."""
        rows = _numbers(movers)
        if rows is None or rows.size % 5:
            return f"movers ignored: need rows of 5 finite numbers [x, y, vx, vy, radius], got {movers!r:.60}"
        rows = rows.reshape(-1, 5)
        if (rows[:, 4] < 0).any():
            return "movers ignored: a radius must be >= 0"
        self.movers = rows
        return ""

    def drop_goal(self) -> None:
        """Forget the goal (the robot stops at the next cycle) and the stall marks made for it."""
        self.goal, self.path, self._pending, self._pending_again, self._news = None, None, None, False, None
        self._progress, self._backup, self._map_fresh, self._reached = None, None, False, None
        self._drop_replan()
        if self._layer is not None:
            self._layer.drop_keepout()

    def set_goal(self, goal_xy: ArrayLike, now: float) -> GoalDecision:
        """A new goal (x [m], y [m]) in the map frame: plan to it (with `background_replans`, in
        the worker thread: "planning"), or say why not. The previous goal is dropped either way,
        unless this is the same goal (within SAME_GOAL_M of the goal driven to, planned, waited
        for, or reached with the robot still there): then nothing changes ("unchanged")."""
        goal = _numbers(goal_xy)
        current = self._replan.goal if self._replan is not None and self._replan.first else self.goal
        if current is None and self._reached is not None and self._odom is not None:  # and the robot still there
            current = self._reached if goal_reached(self.local, RobotState(*self._odom[:2])) else None
        current = self._pending if current is None else current
        if (
            goal is not None
            and goal.shape == (2,)
            and current is not None
            and np.hypot(*(goal - current)) <= SAME_GOAL_M
        ):
            return GoalDecision("unchanged", f"goal ({goal[0]:.2f}, {goal[1]:.2f}) unchanged")
        return self._new_goal(goal_xy, now)

    def _new_goal(self, goal_xy: ArrayLike, now: float) -> GoalDecision:
        """`set_goal` of a goal that is not the current one (also a goal that waited, once the
        map and the odometry are there)."""
        self.drop_goal()
        goal = _numbers(goal_xy)
        if goal is None or goal.shape != (2,):
            return GoalDecision("rejected", f"goal must be two finite numbers, got {goal_xy!r:.60}")
        if self.costmap is None or self._odom is None:
            self._pending = goal
            missing = "map" if self.costmap is None else "odometry"
            return GoalDecision("waiting", f"goal ({goal[0]:.2f}, {goal[1]:.2f}) waits for the {missing}")
        reason = self.goal_problem(goal)
        if reason:
            return GoalDecision("rejected", reason)
        if self.background_replans:
            self._plan_in_background(goal, now, first=True)
            return GoalDecision("planning", f"goal ({goal[0]:.2f}, {goal[1]:.2f}) planning")
        return self._accepted(goal, self._plan(goal), now)

    def _accepted(self, goal: NDArray[np.float64], path: NDArray[np.float64] | str, now: float) -> GoalDecision:
        """The decision on a goal whose first plan gave `path` (or why there is none) at `now` [s]."""
        if isinstance(path, str):
            return GoalDecision("rejected", path)
        self.goal, self.path, self._planned_at = goal, path, now
        length = polyline_length(path)
        return GoalDecision("accepted", f"goal ({goal[0]:.2f}, {goal[1]:.2f}) accepted: path {length:.2f} m", path)

    def goal_problem(self, goal: NDArray[np.float64]) -> str:
        """Why the costmap rules out a goal ("" if it does not)."""
        assert self.costmap is not None
        cells, inside = self.costmap.world_to_cell(goal)
        where = f"goal ({goal[0]:.2f}, {goal[1]:.2f})"
        if not inside[0]:
            (x0, y0), (w, h) = self.costmap.origin[:2], self.costmap.spec.size_m
            return f"{where} lies off the map (x {x0:.2f}..{x0 + w:.2f}, y {y0:.2f}..{y0 + h:.2f} m)"
        cost = int(self.costmap.data[cells[0, 0], cells[0, 1]])
        if cost == NO_INFORMATION:
            return f"{where} lies in unknown space"
        if cost >= INSCRIBED:
            return f"{where} lies in a wall or within the robot's radius of one (cost {cost})"
        return ""

    def seen_costmap(self) -> Costmap:
        """The costmap the re-planner plans on: the map plus the returns seen plus the stall
        marks (`ObstacleLayer.costmap`)."""
        assert self._layer is not None
        return self._layer.costmap()

    def _stalled(self, position: NDArray[np.float64], now: float) -> bool:
        """Whether the robot has stayed within `progress_radius` of one spot for
        `progress_timeout` [s] (then the check starts again from here)."""
        cfg = self.config
        if cfg.progress_timeout <= 0:
            return False
        last = self._progress  # restarted when the robot moved, or when time went back
        if last is None or np.hypot(*(position - last[0])) >= cfg.progress_radius or now < last[1]:
            self._progress = (position.copy(), now)
            return False
        if now - last[1] < cfg.progress_timeout - TIME_EPS:
            return False
        self._progress = (position.copy(), now)
        return True

    def _keep_out_ahead(self, position: NDArray[np.float64]) -> None:
        """Mark the cells within the robot's radius of the current path's stretch `STALL_KEEPOUT`
        beyond twice its radius ahead of the path's point nearest `position`, stopping short of
        the goal by the same margin."""
        assert self.grid is not None and self._layer is not None and self.path is not None
        path = self.path
        along = arc_lengths(path)
        here = along[int(np.argmin(np.hypot(*(path - position).T)))]
        radius, res = self.profile.radius, self.grid.resolution
        near, far = (2 * radius + d for d in STALL_KEEPOUT)
        s = np.arange(here + near, min(here + far, along[-1] - near), res / 2)
        if not len(s):
            return
        xy = np.stack([np.interp(s, along, path[:, 0]), np.interp(s, along, path[:, 1])], axis=1)
        reach = np.arange(-radius, radius + res / 2, res / 2)
        disc = np.stack(np.meshgrid(reach, reach), axis=-1).reshape(-1, 2)
        disc = disc[np.hypot(*disc.T) <= radius]
        cells, inside = self.grid.world_to_cell((xy[:, None] + disc[None]).reshape(-1, 2))
        self._layer.keep_out(cells[inside, 0], cells[inside, 1])

    def _recover_from_stall(self, position: NDArray[np.float64], now: float) -> NDArray[np.float64] | str:
        """Keep the re-planner off the path just ahead and plan again at `now` [s], from the
        nearest traversable cell (a stalled robot is often brushing an obstacle); without the
        marks when no path avoids them. With `background_replans` the worker thread plans
        (`_finished_plan` takes its path), and the path is kept meanwhile."""
        assert self.goal is not None and self._layer is not None
        self.stalls += 1
        self._keep_out_ahead(position)
        if self.background_replans:
            self._plan_in_background(self.goal, now, stall=True)
            return "planning in the worker thread"
        path = self._plan(self.goal, snap=True)
        if isinstance(path, str):
            self._layer.drop_keepout()
            path = self._plan(self.goal, snap=True)
        return path

    def _backup_speed(self) -> float:
        """The backup's reverse speed [m/s]; 0 when backups are off or the robot may not reverse."""
        if self.config.backup_distance <= 0:
            return 0.0
        return min(self.config.backup_speed, self.profile.v_reverse)

    def _clear_behind(self, pose: NDArray[np.float64]) -> bool:
        """Whether the robot's centre may move `backup_distance` straight back from `pose` [x, y,
        heading] with every cell it crosses (beyond the first) outside the seen costmap's inscribed
        band, i.e. without its footprint touching a known obstacle."""
        costmap = self.seen_costmap()
        res = costmap.resolution
        d = np.arange(res, self.config.backup_distance + res / 2, res / 2)
        xy = pose[:2] - d[:, None] * np.array([np.cos(pose[2]), np.sin(pose[2])])
        cells, inside = costmap.world_to_cell(xy)
        return bool(inside.all() and (costmap.data[cells[:, 0], cells[:, 1]] < INSCRIBED).all())

    def _backing_up(self, pose: NDArray[np.float64], now: float, decision: GoalDecision | None) -> Step | None:
        """The backup's command while it lasts: until the robot is `backup_distance` from where
        it began, its time is up (twice the distance at the speed), or the way behind closes."""
        assert self._backup is not None
        start, until = self._backup
        done = np.hypot(*(pose[:2] - start)) >= self.config.backup_distance - 1e-3
        if done or now >= until - TIME_EPS or not self._clear_behind(pose):
            self._backup = None
            return None
        return Step(np.array([-self._backup_speed(), 0.0]), "backup", goal=decision, mode="backup")

    def _plan_start(self, costmap: Costmap, position: NDArray[np.float64]) -> NDArray[np.float64]:
        """Where to plan from [m]: the robot's position, or, when its cell is not traversable
        (the robot brushing an obstacle, a mark's rounding to cells), the centre of the nearest
        traversable cell within the robot's radius (Nav2's NavFn likewise clears the robot's own
        cell before planning); the position itself when there is none."""
        cells, inside = costmap.world_to_cell(position)
        r, c = (int(v) for v in cells[0])
        if not inside[0] or costmap.data[r, c] < INSCRIBED:
            return position
        n = int(np.ceil(self.profile.radius / costmap.resolution))
        r0, c0 = max(r - n, 0), max(c - n, 0)
        free = np.argwhere(costmap.data[r0 : r + n + 1, c0 : c + n + 1] < INSCRIBED) + (r0, c0)
        if not len(free):
            return position
        centres = costmap.cell_to_world(free)
        distance = np.hypot(*(centres - position).T)
        best = int(np.argmin(distance))
        return centres[best] if distance[best] <= self.profile.radius else position

    def _plan(self, goal: NDArray[np.float64], snap: bool = False) -> NDArray[np.float64] | str:
        """A path (N, 2) from the current position to `goal` on the map plus the returns seen
        (with `snap`, planned from `_plan_start`), handed to the local planner; or why there is
        none (a re-plan from a cell that is not traversable fails, and the path is kept)."""
        assert self._odom is not None
        costmap = self.seen_costmap()
        start = self._odom[0][:2]
        origin = self._plan_start(costmap, start) if snap else start
        result, seconds = self._query(costmap, origin, goal)
        return self._take(result, seconds, start, origin, goal)

    def _query(
        self,
        costmap: Costmap,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        token: CancelToken | None = None,
    ) -> tuple[PlanResult, float]:
        """The global planner's answer from `start` to `goal` [m] and its wall time [s] (a
        `Cancellable` planner's stopped by `token`); waits for a query running in the worker thread."""
        with self._planner_lock:
            t0 = time.perf_counter()
            planner = self.global_planner
            if token is not None and takes_token(planner):
                result = planner.plan(costmap, start, goal, token)  # type: ignore[call-arg]
            else:
                result = planner.plan(costmap, start, goal)
            return checked_plan(planner, result), time.perf_counter() - t0

    def _take(
        self,
        result: PlanResult,
        seconds: float,
        start: NDArray[np.float64],
        origin: NDArray[np.float64],
        goal: NDArray[np.float64],
        here: tuple[NDArray[np.float64], float] | None = None,
    ) -> NDArray[np.float64] | str:
        """A planner's answer (`_query`, asked from `origin`) handed to the local planner: its path
        spliced to run from `start` to the exact `goal` [m] (with `here`, (position [m], reach
        [m]): then `rejoined` there), or why there is none."""
        self.plan_seconds.append(seconds)
        self.fallback_plans += result.fallback and result.ok  # answered by the fallback (A* failing too: no answer)
        if not result.ok:
            return f"no path to goal ({goal[0]:.2f}, {goal[1]:.2f}): {result.status.name}: {result.message}"
        assert self.grid is not None
        if problem := path_problem(result.path, origin, goal, self.grid.spec):
            return f"no usable path to goal ({goal[0]:.2f}, {goal[1]:.2f}): the global planner's path {problem}"
        path = np.vstack([start[None], result.path[1:-1], goal[None]])
        if here is not None:
            path = rejoined(path, *here)
        self.local.set_plan(path, goal)
        return path

    def _plan_in_background(
        self, goal: NDArray[np.float64], now: float, first: bool = False, stall: bool = False
    ) -> None:
        """Start a plan to `goal` [m] in the worker thread from the current pose at `now` [s] (a
        new goal's `first` plan, a `stall`'s re-plan from `_plan_start`, else a re-plan), unless a
        re-plan runs; a query still running there for a goal since dropped (stopped by
        `_drop_replan` where it can be) ends first."""
        if self._replan is not None:
            return
        assert self._odom is not None
        if self._replanner is None:
            self._replanner = ThreadPoolExecutor(1, thread_name_prefix="navlearn-replan")
        costmap, start, goal = self.seen_costmap(), self._odom[0][:2].copy(), goal.copy()
        origin = self._plan_start(costmap, start) if stall else start
        token = CancelToken()
        answer = self._replanner.submit(self._query, costmap, origin, goal, token)
        after_map = self._map_fresh and not (first or stall)
        self._map_fresh &= not after_map
        self._replan = _Replan(answer, token, start, origin, goal, now, first, stall, after_map)

    def _drop_replan(self) -> None:
        """Forget the worker thread's plan: one not yet started never runs, a running one of a
        `Cancellable` planner is stopped (its answer is dropped either way)."""
        if self._replan is not None:
            if not self._replan.answer.cancel():
                self._replan.token.cancel()  # its query only, even one the worker took but has not begun
                planner = self.global_planner
                if isinstance(planner, Cancellable) and not takes_token(planner):
                    planner.cancel()  # a planner without tokens: its running query, if any
            self._replan = None

    def _finished_plan(self, now: float) -> NDArray[np.float64] | str | None:
        """The path of the worker thread's plan once it has finished, `rejoined` at the robot's
        position at `now` [s] and handed to the local planner, or why there is none; None while
        it runs or when there is none. One for a goal or map since replaced, or superseded by a
        stall's re-plan, was dropped then. A stall's re-plan that found no path avoiding the stall
        marks drops them and starts again."""
        job = self._replan
        if job is None or not job.answer.done():
            return None
        assert self._odom is not None and self._layer is not None
        self._replan = None
        reach = self.profile.v_max * max(now - job.asked_at, 0.0) + self.profile.radius
        path = self._take(*job.answer.result(), job.start, job.origin, job.goal, (self._odom[0][:2], reach))
        if isinstance(path, str) and job.stall and self._layer.keepout.any():
            self._layer.drop_keepout()
            self._plan_in_background(job.goal, now, stall=True)
        elif isinstance(path, str) and job.after_map:
            self._ruled_out(path, job.start, job.goal)
        return path

    def _ruled_out(self, why: str, start: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
        """After the first re-plan on a new map found no path (`why`): the goal is dropped and
        rejected (in the next cycle's decision) if the map itself, without the returns seen,
        joins `start` and `goal` [m] through no cells the robot fits in, nor unknown ones (a wall or
        keep-out zone drawn across the way: the old path would lead through it); kept if only the
        returns seen close the way (a person in a door)."""
        assert self.costmap is not None
        cells, inside = self.costmap.world_to_cell(np.vstack([start, goal]))
        if not inside.all():
            return
        data = self.costmap.data  # unknown cells count as open: a planner may be let through them
        free = (data < INSCRIBED) | (data == NO_INFORMATION)
        (r0, c0), (r1, c1) = cells.tolist()
        n = int(np.ceil(self.profile.radius / self.costmap.resolution)) + 1  # the robot's own cells and
        free[max(r0 - n, 0) : r0 + n + 1, max(c0 - n, 0) : c0 + n + 1] = True  # a ring: it may stand by a wall
        free[r1, c1] = True
        labels, _ = ndimage.label(free, np.ones((3, 3), bool))  # A*'s 8 moves
        if labels[r0, c0] != labels[r1, c1]:
            self.drop_goal()
            self._news = GoalDecision("rejected", f"on the new map, {why}")

    def _ruled_out_step(self) -> Step:
        """The cycle's Step once `_ruled_out` dropped the goal: idle, with its rejection."""
        decision, self._news = self._news, None
        return Step(np.zeros(2), "idle", goal=decision)

    def begin(self, now: float) -> Situation | Step:
        """Steps 1-4 of a cycle at `now` [s]: a `Step` when the cycle ends early, else the
        `Situation` to choose a command in."""
        if not finite_number(now):
            raise InputError(f"a cycle's time must be a finite number [s], got {now!r:.30}")
        decision, self._news = self._news, None
        if self._pending is not None and self.costmap is not None and self._odom is not None:
            again = self._pending_again
            decision = self._new_goal(self._pending, now)
            if again and decision.status == "planning":  # its first "planning" was the old map's
                decision = GoalDecision("planning", f"{decision.reason} again on the new map")
        if (job := self._replan) is not None and job.first:
            try:
                path = self._finished_plan(now)
            except Exception as exc:  # the worker's: the goal is not lost without a word
                path = f"the global planner failed: {type(exc).__name__}: {exc}"
            if path is None:
                return Step(np.zeros(2), "planning", goal=decision)
            decision = self._accepted(job.goal, path, now)
        if self.goal is None:
            return Step(np.zeros(2), "idle", goal=decision)
        cfg = self.config
        if self._odom is None or not 0.0 <= now - self._odom[2] <= cfg.odom_timeout:  # or time went back
            return Step(np.zeros(2), "stale_odom", goal=decision)
        if self._scan is None or not 0.0 <= now - self._scan[1] <= cfg.scan_timeout:
            return Step(np.zeros(2), "stale_scan", goal=decision)
        state = RobotState(self._odom[0], self._odom[1])
        if goal_reached(self.local, state):
            self._reached, self.goal, self.path = self.goal, None, None
            self._drop_replan()
            return Step(np.zeros(2), "goal_reached", goal=decision)
        new_plan = decision.path if decision is not None else None
        if self._backup is not None and (step := self._backing_up(state.pose, now, decision)) is not None:
            return step
        stalled = self.path is not None and self._stalled(state.pose[:2], now)
        # a stall plans anew below
        if not stalled and isinstance(fresh := self._finished_plan(now), np.ndarray):  # else none, or none found
            self.path = new_plan = fresh
            self.replans += 1
        if self.goal is None:
            return self._ruled_out_step()
        since = now - self._planned_at  # < 0: time went back
        due = cfg.replan_period > 0 and not 0 <= since < cfg.replan_period - TIME_EPS
        if due or stalled or self._planned_at == -np.inf:
            if cfg.mark_scans:
                assert self._layer is not None  # a goal is driven to on a map only
                self._layer.mark(self._scan[0], state.pose)
            self._planned_at = now
            if self.background_replans and not stalled:
                self._plan_in_background(self.goal, now)
            else:
                self._drop_replan()  # this plan supersedes one still running
                after_map, self._map_fresh = self._map_fresh and not stalled, self._map_fresh and stalled
                path = self._recover_from_stall(state.pose[:2], now) if stalled else self._plan(self.goal)
                if not isinstance(path, str):
                    self.path = new_plan = path
                    self.replans += decision is None
                elif after_map:
                    self._ruled_out(path, state.pose[:2], self.goal)
                    if self.goal is None:
                        return self._ruled_out_step()
            speed = self._backup_speed() if stalled else 0.0
            if speed > 0 and self._clear_behind(state.pose):
                self._backup = (state.pose[:2].copy(), now + 2 * cfg.backup_distance / speed)
                self.backups += 1
                return Step(np.array([-speed, 0.0]), "backup", new_plan=new_plan, goal=decision, mode="backup")
        if cfg.movers != "off" and isinstance(self.local, MoverAware):
            self.local.set_movers(self.movers)
        return Situation(state, self._scan[0], new_plan, decision)

    def finish(self, situation: Situation, command: Command) -> Step:
        """Steps 5-6: the safe command of a cycle from the local planner's (or an agent's) choice
        (`checked_command`)."""
        cycle = checked_command(self.local, command).cycle
        if cycle is not None and not cycle.valid.any() and self.config.on_no_valid == "stop":
            return Step(np.zeros(2), "no_valid_candidate", cycle, situation.new_plan, situation.goal, command.mode)
        safe = self.profile.clip_command([command.v, command.w])
        return Step(safe, "drive", cycle, situation.new_plan, situation.goal, command.mode)

    def step(self, now: float) -> Step:
        """One control cycle at `now` [s] (module docstring)."""
        situation = self.begin(now)
        if isinstance(situation, Step):
            return situation
        return self.finish(situation, self.local.compute(situation.state, situation.scan))


def path_problem(path: object, start: NDArray[np.float64], goal: NDArray[np.float64], spec: GridSpec) -> str:
    """What rules out a global planner's path from `start` to `goal` [m] on a map of `spec` ("" if
    nothing): not a finite (N, 2) array (N = 1: start and goal in one cell), an end more than
    `PATH_END_SLACK` cells from its query's, or a point off the map."""
    try:
        arr = np.asarray(path, dtype=np.float64) if isinstance(path, np.ndarray) else None
    except (TypeError, ValueError):  # an array of text
        arr = None
    if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 1 or not np.isfinite(arr).all():
        shape = getattr(path, "shape", None)
        return f"is not a finite (N, 2) array of points [m] (got {type(path).__name__} of shape {shape})"
    slack = PATH_END_SLACK * spec.resolution
    for end, point, name in ((arr[0], start, "start"), (arr[-1], goal, "goal")):
        if (off := float(np.hypot(*(end - point)))) > slack:
            return f"ends {off:.2f} m from the {name} (at most {slack:.2f} m)"
    if not spec.world_to_cell(arr)[1].all():
        return "leaves the map"
    return ""


def checked_plan(planner: GlobalPlanner, result: object) -> PlanResult:
    """What `planner.plan` returned, which must be a PlanResult: PluginError naming it otherwise."""
    if not isinstance(result, PlanResult):
        raise PluginError(f"{type(planner).__name__}.plan returned {type(result).__name__}, not a PlanResult")
    return result


def checked_command(local: LocalPlanner, command: object) -> Command:
    """What `local.compute` returned, which must be a `Command` of finite v [m/s] and w [rad/s]:
    PluginError naming the planner otherwise (a NaN command would be a silent stop)."""
    if not (isinstance(command, Command) and finite_number(command.v) and finite_number(command.w)):
        got = f"Command(v={command.v!r}, w={command.w!r})" if isinstance(command, Command) else repr(command)
        raise PluginError(
            f"{type(local).__name__}.compute returned {got:.80}, not a Command of finite numbers v [m/s] and w "
            "[rad/s] (floats)"
        )
    return command


def goal_reached(local: LocalPlanner, state: RobotState) -> bool:
    """The local planner's own goal check (its tolerance is the goal's), which must say True or
    False: PluginError naming the planner otherwise (a string "no" would read as arrived)."""
    reached = local.goal_reached(state)
    if not isinstance(reached, bool | np.bool_):
        raise PluginError(f"{type(local).__name__}.goal_reached returned {reached!r:.40}, not True or False")
    return bool(reached)


def _numbers(value: ArrayLike) -> NDArray[np.float64] | None:
    """`value` as a flat float64 array of finite numbers, or None if it is not one."""
    try:
        array = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        return None
    return array if np.isfinite(array).all() else None
