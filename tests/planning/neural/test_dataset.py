from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from navlearn.errors import ConfigError, NavlearnError
from navlearn.planning.base import DIRECTIONS
from navlearn.planning.neural import dataset as dataset_module
from navlearn.planning.neural.dataset import (
    MAPS_PER_SEED,
    MAX_DATASET_SEED,
    SPLIT_MAP_SEED_BASE,
    DatasetConfig,
    generate_dataset,
    load_split,
    preset,
)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("ds")
    generate_dataset(preset("tiny"), out, progress=False)
    return out


def test_samples_are_expert_moves_on_traversable_cells(tiny: Path):
    split = load_split(tiny, "train")
    assert len(split) > 100
    kinds = set(split.samples[:, 1].tolist())
    assert kinds == {0, 1}  # path states and recovery states
    for i in range(0, len(split), 7):
        coarse, current, goal, action, path = split.sample(i)
        assert coarse.shape == (32, 32) and tuple(path[0]) == tuple(current) and tuple(path[-1]) == tuple(goal)
        assert tuple(path[1] - path[0]) == tuple(DIRECTIONS[action])
        assert (coarse[path[:, 0], path[:, 1]] < 253).all()


def test_recovery_states_are_off_the_expert_path(tiny: Path):
    split = load_split(tiny, "train")
    for i in np.flatnonzero(split.samples[:, 1] == 1)[:50]:
        episode = split.samples[i, 0]
        _, current, *_ = split.sample(int(i))
        assert tuple(current) not in {tuple(c) for c in split.episode_path(episode).tolist()}


def test_splits_never_share_a_map(tiny: Path):
    seeds = {s: set(load_split(tiny, s).arrays["map_seed"].tolist()) for s in ("train", "val", "test")}
    assert not seeds["train"] & seeds["val"] and not seeds["train"] & seeds["test"] and not seeds["val"] & seeds["test"]


def test_datasets_of_different_seeds_never_share_a_map():
    """Map seeds were base + seed 10^6 + index under every seed: seed 10's training maps were seed
    0's validation maps. Seeds past MAX_DATASET_SEED are refused; the ranges of those allowed lie
    apart, from the first to the last map index of a split."""
    last = MAPS_PER_SEED - 1
    ranges = [
        (base + seed * MAPS_PER_SEED, base + seed * MAPS_PER_SEED + last)
        for base in SPLIT_MAP_SEED_BASE.values()
        for seed in range(MAX_DATASET_SEED + 1)
    ]
    ranges.sort()
    assert all(a[1] < b[0] for a, b in zip(ranges, ranges[1:], strict=False))
    with pytest.raises(ConfigError, match="seed s \\+ 10 would train on seed s's validation and test maps"):
        DatasetConfig(seed=MAX_DATASET_SEED + 1)
    assert DatasetConfig(seed=MAX_DATASET_SEED).seed == MAX_DATASET_SEED
    config = preset("tiny", seed=3)  # the map seeds a shard writes: its seed's own
    shard = dataset_module._shard_episodes(config, "val", 0)
    low = SPLIT_MAP_SEED_BASE["val"] + 3 * MAPS_PER_SEED
    assert (shard["map_seed"] >= low).all() and (shard["map_seed"] < low + MAPS_PER_SEED).all()


def test_a_shard_whose_maps_would_leave_its_seeds_range_stops(monkeypatch: pytest.MonkeyPatch):
    """Skipped episodes move a shard on to later maps: past its seed's range it would take the next
    seed's."""
    monkeypatch.setattr(dataset_module, "MAPS_PER_SEED", 2)
    dataset_module._shard_episodes(preset("tiny"), "train", 0)  # episodes 0-7: maps 0 and 1
    with pytest.raises(NavlearnError, match="dataset train shard 1: map 2 leaves seed 0's maps"):
        dataset_module._shard_episodes(preset("tiny"), "train", 1)


def test_deterministic_and_resumes_only_missing_shards(tiny: Path, tmp_path: Path):
    other = tmp_path / "again"
    generate_dataset(preset("tiny"), other, progress=False)
    for name in ("train_0000.npz", "val_0000.npz"):
        a, b = np.load(tiny / name), np.load(other / name)
        assert all(np.array_equal(a[k], b[k]) for k in a.files)
    (other / "train_0001.npz").unlink()
    before = (other / "train_0000.npz").stat().st_mtime_ns
    generate_dataset(preset("tiny"), other, progress=False)
    assert (other / "train_0001.npz").is_file() and (other / "train_0000.npz").stat().st_mtime_ns == before


def test_corrupt_shard_and_config_mismatch_are_named(tmp_path: Path):
    generate_dataset(preset("tiny"), tmp_path, progress=False)
    (tmp_path / "val_0000.npz").write_bytes(b"garbage")
    with pytest.raises(NavlearnError, match="corrupt"):
        load_split(tmp_path, "val")
    with pytest.raises(ConfigError, match="another config"):
        generate_dataset(preset("tiny", seed=1), tmp_path, progress=False)
    with pytest.raises(ConfigError, match="unknown dataset preset"):
        preset("huge")


def test_an_incomplete_dataset_is_refused_until_it_is_finished(tiny: Path, tmp_path: Path):
    """`data global` killed midway leaves meta.json listing the shards written so far: train
    global trained on them without a word (a training review's finding)."""
    import json
    import shutil

    part = tmp_path / "part"
    shutil.copytree(tiny, part)
    meta = json.loads((part / "meta.json").read_text())
    assert sum(n.startswith("train_") for n in meta["shards"]) >= 2
    del meta["shards"]["train_0001.npz"]
    (part / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(NavlearnError, match="incomplete: 1 of its .* train shards .*the first: train_0001.npz"):
        load_split(part, "train")
    load_split(part, "val")  # a complete split still loads
    generate_dataset(preset("tiny"), part, progress=False)  # finishing it mends it
    assert len(load_split(part, "train")) == len(load_split(tiny, "train"))


def test_real_like_maps_follow_the_ranges_and_are_seeded():
    from navlearn.maps import ALL_FAMILIES
    from navlearn.planning.neural.dataset import map_for

    cfg = preset("real", map_size_range_m=(5.0, 9.0), resolution_range=(0.05, 0.1), max_cells=150)
    for i in range(6):
        grid = map_for(cfg, 100 + i, i)
        assert np.array_equal(grid.data, map_for(cfg, 100 + i, i).data)
        assert max(grid.shape) <= 150 + 2 * round(3.0 / grid.resolution)  # plus the SLAM border
        assert 0.05 <= grid.resolution <= 0.1 or grid.resolution == 0.05
        assert grid.name.split("_")[0] in {f.split("_")[0] for f in ALL_FAMILIES}
    classic = map_for(replace(cfg, classic_fraction=1.0), 7, 3)
    assert classic.shape == (192, 240) and classic.name.startswith("obstacle_rich")


def test_a_dataset_of_every_family_generates_and_loads(tmp_path: Path):
    from navlearn.maps import ALL_FAMILIES

    cfg = preset(
        "tiny",
        episodes={"train": 12, "val": 6, "test": 0},
        families=ALL_FAMILIES,
        episodes_per_map=1,
        map_size_range_m=(5.0, 8.0),
        resolution_range=(0.05, 0.1),
        slam_range=(0.0, 1.0),
        max_length_m=8.0,
    )
    generate_dataset(cfg, tmp_path, progress=False)
    split = load_split(tmp_path, "train")
    assert split.episodes == 12 and set(split.arrays["family"].tolist()) == set(range(len(ALL_FAMILIES)))
    coarse, current, goal, action, path = split.sample(0)
    assert (coarse[path[:, 0], path[:, 1]] < 253).all()


def test_map_range_settings_are_checked():
    with pytest.raises(ConfigError, match="families"):
        preset("tiny", families=("open", "cave"))
    with pytest.raises(ConfigError, match="map_size_range_m"):
        preset("tiny", map_size_range_m=(9.0, 5.0))
    with pytest.raises(ConfigError, match="slam_range"):
        preset("tiny", slam_range=(0.0, 2.0))


def test_a_folder_made_before_the_map_range_fields_still_resumes(tmp_path: Path):
    import json

    cfg = preset("tiny", episodes={"train": 8, "val": 0, "test": 0})
    generate_dataset(cfg, tmp_path, progress=False)
    meta = json.loads((tmp_path / "meta.json").read_text())
    for key in ("families", "map_size_range_m", "resolution_range", "slam_range", "max_cells", "classic_fraction"):
        del meta["config"][key]
    (tmp_path / "meta.json").write_text(json.dumps(meta))
    resumed, written = generate_dataset(cfg, tmp_path, progress=False)
    assert resumed["counts"] == meta["counts"] and written == 0
    with pytest.raises(ConfigError, match="another config"):
        generate_dataset(replace(cfg, slam_range=(0.0, 1.0)), tmp_path, progress=False)
