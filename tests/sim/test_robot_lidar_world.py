import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.ndimage import distance_transform_edt

from navlearn.control.dwa import _kernels as dwa_kernels
from navlearn.control.kinematics import JACKAL, TURTLEBOT3_BURGER
from navlearn.errors import ConfigError
from navlearn.geometry import integrate_arcs
from navlearn.maps import GridMap
from navlearn.sim import _kernels
from navlearn.sim.lidar import Lidar, LidarConfig
from navlearn.sim.robot import step_robots
from navlearn.sim.world import EXACT_CLEARANCE_M, Obstacle, World
from tests.reference.sim_reference import reference_footprint_hit, reference_ray


def test_acceleration_and_velocity_limits():
    p = TURTLEBOT3_BURGER
    poses, vel = np.zeros((3, 3)), np.zeros((3, 2))
    cmds = np.array([[1.0, 5.0], [0.1, -0.1], [np.nan, np.inf]])
    new_poses, new_vel = step_robots(p, poses, vel, cmds)
    assert new_vel[0, 0] == pytest.approx(0.22) and new_vel[0, 1] == pytest.approx(0.32)  # v limit, w accel limit
    assert np.allclose(new_vel[1], [0.1, -0.1])
    assert np.allclose(new_vel[2], [0.0, 0.0]) and np.isfinite(new_poses).all()


def test_straight_and_arc_motion_are_exact():
    p = TURTLEBOT3_BURGER
    pose, vel = np.zeros((1, 3)), np.array([[0.2, 0.5]])
    for _ in range(20):
        pose, vel = step_robots(p, pose, vel, np.array([[0.2, 0.5]]))
    expected = integrate_arcs(np.zeros(3), 0.2, 0.5, 2.0)
    assert np.allclose(pose[0], expected, atol=1e-9)


def test_dwa_rollout_kernel_matches_the_arc_formula():
    rng = np.random.default_rng(0)
    commands = np.column_stack([rng.uniform(0, 0.5, 20), rng.choice([0.0, 1e-12, -0.7, 2.0], 20)])
    times = np.linspace(0.1, 1.7, 17)
    got = dwa_kernels.rollout_arcs(0.3, -0.2, 1.1, commands, times)
    ref = integrate_arcs(np.broadcast_to([0.3, -0.2, 1.1], (20, 17, 3)), commands[:, :1], commands[:, 1:], times[None])
    assert np.allclose(got, ref, atol=1e-12)


def test_profiles_and_validation():
    assert JACKAL.radius == 0.25 and JACKAL.v_max == 0.5
    with pytest.raises(ConfigError, match="v_max"):
        type(TURTLEBOT3_BURGER)(v_max=-1.0)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
@example(12652)  # a ray that clips a cell corner for 0.3e-3 cells
def test_raycast_matches_exact_reference(seed):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    occ = rng.random((20, 24)) < rng.choice([0.0, 0.02, 0.15])
    x, y = rng.uniform(1, 23), rng.uniform(1, 19)
    occ[int(y), int(x)] = False
    angles = rng.uniform(-np.pi, np.pi, 16)
    out = np.empty((1, 16))
    free_distance = distance_transform_edt(~occ) if occ.any() else np.full(occ.shape, np.inf)
    _kernels.raycast(occ, free_distance, np.array([[x, y, 0.3]]), angles, 15.0, out)
    for b, a in enumerate(angles):
        ref = reference_ray(occ, x, y, a + 0.3, 15.0)
        if np.isinf(ref):
            assert np.isinf(out[0, b])
        else:
            assert out[0, b] == pytest.approx(ref, abs=1e-6)


def test_lidar_ranges_noise_and_no_return():
    data = np.zeros((40, 40), np.int8)
    data[:, 30] = 100  # a wall at x = 1.5 m (cells of 0.05 m)
    lidar = Lidar(LidarConfig(beams=4, noise_std=0.0), GridMap(data, 0.05).occupied, GridMap(data, 0.05).spec)
    ranges = lidar.scan(np.array([[0.525, 1.0, 0.0]]))[0]
    assert ranges[0] == pytest.approx(1.5 - 0.525)
    assert np.isinf(ranges[1])  # +y: leaves the 2 m grid without a hit: no return (REP 117)
    noisy = Lidar(LidarConfig(beams=4, noise_std=0.01), lidar.occupied, lidar.spec)
    a = noisy.scan(np.array([[0.525, 1.0, 0.0]]), np.random.default_rng(1))
    b = noisy.scan(np.array([[0.525, 1.0, 0.0]]), np.random.default_rng(1))
    assert np.array_equal(a, b) and a[0, 0] != ranges[0]
    far = Lidar(LidarConfig(beams=1, range_max=0.5, noise_std=0.0), lidar.occupied, lidar.spec)
    assert np.isinf(far.scan(np.array([[0.525, 1.0, 0.0]]))[0, 0])


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_footprint_collision_matches_reference(seed):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    occ = rng.random((12, 12)) < 0.1
    centres = rng.uniform(0, 12, size=(6, 2))
    r = float(rng.uniform(0.3, 2.5))
    got = _kernels.footprint_hits(occ, centres, r)
    for c, hit in zip(centres, got, strict=True):
        ref = reference_footprint_hit(occ, c[0], c[1], r)
        if hit != ref:  # only a grazing contact can differ from the sampled reference
            d = [
                max(ix - c[0], 0, c[0] - ix - 1) ** 2 + max(iy - c[1], 0, c[1] - iy - 1) ** 2
                for iy, ix in np.argwhere(occ)
            ]
            assert abs(np.sqrt(min(d, default=np.inf)) - r) < 0.05 or not (r <= c[0] <= 12 - r and r <= c[1] <= 12 - r)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.02, 0.05, 0.1]))
def test_clearance_is_the_exact_distance_to_the_nearest_occupied_square(seed, res):  # type: ignore[no-untyped-def]
    """Clearance was the distance between cell centres less half a cell: up to 0.046 m off at
    0.05 m cells, on clearances of 0.01-0.07 m (an audit found PPO and DWA ranked the other way).
    Now exact within 1 m of a wall, brute force over every occupied square here; farther, within
    a cell; on a rotated grid too."""
    rng = np.random.default_rng(seed)
    occ = rng.random((40, 50)) < rng.uniform(0.002, 0.05)
    yaw = rng.choice([0.0, 0.4])
    grid = GridMap.from_occupancy(occ, res, origin=(1.0, -2.0, yaw))
    world = World(grid, [Obstacle("circle", *grid.cell_to_world([[20, 25]])[0], radius=4 * res)])
    local = rng.uniform(0.0, [50 * res, 40 * res], (400, 2))  # in the grid's frame [m]
    points = local @ np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]]) + (1.0, -2.0)
    rows, cols = np.nonzero(world.true_occupied)
    gap = np.maximum(np.maximum(np.stack([cols, rows], 1)[None] * res - local[:, None], 0.0),
                     local[:, None] - (np.stack([cols, rows], 1)[None] + 1) * res)  # fmt: skip
    exact = np.sqrt((gap**2).sum(-1)).min(1)
    got = world.clearance(points)
    near = exact <= EXACT_CLEARANCE_M
    np.testing.assert_allclose(got[near], exact[near], atol=1e-9)
    assert np.all(np.abs(got - exact) < res)
    assert world.clearance([[-5.0, 0.0]])[0] == 0.0  # off the grid


def test_world_unmapped_obstacles_only_in_the_true_grid():
    known = GridMap(np.zeros((40, 40), np.int8), 0.05)
    world = World(known, [Obstacle("circle", 1.0, 1.0, radius=0.2), Obstacle("box", 0.5, 1.5, width=0.2, height=0.1)])
    assert not known.occupied.any() and world.true_occupied.sum() > 50
    assert world.collides([[1.0, 1.3]], 0.105)[0] and not world.collides([[1.0, 1.45]], 0.105)[0]
    assert world.collides([[0.05, 1.0]], 0.105)[0]  # leaves the grid
    assert world.clearance([[1.0, 1.5]])[0] == pytest.approx(0.3, abs=0.05)
    with pytest.raises(ConfigError, match="kind"):
        Obstacle("triangle", 0, 0)


RAY_ALONG_A_CELL_EDGE = """
import numpy as np
from navlearn.sim import _kernels
occupied = np.zeros((400, 6), bool)
occupied[:, 0] = occupied[:, 5] = occupied[-1] = True  # a corridor 4 cells wide, 400 long: no skipping
free = np.full(occupied.shape, 1.0)
dx = np.cos(-np.pi / 2 - 1e-17) * -1.0  # -6e-17: back along the edge x = 3
print(_kernels._cast(occupied, free, 3.0, 0.5, dx, 1.0, 1000.0, 400, 6))
"""


def test_a_ray_along_a_cell_edge_does_not_creep():
    # cos(pi / 2) is 6e-17, not 0: a ray starting on a cell's edge and going back along it moved
    # 1e-9 cells per pass (about 40 s for one scan on turtlebot3_world at (-2.0, -0.5, 0))
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", RAY_ALONG_A_CELL_EDGE], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout) == pytest.approx(398.5)  # to the far wall, as a ray along x = 3.000001
