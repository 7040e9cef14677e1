"""The registries: names resolve to parts, unknown names list what exists, and a planner defined
outside navlearn (here, in this test) is registered and evaluated with the same CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.control.base import Command, RobotState, Scan
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile
from navlearn.errors import ConfigError
from navlearn.geometry import wrap_angle
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.registry import CRITICS, GLOBAL_PLANNERS, LOCAL_PLANNERS, SUITES, Registry, make_global_planner


class PurePursuit:
    """A local planner defined outside navlearn: steer toward the path point 0.4 m ahead."""

    def __init__(self, profile: RobotProfile) -> None:
        self.profile = profile
        self.path = np.zeros((0, 2))
        self.goal = np.zeros(2)

    def set_plan(self, path: np.ndarray, goal_xy: np.ndarray) -> None:
        self.path, self.goal = np.asarray(path), np.asarray(goal_xy)

    def goal_reached(self, state: RobotState) -> bool:
        return bool(np.hypot(*(state.pose[:2] - self.goal)) <= 0.15)

    def compute(self, state: RobotState, scan: Scan) -> Command:
        d = np.hypot(*(self.path - state.pose[:2]).T)
        ahead = self.path[min(int(np.argmin(d)) + 8, len(self.path) - 1)]
        err = float(wrap_angle(np.arctan2(*(ahead - state.pose[:2])[::-1]) - state.pose[2]))
        v = self.profile.v_max * max(0.0, np.cos(err))
        return Command(v, 2.0 * err)


def pure_pursuit(profile: RobotProfile, config: object = None, model: str | None = None) -> PurePursuit:
    return PurePursuit(profile)


def straight_astar(model: str | None = None, fallback: bool = False) -> AStarPlanner:
    """A global planner variant defined outside navlearn: A* with no turning penalty."""
    return AStarPlanner(AStarConfig(turn_weight=0.0))


@pytest.fixture
def registered():
    LOCAL_PLANNERS.register("pure_pursuit", pure_pursuit, "a test's own local planner")
    GLOBAL_PLANNERS.register("straight", f"{__name__}:straight_astar", "a test's own global planner (lazy)")
    yield
    LOCAL_PLANNERS.unregister("pure_pursuit")
    GLOBAL_PLANNERS.unregister("straight")


def test_a_users_planners_are_evaluated_with_the_cli(registered, tmp_path, capsys):
    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(tmp_path), "--json"]
    assert main([*args, "--controller", "dwa,pure_pursuit", "--global-planner", "astar,straight"]) == 0
    out = json.loads(capsys.readouterr().out)["controllers"]
    assert set(out) == {"dwa", "pure_pursuit", "straight+dwa", "straight+pure_pursuit"}  # with A*: the bare name
    mine = out["straight+pure_pursuit"]
    assert mine["global_planner"] == "straight" and mine["local_planner"] == "pure_pursuit"
    assert mine["success_rate"] == 1.0 and mine["global_plan_ms"] > 0


def test_the_default_pairing_keeps_the_documented_keys(tmp_path, capsys):
    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(tmp_path), "--json"]
    assert main(args) == 0
    assert list(json.loads(capsys.readouterr().out)["controllers"]) == ["dwa"]


def test_unknown_names_list_what_exists():
    with pytest.raises(
        ConfigError,
        match="unknown global planner .rrt.; available: astar, neural, neural_fallback, neural_paper_rollout, neural_p",
    ):
        make_global_planner("rrt")
    for registry, names in (
        (GLOBAL_PLANNERS, ["astar", "neural", "neural_fallback", "neural_paper_rollout", "neural_paper"]),
        (
            LOCAL_PLANNERS,
            ["dwa", "teacher", "bc", "ppo", "learned", "dwa_dynamic", "bc_crowd", "ppo_crowd", "bc_fast", "ppo_fast"],
        ),
        (
            CRITICS,
            ["obstacle", "goal", "speed", "path", "smooth_v", "smooth_w", "dynamic", "mover_distance", "mover_time"],
        ),
        (SUITES, ["static", "obstacle", "random", "maps", "scenarios", "barn"]),
    ):
        assert registry.names()[: len(names)] == names


def test_registration_rules():
    reg = Registry("widget", "navlearn.test_widgets")
    reg.register("a", "json:dumps")
    with pytest.raises(ConfigError, match="already registered"):
        reg.register("a", "json:loads")
    reg.register("a", "json:loads", replace=True)
    assert reg.entry("a").load() is json.loads
    with pytest.raises(ConfigError, match="name is letters"):
        reg.register("../x", "json:dumps")
    reg.register("broken", "json:no_such_thing")
    with pytest.raises(ConfigError, match="'broken' points at 'json:no_such_thing', which cannot be loaded"):
        reg.entry("broken").load()


def test_a_model_file_is_a_planner_name(tmp_path):
    from navlearn.control.learned.selector import LearnedDWAPlanner, shipped_model_path
    from navlearn.registry import make_local_planner

    assert isinstance(make_local_planner(str(shipped_model_path("ppo")), TURTLEBOT3_BURGER), LearnedDWAPlanner)


def test_neural_paper_refuses_a_fast_model():
    from navlearn.planning.neural.planner import shipped_model_path

    with pytest.raises(ConfigError, match="needs a paper-variant model file; .* is a fast one"):
        make_global_planner("neural_paper", str(shipped_model_path()))


def test_the_architecture_doc_lists_every_registered_name() -> None:
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "architecture.md").read_text()
    section = " ".join(text.split("## Registries", 1)[1].split("\n## ", 1)[0].split())
    for name, registry in (
        ("GLOBAL_PLANNERS", GLOBAL_PLANNERS),
        ("LOCAL_PLANNERS", LOCAL_PLANNERS),
        ("CRITICS", CRITICS),
        ("SUITES", SUITES),
    ):
        listed = section.split(f"`{name}` (", 1)[1].split(")", 1)[0]
        assert listed.split(", ") == registry.names(), name


class _EmptyPath:
    """A global planner whose `plan` returns a list, not a PlanResult."""

    def plan(self, costmap: object, start_xy: object, goal_xy: object) -> list[tuple[int, int]]:
        return [(0, 0)]


class _Commanding(PurePursuit):
    """A pure pursuit whose `compute` returns `command` instead of its own."""

    command: object = None

    def compute(self, state: RobotState, scan: Scan) -> Command:
        return self.command  # type: ignore[return-value]


def _commanding(command: object):
    def make(profile: RobotProfile, config: object = None, model: str | None = None) -> _Commanding:
        planner = _Commanding(profile)
        planner.command = command
        return planner

    return make


@pytest.mark.parametrize(
    ("kind", "factory", "error"),
    [
        ("local", lambda profile: None, "navlearn calls factory(profile, config, model), which this factory cannot"),
        ("local", lambda profile, config, model: None, "returned NoneType, which has no set_plan, compute, goal_"),
        ("local", _commanding((0.1, 0.0)), "_Commanding.compute returned (0.1, 0.0), not a Command of finite numbers"),
        ("local", _commanding(Command(float("nan"), 0.0)), "returned Command(v=nan, w=0.0), not a Command"),
        ("local", _commanding(Command("fast", 0.0)), "returned Command(v='fast', w=0.0), not a Command"),  # type: ignore[arg-type]
        ("global", lambda: None, "navlearn calls factory(model, fallback), which this factory cannot take"),
        ("global", lambda model, fallback: object(), "its factory returned object, which has no plan"),
        ("global", lambda model, fallback: _EmptyPath(), "_EmptyPath.plan returned list, not a PlanResult"),
    ],
)
def test_a_planner_that_breaks_its_contract_is_named_in_one_line(kind, factory, error, capsys) -> None:
    """A user's planner that breaks the interface (the factory's signature, its result's methods,
    what `compute` and `plan` return) is a one-line error naming it, exit 2, not a traceback
    from inside the loop (or, for a NaN command, a silent stop until the timeout)."""
    registry, option = (LOCAL_PLANNERS, "--controller") if kind == "local" else (GLOBAL_PLANNERS, "--global-planner")
    registry.register("broken", factory)
    try:
        code = main(["simulate", "--scenario", "static", option, "broken"])
    finally:
        registry.unregister("broken")
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and error in err, err


def test_list_shows_a_users_planner_and_check_judges_it(registered, capsys) -> None:
    """`navlearn list` names each registered part with its description and target; `navlearn
    check` passes a planner that keeps the interface and fails (exit 2, one line) one that does not."""
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "pure_pursuit           a test's own local planner [" in out
    assert f"straight               a test's own global planner (lazy) [{__name__}:straight_astar]" in out
    assert main(["check", "--controller", "pure_pursuit", "--global-planner", "straight"]) == 0
    assert "local planner 'pure_pursuit': keeps the interface" in capsys.readouterr().out
    LOCAL_PLANNERS.register("too_fast", _commanding(Command(1.0, 0.0)))
    try:
        assert main(["check", "--controller", "too_fast"]) == 2
    finally:
        LOCAL_PLANNERS.unregister("too_fast")
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "_Commanding.compute asked for v 1.000 m/s, w 0.000 rad/s, beyond" in err
    assert main(["check", "--global-planner", "astar", "--model", "x.pt"]) == 2  # it would be ignored
    assert "--model goes with --controller" in capsys.readouterr().err
    assert main(["check", "--controller", "pure_pursuit,dwa"]) == 0  # a comma list, as every other command takes
    assert "local planner 'dwa': keeps the interface" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("option", "name", "error"),
    [
        ("--controller", "nope.pt", "model file not found: nope.pt"),  # was: unknown local planner 'nope.pt'
        ("--global-planner", "runs/g/best.onnx", "model file not found: runs/g/best.onnx"),
        ("--controller", "MODEL.ONNX", "model file not found: MODEL.ONNX"),  # any case
        ("--global-planner", "FOLDER", "is a folder, not a model file"),
    ],
)
def test_a_model_file_that_is_not_there_is_named_as_one(option, name, error, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "FOLDER").mkdir()
    name = str(tmp_path / name) if name == "FOLDER" else name
    assert main(["simulate", "--scenario", "static", option, name]) == 2
    assert error in capsys.readouterr().err
