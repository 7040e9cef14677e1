import numpy as np
import pytest
from scipy import ndimage

from navlearn.errors import ConfigError
from navlearn.maps import FAMILIES, MapGenConfig, generate_map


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
