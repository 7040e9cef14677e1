"""Presets are YAML files in the package: they load to exactly the configs the Python presets
were (recorded before the move), a user's file stands where a name is expected, and --config
lays fields over a preset."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from navlearn.config import to_dict
from navlearn.errors import ConfigError
from navlearn.experiments import reproduce
from navlearn.planning.neural import dataset
from navlearn.presets import merge, preset_names
from navlearn.train import bc, ppo

RECORDED = json.loads((Path(__file__).parent / "data" / "regression" / "presets.json").read_text())
LOADERS = {"dataset": dataset.preset, "bc": bc.preset, "ppo": ppo.preset, "reproduce": reproduce.preset}


@pytest.mark.parametrize("key", sorted(RECORDED))
def test_every_shipped_preset_is_the_config_it_was(key: str):
    kind, name = key.split("/")
    assert to_dict(LOADERS[kind](name)) == RECORDED[key]


def test_the_shipped_presets_are_the_recorded_ones():
    assert {f"{k}/{n}" for k in LOADERS for n in preset_names(k)} == set(RECORDED)


def test_a_config_file_is_laid_over_the_preset_and_a_yaml_file_is_a_preset(tmp_path: Path):
    over = tmp_path / "over.yaml"
    over.write_text("data:\n  episodes: {train: 3}\n  max_length: 5.0\nepochs: 7\n")
    config = bc.preset("tiny", over)  # nested mappings merged key by key, the rest of tiny kept
    assert config.epochs == 7 and config.data.max_length == 5.0
    assert config.data.episodes == {"train": 3, "val": 1, "meta": 1} and config.model.hidden == (32,)
    own = tmp_path / "mine.yaml"
    own.write_text("size: 48\nfamilies: [open]\nepisodes: {train: 2, val: 1, test: 1}\n")
    mine = dataset.preset(str(own))
    assert mine.size == 48 and mine.families == ("open",)


def test_bad_presets_are_named(tmp_path: Path):
    with pytest.raises(ConfigError, match="unknown bc preset 'huge'; presets: crowd, fast, paper, quick, tiny"):
        bc.preset("huge")
    bad = tmp_path / "bad.yaml"
    bad.write_text("- a list\n")
    with pytest.raises(ConfigError, match="expected a mapping"):
        ppo.preset("tiny", bad)
    bad.write_text("epoch: 3\n")
    with pytest.raises(ConfigError, match=r"PPOConfig: unknown field\(s\) \['epoch'\]"):
        ppo.preset("tiny", bad)
    with pytest.raises(ConfigError, match="no such file"):
        ppo.preset(str(tmp_path / "none.yaml"))


def test_merge_keeps_what_the_overlay_does_not_name():
    assert merge({"a": {"b": 1, "c": 2}, "d": 3}, {"a": {"c": 5}}) == {"a": {"b": 1, "c": 5}, "d": 3}


def test_text_where_a_list_or_a_name_belongs_is_refused(tmp_path: Path):
    """`families: open` read as ('o', 'p', 'e', 'n') and `bc: {epochs: 0}` in a reproduce config
    was a TypeError traceback (a fuzz run's findings)."""
    from navlearn.config import from_dict
    from navlearn.experiments.reproduce import ReproducePreset
    from navlearn.planning.neural.dataset import DatasetConfig

    with pytest.raises(ConfigError, match="DatasetConfig.families must be a list, got 'open'"):
        from_dict(DatasetConfig, {"families": "open"})
    bad = tmp_path / "bad.yaml"
    bad.write_text("data: {robots: jackal}\n")
    with pytest.raises(ConfigError, match="DataConfig.robots must be a list, got 'jackal'"):
        bc.preset("tiny", bad)
    fields = {"global_data": "tiny", "global_train": {}, "global_maps": 1, "global_pairs": 1, "ppo": "tiny"}
    with pytest.raises(ConfigError, match="ReproducePreset.bc must be a string, got {'epochs': 0}"):
        from_dict(ReproducePreset, {**fields, "bc": {"epochs": 0}, "local_runs": 1})


def test_dataset_and_node_configs_that_would_fail_late_are_refused_at_once():
    """A dataset of 0 episodes, or of 1e308 m maps, failed inside its tasks after claiming the
    folder; a 1e308 s scan timeout turned the node's stale-scan stop off (a fuzz run's findings)."""
    from navlearn.config import from_dict
    from navlearn.planning.neural.dataset import DatasetConfig
    from navlearn.ros.config import NodeConfig

    with pytest.raises(ConfigError, match="every split has 0 episodes"):
        from_dict(DatasetConfig, {"episodes": {"train": 0, "val": 0, "test": 0}})
    with pytest.raises(ConfigError, match="DatasetConfig.map_size_m must be <= 10000.0"):
        from_dict(DatasetConfig, {"map_size_m": [1e308, 1e308]})
    with pytest.raises(ConfigError, match=r"map_size_m must be \(width, height\)"):
        from_dict(DatasetConfig, {"map_size_m": [5.0]})
    with pytest.raises(ConfigError, match="NodeConfig.scan_timeout must be <= 60.0"):
        NodeConfig(scan_timeout=1e308)
