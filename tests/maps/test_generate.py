import numpy as np
import pytest
from scipy import ndimage

from navlearn.errors import ConfigError
from navlearn.maps import ALL_FAMILIES, FAMILIES, MapGenConfig, generate_map


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_same_map_and_seeds_differ(family):
    a, b, c = generate_map(family, 7), generate_map(family, 7), generate_map(family, 8)
    assert np.array_equal(a.data, b.data)
    assert not np.array_equal(a.data, c.data)


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("seed", range(8))
def test_free_space_is_one_region_with_closed_outer_walls(family, seed):
    gm = generate_map(family, seed)
    _, n = ndimage.label(gm.free)
    assert n == 1
    wall = round(0.15 / 0.05)
    occ = gm.occupied
    assert occ[:wall].all() and occ[-wall:].all() and occ[:, :wall].all() and occ[:, -wall:].all()
    assert 0.05 < gm.free.mean() < 0.95


def test_obstacle_rich_is_more_cluttered_than_open():
    open_occ = np.mean([generate_map("open", s).occupied.mean() for s in range(10)])
    rich_occ = np.mean([generate_map("obstacle_rich", s).occupied.mean() for s in range(10)])
    assert rich_occ > open_occ + 0.05


def test_size_and_resolution_are_configurable():
    gm = generate_map(MapGenConfig.for_family("open", width_m=20.0, height_m=8.0, resolution=0.1), 1)
    assert gm.shape == (80, 200) and gm.resolution == 0.1


def test_config_validation():
    with pytest.raises(ConfigError, match="family"):
        MapGenConfig(family="maze")
    with pytest.raises(ConfigError, match="width_m"):
        MapGenConfig.for_family("open", width_m=1.0)
    with pytest.raises(ConfigError, match="unknown map family"):
        MapGenConfig.for_family("cave")


NEW_FAMILIES = ("warehouse", "office", "hall", "house")


def _small(family: str, **kw: object) -> MapGenConfig:
    return MapGenConfig.for_family(family, width_m=14.0, height_m=10.0, resolution=0.1, **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize("family", NEW_FAMILIES)
def test_new_families_are_seeded_closed_and_connected(family):
    a, b, c = (generate_map(_small(family), s) for s in (3, 3, 4))
    assert np.array_equal(a.data, b.data) and not np.array_equal(a.data, c.data)
    assert a.shape == (100, 140)
    occ = a.occupied
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    _, n = ndimage.label(a.free)
    assert n == 1  # clean maps: free pockets filled
    assert 0.3 < a.free.mean() < 0.97


def test_families_differ_in_look():
    def mean(family: str, what: str) -> float:
        return float(np.mean([getattr(generate_map(_small(family), s), what).mean() for s in range(4)]))

    assert mean("hall", "free") > mean("warehouse", "free") + 0.1  # racks fill a warehouse
    assert mean("hall", "free") > mean("office", "free")  # office walls
    assert any((generate_map(_small("warehouse"), s).data == -1).any() for s in range(4))  # hollow racks


@pytest.mark.parametrize("family", ALL_FAMILIES)
def test_slam_artefacts_add_unknown_border_and_keep_values(family):
    clean, slam = generate_map(_small(family), 1), generate_map(_small(family, slam=1.0), 1)
    assert set(np.unique(slam.data).tolist()) <= {-1, 0, 100}
    assert (slam.data == -1).mean() > (clean.data == -1).mean() + 0.02
    assert slam.free.sum() > 0.2 * clean.free.sum()
    assert np.array_equal(slam.data, generate_map(_small(family, slam=1.0), 1).data)


def test_slam_strength_is_checked():
    with pytest.raises(ConfigError, match="slam"):
        _small("hall", slam=1.5)
