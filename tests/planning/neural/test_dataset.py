from pathlib import Path

import numpy as np
import pytest

from navlearn.errors import ConfigError, NavlearnError
from navlearn.planning.base import DIRECTIONS
from navlearn.planning.neural.dataset import generate_dataset, load_split, preset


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
