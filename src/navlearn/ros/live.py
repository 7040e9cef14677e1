"""The live view: a Foxglove WebSocket server on localhost that streams a navigation run while it
runs (`--live` of `navlearn simulate`, `navlearn evaluate local` and `navlearn ros sim`), with the
`foxglove-sdk` package (the `live` extra), imported only here.

Topics: where the episode bags have a topic (`navlearn.ros.ros2`), its name and ROS 2 type (CDR),
so the layout shipped in the package (`LAYOUT`) opens a bag of `--bag` as well; stamps are
wall-clock time:
- /map nav_msgs/msg/OccupancyGrid; /global_costmap/costmap the navigator's costmap as Nav2 publishes
  it (nav_msgs/msg/OccupancyGrid: costs 1..252 -> 1..98, 253 inscribed -> 99, 254 lethal -> 100,
  255 unknown -> -1)
- /goal_pose, /plan (every new plan), /odom, /tf (map -> base_link), /scan, /cmd_vel and
  /navlearn/episode (JSON, its outcome once known) as in the bag
- /navlearn/footprint foxglove.SceneUpdate: the robot's disc, in base_link
- /navlearn/candidates foxglove.SceneUpdate: the DWA's rollouts each cycle, valid ones from green
  (cheapest) to red (costliest) by total cost, invalid ones grey, the chosen one thick and blue.
Moving obstacles, once the simulator has them, go out as discs like the footprint (`disc_entity`).
Foxglove's WebSocket protocol keeps no latched messages, so the map, costmap, goal, plan, footprint
and episode are sent again on the cycle after a client subscribes.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Sequence
from importlib.resources import files
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from navlearn.config import check_range
from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWACycle
from navlearn.control.kinematics import robot_profile
from navlearn.errors import ConfigError, InputError
from navlearn.maps import Costmap, GridMap
from navlearn.navigation import Step
from navlearn.ros import ros2
from navlearn.sim.episode import EpisodeRecord, Simulation
from navlearn.sim.lidar import LidarConfig
from navlearn.sim.scenarios import Scenario

DEFAULT_PORT = 8765
"""Foxglove's default WebSocket port."""
COSTMAP = "/global_costmap/costmap"
FOOTPRINT = "/navlearn/footprint"
CANDIDATES = "/navlearn/candidates"
ROS_TOPICS = {**ros2.MSGTYPES, COSTMAP: ros2.MSGTYPES[ros2.MAP]}
"""Topic -> ROS 2 type of the CDR channels."""
SCENE_TOPICS = (FOOTPRINT, CANDIDATES)
"""The foxglove.SceneUpdate (protobuf) channels."""
LAYOUT = files("navlearn") / "data" / "foxglove" / "navlearn_layout.json"
"""The Foxglove layout of these topics (and of the bags), shipped in the package."""
BACKLOG = 4096
"""Messages the server queues per client that falls behind before it drops the oldest (foxglove's
default 1024 is less than one static-scenario episode run at full speed, ~1350 messages; most
are a few kB, the candidates' scene some tens of kB, so tens of MB at most per stalled client)."""
GRACE_S = 0.5
"""After the first subscription, how long [s] to wait for a client's other subscriptions."""
LINGER_S = 0.5
"""How long [s] `close` lets the server send what it queued before it stops (it sends asynchronously
and drops what is left at stop)."""

_NAV2_TO_OCCUPANCY = np.concatenate([[0], 1 + (97 * np.arange(252)) // 251, [99, 100, -1]]).astype(np.int8)
"""Nav2 cost (0..255) -> OccupancyGrid value, as Nav2's costmap publisher translates."""


def costmap_grid(costmap: Costmap) -> GridMap:
    """A costmap as the OccupancyGrid values Nav2 publishes (see the module docstring)."""
    return GridMap(_NAV2_TO_OCCUPANCY[costmap.data], costmap.resolution, costmap.origin, "costmap")


def _foxglove() -> Any:
    try:
        import foxglove
    except ImportError:
        raise ConfigError("--live needs the foxglove-sdk package: pip install 'navlearn[live]'") from None
    return foxglove


class _Subscriptions:
    """Server listener (the callbacks of `foxglove.ServerListener` that a server without extra
    capabilities makes): notes that a client subscribed, so that the publishing thread resends the
    static topics."""

    def __init__(self) -> None:
        self.any = threading.Event()
        self.new = threading.Event()

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.any.set()
        self.new.set()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        """Nothing to do: the SDK stops sending to that client."""


def _rgba(fg: Any, rgba: ArrayLike) -> Any:
    r, g, b, a = (float(v) for v in np.asarray(rgba, dtype=np.float64))
    return fg.messages.Color(r=r, g=g, b=b, a=a)


def candidate_colours(cycle: DWACycle) -> NDArray[np.float64]:
    """RGBA (K, 4) of a cycle's candidates: valid ones from green (lowest score, the cost the DWA
    minimises) to red (highest), invalid ones translucent grey."""
    colours = np.tile([0.5, 0.5, 0.5, 0.35], (len(cycle.valid), 1))
    total = cycle.score[cycle.valid]
    if total.size:
        span = float(total.max() - total.min())
        c = (total - total.min()) / span if span > 0 else np.zeros_like(total)
        colours[cycle.valid] = np.stack([c, 1.0 - c, np.full_like(c, 0.2), np.full_like(c, 0.8)], axis=1)
    return colours


Line = tuple[ArrayLike, ArrayLike, float]
"""A line of `LiveView.show_lines`: points (P, 2) [m], RGBA (4,) or (P, 4), width [m]."""
CHOSEN_RGBA = (0.1, 0.3, 1.0, 1.0)


def candidate_lines(cycle: DWACycle) -> list[Line]:
    """A cycle's rollouts as lines: coloured by cost (`candidate_colours`), the chosen one last
    (drawn on top), blue and thicker."""
    colours = candidate_colours(cycle)
    order = [k for k in range(len(cycle.valid)) if k != cycle.index] + ([cycle.index] if cycle.index >= 0 else [])
    return [
        (
            cycle.trajectories[k, :, :2],
            CHOSEN_RGBA if k == cycle.index else colours[k],
            0.03 if k == cycle.index else 0.01,
        )
        for k in order
    ]


def _stamp(fg: Any, ns: int) -> Any:
    return fg.messages.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def disc_entity(
    fg: Any, entity_id: str, frame_id: str, centres: ArrayLike, radii: ArrayLike, rgba: ArrayLike, ns: int
) -> Any:
    """A SceneEntity of flat discs (centres (K, 2) [m], radii (K,) [m]) in `frame_id`: the robot's
    footprint now, moving obstacles later."""
    m = fg.messages
    xy = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    r = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(xy),))
    cylinders = [
        m.CylinderPrimitive(
            pose=m.Pose(position=m.Vector3(x=float(x), y=float(y), z=0.02), orientation=m.Quaternion(w=1.0)),
            size=m.Vector3(x=2 * float(ri), y=2 * float(ri), z=0.04),
            bottom_scale=1.0,
            top_scale=1.0,
            color=_rgba(fg, rgba),
        )
        for (x, y), ri in zip(xy, r, strict=True)
    ]
    return m.SceneEntity(
        timestamp=_stamp(fg, ns), frame_id=frame_id, id=entity_id, frame_locked=True, cylinders=cylinders
    )


class LiveView:
    """A Foxglove WebSocket server on `host`:`port` (0: any free port) streaming one run at a time
    (module docstring). With `speed`, each cycle waits until `speed` simulated seconds per
    wall-clock second have passed since the episode began; without, it runs as fast as the
    simulation does."""

    def __init__(
        self,
        port: int = DEFAULT_PORT,
        speed: float | None = None,
        host: str = "127.0.0.1",
        frame_id: str = "map",
        base_frame: str = "base_link",
    ) -> None:
        check_range("LiveView", "port", port, 0, 65535)
        if speed is not None:
            check_range("LiveView", "speed", speed, 0.0, low_open=True)
        fg = self._fg = _foxglove()
        self.speed, self.frame_id, self.base_frame = speed, frame_id, base_frame
        self._typestore = ros2.typestore()
        self._msgs = ros2.Messages(self._typestore, frame_id, base_frame)
        self._context = fg.Context()
        self._channels: dict[str, Any] = {
            topic: fg.Channel(topic, schema=self._schema(msgtype), message_encoding="cdr", context=self._context)
            for topic, msgtype in ROS_TOPICS.items()
        }
        self._channels.update({t: fg.channels.SceneUpdateChannel(t, context=self._context) for t in SCENE_TOPICS})
        self._subscriptions = _Subscriptions()
        try:
            self._server = fg.start_server(
                name="navlearn",
                host=host,
                port=port,
                context=self._context,
                server_listener=self._subscriptions,
                message_backlog_size=BACKLOG,
            )
        except RuntimeError as exc:
            raise InputError(
                f"live view: cannot serve on {host}:{port} ({exc}); is the port in use? try --live-port"
            ) from None
        self.port: int = self._server.port
        self._static: dict[str, tuple[Any, int]] = {}
        self._lock = threading.Lock()
        self._lidar: LidarConfig | None = None
        self._dt = 0.1
        self._wall0 = time.monotonic()
        self._meta: dict[str, Any] = {}

    def _schema(self, msgtype: str) -> Any:
        """The ros2msg schema of a ROS 2 type (its definition with those of the types it uses)."""
        text = self._typestore.generate_msgdef(msgtype, ros_version=2)[0]
        return self._fg.Schema(name=msgtype, encoding="ros2msg", data=text.encode())

    @property
    def url(self) -> str:
        """Where Foxglove connects: ws://host:port."""
        return f"ws://127.0.0.1:{self.port}"

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the server after `LINGER_S`, if a client subscribed (clients see the connection close)."""
        if self._subscriptions.any.is_set():
            time.sleep(LINGER_S)
        self._server.stop()

    def wait_for_client(self, timeout: float | None = None) -> bool:
        """Block until a client subscribes (then `GRACE_S` more for its other subscriptions);
        False if `timeout` [s] passed first."""
        end = None if timeout is None else time.monotonic() + timeout
        while not self._subscriptions.any.wait(0.2):
            if end is not None and time.monotonic() >= end:
                return False
        time.sleep(GRACE_S)
        return True

    def _log(self, topic: str, msg: Any, ns: int) -> None:
        if topic in ROS_TOPICS:
            self._channels[topic].log(bytes(self._typestore.serialize_cdr(msg, ROS_TOPICS[topic])), log_time=ns)
        else:
            self._channels[topic].log(msg, log_time=ns)

    def _log_static(self, topic: str, msg: Any, ns: int) -> None:
        with self._lock:  # a ROS callback may show a plan while a cycle resends
            self._static[topic] = (msg, ns)
        self._log(topic, msg, ns)

    def _episode(self, ns: int) -> None:
        self._log_static(ros2.EPISODE, self._typestore.types["std_msgs/msg/String"](data=json.dumps(self._meta)), ns)

    def show_world(self, scenario: Scenario, costmap: Costmap | None, lidar: LidarConfig, meta: dict[str, Any]) -> None:
        """A new episode: its map, costmap, goal, the robot's footprint and `meta` (JSON: scenario,
        controller, seed, ...); starts the episode's clock for `speed`."""
        ns, profile = time.time_ns(), robot_profile(scenario.robot)
        self._lidar, self._dt, self._wall0 = lidar, profile.dt, time.monotonic()
        self._meta = {**meta, "scenario": scenario.name, "robot": scenario.robot, "dt": profile.dt}
        self._episode(ns)
        self._log_static(ros2.MAP, self._msgs.grid(scenario.grid, ns), ns)
        if costmap is not None:
            self._log_static(COSTMAP, self._msgs.grid(costmap_grid(costmap), ns), ns)
        self._log_static(ros2.GOAL, self._msgs.pose_stamped(scenario.goal[0], scenario.goal[1], ns), ns)
        entity = disc_entity(self._fg, "robot", self.base_frame, [(0.0, 0.0)], profile.radius, (0.2, 0.4, 1.0, 0.5), ns)
        self._log_static(FOOTPRINT, self._fg.messages.SceneUpdate(entities=[entity]), ns)

    def show_plan(self, path: NDArray[np.float64]) -> None:
        """A new global plan (N, 2) [m]."""
        ns = time.time_ns()
        self._log_static(ros2.PLAN, self._msgs.path(path, ns), ns)

    def show_state(
        self,
        sim_time: float,
        state: RobotState,
        scan: Scan | None = None,
        command: ArrayLike | None = None,
        cycle: DWACycle | None = None,
    ) -> None:
        """One cycle at simulated time `sim_time` [s]: the pose (tf, odometry), the scan, the
        command [v, w] and the candidates, after pacing to `speed` and resending the static topics
        to a new subscriber."""
        if self.speed is not None:
            time.sleep(max(0.0, self._wall0 + sim_time / self.speed - time.monotonic()))
        if self._subscriptions.new.is_set():
            self._subscriptions.new.clear()
            with self._lock:
                static = list(self._static.items())
            for topic, (msg, ns) in static:
                self._log(topic, msg, ns)
        ns = time.time_ns()
        self._log(ros2.TF, self._msgs.tf(state.pose, ns), ns)
        self._log(ros2.ODOM, self._msgs.odometry(state.pose, state.velocity, ns), ns)
        if scan is not None and self._lidar is not None:
            self._log(ros2.SCAN, self._msgs.scan(scan.ranges, scan.angles, self._lidar, self._dt, ns), ns)
        if command is not None:
            v, w = np.asarray(command, dtype=np.float64).reshape(2)
            self._log(ros2.CMD_VEL, self._msgs.twist(v, w), ns)
        if cycle is not None:
            self.show_lines(CANDIDATES, candidate_lines(cycle))

    def show_lines(self, topic: str, lines: Sequence[Line], line_list: bool = False) -> None:
        """Lines in the map frame on a SceneUpdate topic (`SCENE_TOPICS`): each (points (P, 2) [m],
        RGBA (4,) or one per point (P, 4), width [m]); joined point to point, or, with
        `line_list`, as separate segments (points 0-1, 2-3, ...)."""
        m, ns = self._fg.messages, time.time_ns()
        kind = m.LinePrimitiveLineType.LineList if line_list else m.LinePrimitiveLineType.LineStrip
        primitives = []
        for points, rgba, width in lines:
            xy, colours = np.asarray(points, dtype=np.float64), np.asarray(rgba, dtype=np.float64)
            per_point = [_rgba(self._fg, c) for c in colours] if colours.ndim == 2 else None
            primitives.append(
                m.LinePrimitive(
                    type=kind,
                    points=[m.Point3(x=x, y=y, z=0.01) for x, y in xy.tolist()],
                    thickness=float(width),
                    color=_rgba(self._fg, colours if colours.ndim == 1 else colours[0]),
                    colors=per_point,
                )
            )
        entity = m.SceneEntity(timestamp=_stamp(self._fg, ns), frame_id=self.frame_id, id=topic, lines=primitives)
        self._log(topic, m.SceneUpdate(entities=[entity]), ns)

    def show_end(self, record: EpisodeRecord) -> None:
        """An episode's end: the state after its last command, and its outcome in /navlearn/episode."""
        self.show_state(len(record.commands) * record.dt, RobotState(record.final_pose, record.final_velocity))
        self._meta["outcome"] = record.outcome
        self._episode(time.time_ns())

    def episode_hooks(self, meta: dict[str, Any]) -> dict[str, Any]:
        """`run_episode`'s `on_start` and `on_cycle` that stream its episode (`meta`: what
        /navlearn/episode says besides the scenario)."""

        sims: list[Simulation] = []

        def on_start(sim: Simulation) -> None:
            sims.append(sim)
            robot = sim.robot
            self.show_world(robot.scenario, sim.navigator.costmap, robot.world.lidar.config, meta)
            if sim.reference_path is not None:
                self.show_plan(sim.reference_path)

        def on_cycle(state: RobotState, scan: Scan, step: Step) -> None:
            if step.new_plan is not None:
                self.show_plan(step.new_plan)
            self.show_state(sims[-1].robot.time, state, scan, step.command, step.cycle)

        return {"on_start": on_start, "on_cycle": on_cycle}
