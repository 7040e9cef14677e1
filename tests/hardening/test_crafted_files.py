"""Small files crafted to cost without bound: YAML aliases that expand to 10^9 values, a
social-force step that never ends a period, a dataset shard whose offsets declare 10^10 samples.
Each is refused at once, naming the file and the value."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from navlearn.config import MAX_YAML_VALUES, read_yaml
from navlearn.errors import ConfigError, InputError, MapFormatError
from navlearn.maps import load_map
from navlearn.planning.neural.dataset import load_split
from navlearn.sim.scenarios import load_scenario

SCENARIO = """name: crafted
map: office_open
start: [5.675, 8.925, -0.1974]
goal: [3.325, 6.725]
movers:
  pedestrians:
"""


def test_yaml_aliases_that_expand_past_the_bound_are_refused(tmp_path: Path):
    laughs = "      - &a0 [4.0, 7.0]\n" + "".join(
        f"      - &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]\n" for i in range(1, 10)
    )
    path = tmp_path / "laughs.yaml"
    path.write_text(SCENARIO + "    - route:\n" + laughs)  # 708 bytes, 10^9 values expanded
    with pytest.raises(ConfigError, match=f"laughs.yaml: expands to over {MAX_YAML_VALUES} values"):
        load_scenario(path)
    shared = tmp_path / "shared.yaml"
    shared.write_text("route: &r [[1.0, 2.0], [3.0, 4.0]]\nagain: *r\n")  # an alias used as intended
    assert read_yaml(shared) == {"route": [[1.0, 2.0], [3.0, 4.0]], "again": [[1.0, 2.0], [3.0, 4.0]]}


def test_a_key_given_twice_is_refused_and_merge_keys_still_override(tmp_path: Path):
    """PyYAML kept the last of two values, Nav2's yaml-cpp the first: a map YAML with two
    resolutions loaded at another scale than Nav2's (a map-format audit's finding)."""
    path = tmp_path / "m.yaml"
    path.write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nresolution: 0.1\n")
    with pytest.raises(
        MapFormatError, match="m.yaml: not valid YAML \\(line 4, column 1: the key 'resolution' appears twice"
    ):
        load_map(path)
    (tmp_path / "c.yaml").write_text("dwa: {v_samples: 7, v_samples: 9}\n")
    with pytest.raises(ConfigError, match="the key 'v_samples' appears twice"):
        read_yaml(tmp_path / "c.yaml")
    (tmp_path / "merge.yaml").write_text("base: &b {x: 1, y: 2}\nover:\n  <<: *b\n  x: 5\n")
    assert read_yaml(tmp_path / "merge.yaml")["over"] == {"x": 5, "y": 2}


def test_a_social_force_step_too_short_to_end_a_period_is_refused(tmp_path: Path):
    path = tmp_path / "step.yaml"
    path.write_text(SCENARIO + "    - route: [[4.0, 7.0], [4.5, 7.5]]\n  social:\n    step: 1.0e-9\n")
    message = "step.yaml: movers.social: SocialForceConfig.step must be >= 0.001, got 1e-09"
    with pytest.raises(ConfigError, match=message):
        load_scenario(path)


def test_dataset_offsets_that_overrun_their_arrays_are_refused(tmp_path: Path):
    shard = tmp_path / "train_0000.npz"
    np.savez(
        shard,
        family=np.zeros(1, np.int64),
        map_seed=np.zeros(1, np.int64),
        start=np.zeros((1, 2), np.int64),
        goal=np.ones((1, 2), np.int64),
        window=np.zeros((1, 4), np.int64),
        coarse=np.zeros((1, 8, 8), np.uint8),
        path_cells=np.array([[0, 0], [1, 1]], np.int16),
        path_offsets=np.array([0, 10**10], np.int64),  # one episode of 10^10 cells, 2 held
        rec_cells=np.zeros((0, 2), np.int16),
        rec_episode_offsets=np.array([0, 0], np.int64),
        rec_path_cells=np.zeros((0, 2), np.int16),
        rec_path_offsets=np.array([0], np.int64),
    )
    meta = {"config": {"size": 8, "cost_weight": 3.0}, "counts": {}}
    meta["shards"] = {shard.name: hashlib.sha256(shard.read_bytes()).hexdigest()}  # a checksum proves no intent
    (tmp_path / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match="train_0000.npz: path_offsets must rise from 0 to the 2 rows of path_cells"):
        load_split(tmp_path, "train")
