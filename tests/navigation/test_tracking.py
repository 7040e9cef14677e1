"""The lidar tracker on simulated scans of a walking person, and the oracle's truth."""

import warnings

import numpy as np
import pytest

from navlearn.control.base import Scan
from navlearn.errors import ConfigError
from navlearn.maps import GridMap
from navlearn.navigation.tracking import LidarTracker, TrackerConfig
from navlearn.sim.lidar import Lidar, LidarConfig
from navlearn.sim.movers import Cart, Movers, MoverSet, Pedestrian
from navlearn.sim.oracle import oracle_tracks


def _room() -> tuple[GridMap, Lidar]:
    occ = np.zeros((120, 160), bool)
    occ[0], occ[-1], occ[:, 0], occ[:, -1] = True, True, True, True
    grid = GridMap.from_occupancy(occ, 0.05)
    return grid, Lidar(LidarConfig(range_max=8.0, noise_std=0.01), occ, grid.spec)


def test_a_walking_person_is_tracked_and_walls_are_not():
    grid, lidar = _room()
    pose = np.array([1.0, 3.0, 0.0])
    tracker = LidarTracker(grid)
    rng = np.random.default_rng(0)
    velocity = np.array([-0.6, 0.4])
    for k in range(30):  # 3 s at 10 Hz
        person = np.array([6.0, 1.5]) + velocity * 0.1 * k
        ranges = lidar.scan(pose[None], rng, np.array([[*person, 0.25]]))[0]
        tracks = tracker.update(pose, Scan(ranges, lidar.angles, 8.0), 0.1 * k)
    assert len(tracks) == 1
    assert tracks[0].position == pytest.approx(person, abs=0.06)
    assert tracks[0].velocity == pytest.approx(velocity, abs=0.1)
    assert 0.1 < tracks[0].radius < 0.3


def test_tracks_are_dropped_when_unseen_and_config_is_checked():
    grid, lidar = _room()
    pose = np.array([1.0, 3.0, 0.0])
    tracker = LidarTracker(grid, TrackerConfig(max_age=0.3))
    disc = np.array([[4.0, 3.0, 0.25]])
    for k in range(5):
        tracker.update(pose, Scan(lidar.scan(pose[None], None, disc)[0], lidar.angles, 8.0), 0.1 * k)
    assert len(tracker.tracks()) == 1
    empty = Scan(lidar.scan(pose[None])[0], lidar.angles, 8.0)
    assert len(tracker.update(pose, empty, 0.6)) == 1  # last seen at 0.4 s: kept for 0.3 s
    assert tracker.update(pose, empty, 0.8) == []
    with pytest.raises(ConfigError, match="TrackerConfig.gate must be > 0.0"):
        TrackerConfig(gate=0.0)


def test_oracle_reads_the_simulators_truth():
    occ = np.zeros((40, 40), bool)
    cart = Cart((0.5, 1.0), (1.5, 1.0), speed=0.4, length=0.6, width=0.4)
    movers = Movers(
        MoverSet((Pedestrian(((0.5, 0.5), (1.5, 0.5))),), (cart,)), occ, GridMap.from_occupancy(occ, 0.05).spec
    )
    for _ in range(5):
        movers.step(0.1, np.array([10.0, 10.0, 0.0, 0.0, 0.1]))
    person, box = oracle_tracks(movers)
    assert np.array_equal(person.position, movers.pos[0]) and np.array_equal(person.velocity, movers.vel[0])
    assert box.position == pytest.approx([0.7, 1.0]) and box.velocity == pytest.approx([0.4, 0.0])
    assert box.radius == pytest.approx(np.hypot(0.3, 0.2))


def test_dropped_beams_are_no_returns_and_raise_no_warning():
    grid, lidar = _room()
    pose = np.array([1.0, 3.0, 0.0])
    ranges = lidar.scan(pose[None], None, np.array([[4.0, 3.0, 0.25]]))[0]
    dropped = ranges.copy()
    dropped[::7], dropped[3::7] = np.inf, np.nan  # a realistic lidar's dropouts, away from the person
    person = np.abs(lidar.angles) < 0.15
    dropped[person] = ranges[person]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        centres, radii = LidarTracker(grid).detections(pose, Scan(dropped, lidar.angles, 8.0))
    assert len(centres) == 1 and centres[0] == pytest.approx([4.0, 3.0], abs=0.1) and 0.1 < radii[0] < 0.3


def _clusters_loop(order, ok, xy, gap, min_points):  # type: ignore[no-untyped-def]
    """The clustering as the tracker first wrote it, a Python loop over the beams in turn."""
    out, cluster = [], []
    for b in [*order.tolist(), -1]:
        if b >= 0 and ok[b] and (not cluster or np.hypot(*(xy[b] - xy[cluster[-1]])) <= gap):
            cluster.append(b)
            continue
        if len(cluster) >= min_points:
            out.append(cluster)
        cluster = [b] if b >= 0 and ok[b] else []
    return out


def test_the_clustering_kernel_finds_the_python_loops_clusters():
    from navlearn.navigation.tracking import clusters

    rng = np.random.default_rng(0)
    for case in range(500):
        n = int(rng.integers(1, 400))
        xy = np.cumsum(rng.normal(0.0, rng.choice([0.05, 0.2, 1.0]), (n, 2)), axis=0)
        ok = rng.random(n) < rng.choice([0.3, 0.9, 1.0])
        gaps = np.flatnonzero(~ok)
        order = np.roll(np.arange(n), -int(gaps[0])) if len(gaps) else np.arange(n)
        gap, min_points = float(rng.choice([0.1, 0.2, 0.5])), int(rng.integers(1, 5))
        got = [order[first:end].tolist() for first, end in clusters(order, ok, xy, gap, min_points)]
        assert got == _clusters_loop(order, ok, xy, gap, min_points), case
