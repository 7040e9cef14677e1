"""Names -> parts: the one place that resolves global planners, local planners, DWA critics and
evaluation suites by name, as Gymnasium registers environments and Nav2 loads plugins.

An entry is a factory, given as a callable or lazily as a "module:attr" string that is imported
only when the entry is used, so the classical stack never imports torch. Factories:
- global planner: `factory(model: str | None, fallback: bool) -> GlobalPlanner` (`model` a model
  file, `fallback` an A* fallback for planners that can fail; A* ignores both);
- local planner: `factory(profile: RobotProfile, config: DWAConfig | None, model: str | None)
  -> LocalPlanner`;
- DWA critic: a `navlearn.control.dwa.critics.Critic` (an entry of the critic table; the DWA runs
  those named in `DWAConfig.critics`);
- evaluation suite: a `navlearn.evaluation.suites.Suite` class.

A model file where a planner name is expected (`--controller my_model.pt`, `--global-planner
best.onnx`) means the learned planner of that file. Users add parts with `register(...)` or, from
their own package, with an entry point in the groups `navlearn.global_planners`,
`navlearn.local_planners`, `navlearn.critics` or `navlearn.suites` (value "module:attr"), loaded on first use.
"""

from __future__ import annotations

import importlib
import inspect
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING, Any

from navlearn.errors import ConfigError, InputError, PluginError, require_file

if TYPE_CHECKING:
    from navlearn.control.base import LocalPlanner
    from navlearn.control.dwa import DWAConfig
    from navlearn.control.kinematics import RobotProfile
    from navlearn.planning.base import GlobalPlanner

MODEL_SUFFIXES = (".pt", ".onnx")


@dataclass(frozen=True)
class Entry:
    """A registered part: its factory or object ("module:attr", or the thing itself) and a
    one-line description."""

    name: str
    target: Any
    description: str = ""

    def load(self) -> Any:
        """The factory or object, imported on first use."""
        if not isinstance(self.target, str):
            return self.target
        module, _, attr = self.target.partition(":")
        try:
            return getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            raise ConfigError(f"{self.name!r} points at {self.target!r}, which cannot be loaded: {exc}") from None


class Registry:
    """Named factories of one kind of part."""

    def __init__(self, kind: str, group: str) -> None:
        self.kind = kind
        self.group = group
        """Entry-point group read on first use."""
        self._entries: dict[str, Entry] = {}
        self._plugins_loaded = False

    def register(self, name: str, target: Any, description: str = "", *, replace: bool = False) -> None:
        """Add an entry; an existing name needs `replace=True`."""
        if not name or not name.replace("_", "").replace("-", "").isalnum():
            raise ConfigError(f"a {self.kind} name is letters, digits, '_' and '-', got {name!r}")
        if name in self._entries and not replace:
            raise ConfigError(f"{self.kind} {name!r} is already registered (pass replace=True to replace it)")
        self._entries[name] = Entry(name, target, description)

    def unregister(self, name: str) -> None:
        """Remove an entry (a test's or a user's own)."""
        self._entries.pop(name, None)

    def _load_plugins(self) -> None:
        if self._plugins_loaded:
            return
        self._plugins_loaded = True
        for ep in entry_points(group=self.group):
            if ep.name not in self._entries:
                self._entries[ep.name] = Entry(ep.name, ep.value, f"from {ep.dist.name if ep.dist else 'a plugin'}")

    def names(self) -> list[str]:
        """Registered names, in registration order."""
        self._load_plugins()
        return list(self._entries)

    def entry(self, name: str) -> Entry:
        """The entry of `name`; an unknown name is an error listing what exists."""
        self._load_plugins()
        if name not in self._entries:
            raise ConfigError(f"unknown {self.kind} {name!r}; available: {', '.join(self._entries)}")
        return self._entries[name]


GLOBAL_PLANNERS = Registry("global planner", "navlearn.global_planners")
GLOBAL_PLANNERS.register("astar", "navlearn.planning.astar:astar_planner", "the cost-aware A* expert")
GLOBAL_PLANNERS.register(
    "neural", "navlearn.planning.neural.planner:neural_planner", "the shipped neural planner (or --global-model)"
)
GLOBAL_PLANNERS.register(
    "neural_fallback",
    "navlearn.planning.neural.planner:neural_fallback_planner",
    "the neural planner with A* behind it when its rollout fails (the ROS node's choice)",
)
GLOBAL_PLANNERS.register(
    "neural_paper_rollout",
    "navlearn.planning.neural.planner:neural_paper_rollout_planner",
    "the shipped neural planner with the paper's rollout (one try, no backtracking, no escalation)",
)
GLOBAL_PLANNERS.register(
    "neural_paper",
    "navlearn.planning.neural.planner:neural_paper_planner",
    "the paper's network (PaperNet) of a model file (--global-model, a paper-variant best.pt)",
)

LOCAL_PLANNERS = Registry("local planner", "navlearn.local_planners")
LOCAL_PLANNERS.register("dwa", "navlearn.control.dwa.planner:dwa_planner", "the conventional DWA")
LOCAL_PLANNERS.register(
    "teacher", "navlearn.control.learned.teacher:teacher_planner", "the DWA with the smoothness critic (BC's teacher)"
)
LOCAL_PLANNERS.register("bc", "navlearn.control.learned.selector:bc_planner", "the learned DWA, shipped BC model")
LOCAL_PLANNERS.register("ppo", "navlearn.control.learned.selector:ppo_planner", "the learned DWA, shipped PPO model")
LOCAL_PLANNERS.register(
    "learned", "navlearn.control.learned.selector:learned_planner", "the learned DWA of a model file (--model)"
)
LOCAL_PLANNERS.register(
    "dwa_dynamic",
    "navlearn.control.dwa.planner:dwa_dynamic_planner",
    "the DWA with the dynamic-obstacle critic (with --movers lidar or oracle)",
)
LOCAL_PLANNERS.register(
    "bc_crowd",
    "navlearn.control.learned.selector:crowd_bc_planner",
    "the learned DWA among people: motion observation, shipped crowd BC model (with --movers lidar or oracle)",
)
LOCAL_PLANNERS.register(
    "ppo_crowd",
    "navlearn.control.learned.selector:crowd_ppo_planner",
    "the learned DWA among people: motion observation, shipped crowd PPO model (with --movers lidar or oracle)",
)
LOCAL_PLANNERS.register(
    "bc_fast",
    "navlearn.control.learned.selector:fast_bc_planner",
    "the learned DWA for fast robots: shipped fast BC model (TurtleBot3, Jackal, Jackal at 2 m/s)",
)
LOCAL_PLANNERS.register(
    "ppo_fast",
    "navlearn.control.learned.selector:fast_ppo_planner",
    "the learned DWA for fast robots: shipped fast PPO model (fine-tuned under the realistic profile)",
)

CRITICS = Registry("DWA critic", "navlearn.critics")
for _name, _description in (
    ("obstacle", "1 / (clearance + 0.05) along the rollout"),
    ("goal", "distance and heading error from the rollout's end to the lookahead point"),
    ("speed", "v_max - v"),
    ("path", "distance from the rollout's end to the global path"),
    ("smooth_v", "the teacher's squared linear-velocity change (weight 0 in the DWA)"),
    ("smooth_w", "the teacher's squared angular-velocity change (weight 0 in the DWA)"),
    ("dynamic", "predicted clearance to the moving obstacles at constant velocity (not in the default table)"),
    ("mover_distance", "predicted closest approach to the moving obstacles [m] (an observed feature, weight 0)"),
    ("mover_time", "time of that closest approach [s] (an observed feature, weight 0)"),
):
    CRITICS.register(_name, f"navlearn.control.dwa.critics:{_name.upper()}", _description)

SUITES = Registry("evaluation suite", "navlearn.suites")
for _name, _description in (
    ("static", "the paper's static scenario, seeded runs"),
    ("obstacle", "the paper's obstacle scenario, seeded runs"),
    ("random", "seeded scenarios on generated maps of both families"),
    ("maps", "seeded start-goal pairs on map files (--maps)"),
    ("scenarios", "seeded runs of scenario files (--scenarios): their start, goal, obstacles, movers, robot"),
    ("barn", "BARN worlds of a folder (--barn-dir), scored as BARN does"),
    ("dynamic", "the static and obstacle scenarios with 2 to 8 walkers, seeded runs"),
    ("crowd", "generated office and hall maps with 10 to 30 pedestrians, seeded"),
):
    SUITES.register(_name, f"navlearn.evaluation.suites:{_name.capitalize()}Suite", _description)
SUITES.register(
    "barn_dynamic",
    "navlearn.evaluation.suites:BarnDynamicSuite",
    "BARN worlds (--barn-dir) with pedestrians and carts (DynaBARN-style), scored as BARN does",
)


REGISTRIES = (GLOBAL_PLANNERS, LOCAL_PLANNERS, CRITICS, SUITES)


def registrations() -> list[tuple[str, str, str, str]]:
    """(registry group, name, "module:attr", description) of every entry named by its import
    path, for a worker process to register again (`restore_registrations`): spawned workers
    import navlearn afresh, without what this process registered at run time. Entries given as
    objects stay in this process (register "module:attr" for them to reach the workers)."""
    return [
        (registry.group, entry.name, entry.target, entry.description)
        for registry in REGISTRIES
        for entry in registry._entries.values()
        if isinstance(entry.target, str)
    ]


def restore_registrations(entries: list[tuple[str, str, str, str]]) -> None:
    """Register the `registrations` of another process here, replacing an entry of the same name
    with another target (a built-in the other process replaced)."""
    by_group = {registry.group: registry for registry in REGISTRIES}
    for group, name, target, description in entries:
        registry = by_group[group]
        if name not in registry._entries or registry._entries[name].target != target:
            registry.register(name, target, description, replace=True)


def is_model_file(name: str) -> bool:
    """Whether a planner name is a model file: one of `MODEL_SUFFIXES` (in any case) that exists;
    InputError for such a name, or a path (no planner name holds a "/"), that is not a file (it
    read as an unknown planner name)."""
    if Path(name).suffix.lower() not in MODEL_SUFFIXES and "/" not in name:
        return False
    require_file(Path(name), "model", InputError)
    return True


def check_planner(registry: Registry, name: str) -> None:
    """Raise ConfigError unless `name` is a planner of `registry` or a model file."""
    if not is_model_file(name):
        registry.entry(name)


def make_global_planner(
    name: str, model: str | Path | None = None, fallback: bool = False, max_window: int | None = None
) -> GlobalPlanner:
    """The global planner registered as `name`, or the neural planner of the model file `name`;
    `max_window` bounds the windows of a planner that plans on them (the neural planners'
    `set_max_size` [coarse cells]), a ConfigError for one that does not (None: its default)."""
    if is_model_file(name):
        name, model = "neural", name
    call = "factory(model, fallback)"
    planner = _built(GLOBAL_PLANNERS, name, call, ("plan",), str(model) if model else None, fallback)
    if max_window is not None:
        set_max_size = getattr(planner, "set_max_size", None)
        if set_max_size is None:
            raise ConfigError(f"a largest window side is for the neural global planners, not {name!r}")
        set_max_size(max_window)
    return planner


def make_local_planner(
    name: str, profile: RobotProfile, config: DWAConfig | None = None, model: str | Path | None = None
) -> LocalPlanner:
    """The local planner registered as `name`, or the learned DWA of the model file `name`."""
    if is_model_file(name):
        name, model = "learned", name
    call, methods = "factory(profile, config, model)", ("set_plan", "compute", "goal_reached")
    return _built(LOCAL_PLANNERS, name, call, methods, profile, config, str(model) if model else None)


def _built(registry: Registry, name: str, call: str, methods: tuple[str, ...], *args: Any) -> Any:
    """The planner that the factory registered as `name` makes of `args` (`call`: how, in words):
    PluginError, naming the entry, when the factory cannot take them or what it returns lacks one
    of `methods`. An error raised inside the factory is raised as it is."""
    entry = registry.entry(name)
    factory = entry.load()
    target = entry.target if isinstance(entry.target, str) else getattr(factory, "__qualname__", repr(factory))
    where = f"{registry.kind} {name!r} ({target})"
    try:
        inspect.signature(factory).bind(*args)
    except TypeError as exc:
        raise PluginError(f"{where}: navlearn calls {call}, which this factory cannot take ({exc})") from None
    except ValueError:  # a callable without a signature to read (a builtin): it is called as it is
        pass
    planner = factory(*args)
    missing = [method for method in methods if not callable(getattr(planner, method, None))]
    if missing:
        raise PluginError(f"{where}: its factory returned {type(planner).__name__}, which has no {', '.join(missing)}")
    return planner
