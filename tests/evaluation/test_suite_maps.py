"""The evaluation suites' generated maps are none of the training sets' maps."""

import hashlib

from navlearn.evaluation.runner import build_trials, suite_of
from navlearn.maps import GridMap
from navlearn.planning.neural.dataset import SPLIT_MAP_SEED_BASE, DatasetConfig, map_for
from navlearn.presets import load_preset
from navlearn.sim.scenarios import random_scenario
from navlearn.train.bc import SPLIT_SEED_BASE
from navlearn.train.ppo import PPO_SEEDS


def _digest(grid: GridMap) -> str:
    return hashlib.sha256(grid.data.tobytes() + str(grid.data.shape).encode()).hexdigest()


def test_the_random_suites_maps_are_no_training_maps():
    """Seed 0's 100 maps were 100 of the shipped neural planner's `quick` training maps (the
    same generator and integer seeds; a training review's finding)."""
    suite = suite_of("random")
    runs = 40
    evaluation = {_digest(suite.scenario(t.key).grid) for t in build_trials("random", ["dwa"], runs, 0)}
    assert len(evaluation) == runs
    quick = load_preset(DatasetConfig, "dataset", "quick")
    training = {_digest(map_for(quick, SPLIT_MAP_SEED_BASE["train"] + i, i)) for i in range(2 * runs)}
    families = ("open", "obstacle_rich")
    training |= {_digest(random_scenario(families[i % 2], base + i).grid) for base in
                 (*SPLIT_SEED_BASE.values(), PPO_SEEDS[0]) for i in range(runs // 4)}  # fmt: skip
    old = {_digest(random_scenario(families[i % 2], i).grid) for i in range(runs)}
    assert old <= training  # the check can fail: the suite's maps before were training maps
    assert not evaluation & training
