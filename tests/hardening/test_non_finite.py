"""inf and NaN never reach arithmetic: every float field of every config dataclass refuses them,
and the CLI turns them into one line, exit 2 (a hang and a false "no path" before)."""

import dataclasses
import json
import math
import typing
from pathlib import Path

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.control.dwa import DWAConfig
from navlearn.control.kinematics import RobotProfile
from navlearn.control.learned.model import SelectorConfig
from navlearn.errors import ConfigError
from navlearn.maps.generate import MapGenConfig
from navlearn.navigation.tracking import TrackerConfig
from navlearn.planning import AStarConfig
from navlearn.planning.neural.dataset import DatasetConfig
from navlearn.planning.neural.encoding import EncodingConfig
from navlearn.planning.neural.model import ModelConfig
from navlearn.ros.config import NodeConfig
from navlearn.sim.env import RewardConfig
from navlearn.sim.lidar import LidarConfig
from navlearn.train.bc import BCConfig, DataConfig
from navlearn.train.global_planner import TrainConfig
from navlearn.train.ppo import PPOConfig

CONFIGS = [
    AStarConfig,
    BCConfig,
    DataConfig,
    DatasetConfig,
    DWAConfig,
    EncodingConfig,
    LidarConfig,
    MapGenConfig,
    NodeConfig,
    PPOConfig,
    RewardConfig,
    RobotProfile,
    SelectorConfig,
    TrainConfig,
]


def _float_fields() -> list[tuple[type, str, object]]:
    cases = []
    for cls in CONFIGS:
        default = cls()
        for f in dataclasses.fields(cls):
            value = getattr(default, f.name)
            if isinstance(value, float):
                cases += [(cls, f.name, bad) for bad in (math.inf, -math.inf, math.nan)]
            elif isinstance(value, tuple) and value and all(isinstance(v, float) for v in value):
                cases.append((cls, f.name, (math.inf,) + value[1:]))
    return cases


FLOAT_FIELDS = _float_fields()


def test_the_table_covers_every_config_with_float_fields():
    assert {c for c, _, _ in FLOAT_FIELDS} == set(CONFIGS)
    assert len(FLOAT_FIELDS) > 150


@pytest.mark.parametrize(("cls", "name", "value"), FLOAT_FIELDS, ids=lambda v: getattr(v, "__name__", str(v)))
def test_every_config_float_field_refuses_non_finite_values(cls: type, name: str, value: object):
    with pytest.raises(ConfigError, match=rf"{name} must be (finite|a number|<|>|<=|>=)") as info:
        cls(**{name: value})
    assert "\n" not in str(info.value)


def _count_fields() -> list[tuple[type, str, object]]:
    cases = []
    for cls in [*CONFIGS, ModelConfig, TrackerConfig]:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if hints[f.name] is int:
                default = getattr(cls(), f.name)
                cases += [(cls, f.name, default - 0.5 if default >= 1 else default + 0.5), (cls, f.name, "3")]
    return cases


@pytest.mark.parametrize(("cls", "name", "value"), _count_fields(), ids=lambda v: getattr(v, "__name__", str(v)))
def test_every_config_count_refuses_fractions_and_text(cls: type, name: str, value: object):
    with pytest.raises(ConfigError, match=rf"{name} must be (an integer|a number)"):  # 2.5 beams was rounded to 3
        cls(**{name: value})


PLAN = ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7"]


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (["--turn-weight", "inf"], 2, "AStarConfig.turn_weight must be finite, got inf"),
        (["--cost-weight", "inf"], 2, "AStarConfig.cost_weight must be finite, got inf"),
        (["--turn-weight", "nan"], 2, "AStarConfig.turn_weight must be a number, got nan"),
        (["--turn-weight", "1e308"], 2, "AStarConfig.turn_weight must be <= 1000000.0, got 1e+308"),
        (["--cost-weight", "1e308"], 2, "AStarConfig.cost_weight must be <= 1000000.0, got 1e+308"),
        (["--inflation-radius", "inf"], 2, "--inflation-radius must be finite, got inf"),
        (["--robot-radius", "nan"], 2, "--robot-radius must be a number, got nan"),
        (["--cost-scaling", "1e308"], 2, "--cost-scaling must be <= 1000000.0, got 1e+308"),
        (["--robot-radius", "1e308"], 1, "START_OCCUPIED"),
        (["--inflation-radius", "1e308"], 0, ""),
        (["--turn-weight", "1e6", "--cost-weight", "1e6"], 0, ""),
    ],
)
def test_plan_weights(args: list[str], code: int, message: str, capsys, recwarn):  # type: ignore[no-untyped-def]
    assert main(PLAN + args) == code
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == (code != 0), err
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("horizon: .inf\n", "DWAConfig.horizon must be finite, got inf"),
        (
            "critic_settings: {goal: {weight: .nan}}\n",
            "DWAConfig.critic_settings.goal.weight must be a number, got nan",
        ),
        ("critic_settings: {obstacle: {weight: -.inf}}\n", "DWAConfig.critic_settings.obstacle.weight must be finite"),
        (  # an exponent is a number (YAML 1.2), here one beyond float: inf
            "critic_settings: {goal: {heading_weight: 1e999}}\n",
            "DWAConfig.critic_settings.goal.heading_weight must be finite, got inf",
        ),
        (
            "critic_settings: {goal: {scale: 1.0}}\n",
            "DWAConfig.critic_settings.goal takes the keys ['weight', 'heading_weight']",
        ),
        ("critics: [obstacle, nope]\n", "unknown DWA critic 'nope'; available: obstacle, goal"),
        ("critics: null\n", "DWAConfig.critics must be a list of critic names, got None"),  # found by fuzzing
        ("critics: [[]]\n", "DWAConfig.critics must be a list of critic names, got [[]]"),
    ],
)
def test_dwa_config_yaml_refuses_non_finite_values(text: str, message: str, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    path = tmp_path / "dwa.yaml"
    path.write_text(text)
    assert main(["simulate", "--scenario", "static", "--dwa-config", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"navlearn: error: {path}: {message}") and err.count("\n") == 1, err  # the file named


def test_numpy_numbers_and_bools_count_as_pythons():
    from navlearn.config import fits

    assert fits(bool, np.bool_(True)) and fits(int, np.int64(3)) and fits(float, np.float32(0.5))
    assert not fits(int, np.bool_(True)) and not fits(float, np.bool_(False)) and not fits(bool, 1)
    assert DWAConfig(n_v=np.int64(7)).n_v == 7
    from navlearn.config import to_dict

    config = TrainConfig(augment=np.bool_(False), epochs=np.int64(2))  # held as Python's: JSON and YAML take it
    assert type(config.augment) is bool and type(config.epochs) is int and json.dumps(to_dict(config))
