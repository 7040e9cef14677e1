"""Movers: the social-force model against values worked by hand from the published equations,
carts and doors, lidar occlusion, collisions with movers and determinism."""

import re
from dataclasses import replace

import numpy as np
import pytest

from navlearn.errors import ConfigError, InputError
from navlearn.maps import GridMap
from navlearn.sim import _social_force
from navlearn.sim.crowds import with_crowd, with_walkers
from navlearn.sim.episode import SimulatedRobot, run_episode
from navlearn.sim.lidar import Lidar, LidarConfig
from navlearn.sim.movers import Cart, Door, Movers, MoverSet, Pedestrian, SocialForceConfig
from navlearn.sim.scenarios import Scenario, load_scenario, random_scenario

NO_WALLS = np.full((1, 1, 2), np.nan)
GRID = np.array([0.0, 0.0, 1.0, 0.0, 0.1, 0.05])
NO_BOXES = np.zeros((0, 5))
ROBOT_FAR = np.array([100.0, 100.0, 0.0, 0.0, 0.1])


def _forces(pos, vel, targets, v0, robot=ROBOT_FAR, notice=-1.0, walls=NO_WALLS, groups=None, boxes=NO_BOXES):
    pos, vel = np.array(pos, float), np.array(vel, float)
    groups = np.full(len(pos), -1) if groups is None else np.array(groups)
    return _social_force.social_forces(
        pos, vel, np.array(v0, float), np.array(targets, float), groups,
        robot, np.full(len(pos), float(notice)), walls, GRID, boxes, SocialForceConfig().params(),
    )  # fmt: skip


def test_head_on_pedestrians_repel_as_moussaid_2009():
    # i at (0, 0) walking +x at 1 m/s toward its goal, j at (2, 0) walking -x: the goal terms
    # vanish (each walks at its desired speed toward its goal). By hand: e_ij = (1, 0), d = 2,
    # D = 2 ((1, 0) - (-1, 0)) + e = (5, 0), t = (1, 0), theta = 0, B = 0.35 * 5 = 1.75,
    # f = -4.5 exp(-2 / 1.75) t = (-1.43508, 0).
    f = _forces([[0, 0], [2, 0]], [[1, 0], [-1, 0]], [[10, 0], [-10, 0]], [1, 1])
    assert f[0] == pytest.approx([-1.43508, 0.0], abs=1e-5)
    assert f[1] == pytest.approx([1.43508, 0.0], abs=1e-5)


def test_offset_pedestrian_turns_the_other_aside():
    # j at (2, 0.5): e = (0.97014, 0.24254), d = 2.06155, D = (4.97014, 0.24254), |D| = 4.97606,
    # t = (0.99881, 0.04874), n = (-0.04874, 0.99881), theta = 0.19622, B = 1.74162,
    # base = -4.5 exp(-d / B) = -1.37766; along = base exp(-(3 B theta)^2) = -0.48153,
    # side = base exp(-(2 B theta)^2) = -0.86350; f = along t + side n = (-0.43892, -0.88595):
    # slowed, and turned right, away from the person on its left.
    f = _forces([[0, 0], [2, 0.5]], [[1, 0], [-1, 0]], [[10, 0], [-10, 0.5]], [1, 1])
    assert f[0] == pytest.approx([-0.43892, -0.88595], abs=1e-4)


def test_wall_repulsion_is_helbing_molnar_exponential():
    # a wall in column 0 of a 0.1 m grid; a pedestrian (at rest at its own goal) at (0.6, 0.55):
    # nearest occupied centre (0.05, 0.55), the wall's surface 0.55 - 0.05 = 0.5 m from the
    # pedestrian's centre, f = U0 / R exp(-0.5 / R) = 50 exp(-2.5) = 4.10425 along +x.
    occ = np.zeros((11, 11), bool)
    occ[:, 0] = True
    movers = Movers(MoverSet((Pedestrian(((0.6, 0.55),)),)), occ, GridMap.from_occupancy(occ, 0.1).spec)
    f = _forces([[0.6, 0.55]], [[0, 0]], [[0.6, 0.55]], [1.0], walls=movers._walls)
    assert f[0] == pytest.approx([4.10425, 0.0], abs=1e-4)


def test_goal_force_relaxes_to_the_desired_speed_over_tau():
    # alone at rest, v0 = 1.2 m/s, tau = 0.5 s: dv/dt = (v0 - v) / tau; semi-implicit Euler at
    # h = 0.025 s for 0.5 s gives v = v0 (1 - (1 - h / tau)^20) = 0.76982 m/s.
    occ = np.zeros((10, 200), bool)
    movers = Movers(
        MoverSet((Pedestrian(((0.5, 0.5), (19.0, 0.5)), speed=1.2),)), occ, GridMap.from_occupancy(occ, 0.1).spec
    )
    for _ in range(5):
        movers.step(0.1, ROBOT_FAR)
    assert movers.vel[0] == pytest.approx([0.76982, 0.0], abs=1e-5)
    for _ in range(50):
        movers.step(0.1, ROBOT_FAR)
    assert np.hypot(*movers.vel[0]) == pytest.approx(1.2, abs=1e-3)


def test_group_members_are_pulled_together_and_the_robot_only_when_reacting():
    pos, vel, targets = [[0, 0], [0, 3]], [[1, 0], [1, 0]], [[10, 0], [10, 3]]
    alone = _forces(pos, vel, targets, [1, 1])
    grouped = _forces(pos, vel, targets, [1, 1], groups=[0, 0])
    # centre of mass 1.5 m away > (2 - 1) / 2: beta_c = 3 toward it
    assert grouped[0] - alone[0] == pytest.approx([0.0, 3.0], abs=1e-9)
    robot = np.array([1.0, 0.0, 0.0, 0.0, 0.1])
    ignoring = _forces([[0, 0]], [[1, 0]], [[10, 0]], [1], robot=robot, notice=-1.0)
    yielding = _forces([[0, 0]], [[1, 0]], [[10, 0]], [1], robot=robot, notice=np.inf)
    # the interaction with a standing agent 1 m ahead (D = 2 (1, 0) + (1, 0), B = 1.05) and the
    # body's potential 0.9 m from its surface: -4.5 exp(-1 / 1.05) - 50 exp(-0.9 / 0.2)
    assert np.allclose(ignoring, 0.0)
    assert yielding[0] == pytest.approx([-4.5 * np.exp(-1 / 1.05) - 50 * np.exp(-4.5), 0.0], abs=1e-9)


def test_late_walkers_react_to_the_robot_only_inside_their_notice_distance():
    robot = np.array([1.0, 0.0, 0.0, 0.0, 0.1])  # 1 m ahead of the walker's centre
    args = ([[0, 0]], [[1, 0]], [[10, 0]], [1])
    yielding = _forces(*args, robot=robot, notice=np.inf)
    assert np.array_equal(_forces(*args, robot=robot, notice=1.2), yielding)
    assert np.array_equal(_forces(*args, robot=robot, notice=0.8), _forces(*args, robot=robot, notice=-1.0))
    assert SocialForceConfig().robot_notice() == np.inf
    assert SocialForceConfig(react_to_robot=False, notice_distance=1.2).robot_notice() == -1.0
    assert SocialForceConfig(notice_distance=1.2).robot_notice() == 1.2
    with pytest.raises(ConfigError, match="notice_distance"):
        SocialForceConfig(notice_distance=0.0)


def test_carts_shuttle_and_doors_slide_open():
    cart = Cart((0.0, 0.0), (2.0, 0.0), speed=0.5, length=1.0, width=0.5)
    assert cart.box(1.0)[:2] == pytest.approx((0.5, 0.0)) and cart.box(6.0)[:2] == pytest.approx((1.0, 0.0))
    door = Door(1.0, 1.0, heading=np.pi / 2, width=0.8, opens_at=2.0, speed=0.4)
    assert door.box(1.0)[:2] == pytest.approx((1.0, 1.0))
    assert door.box(3.0)[:2] == pytest.approx((1.0, 1.4)) and door.box(60.0)[:2] == pytest.approx((1.0, 1.8))
    with pytest.raises(ConfigError, match="Cart: a and b must differ"):
        Cart((1.0, 1.0), (1.0, 1.0))
    with pytest.raises(ConfigError, match="Door.swing"):
        Door(1.0, 1.0, swing=4.0)
    with pytest.raises(ConfigError, match="Pedestrian.speed"):
        Pedestrian(((0.0, 0.0),), speed=-1.0)


def test_hinged_doors_swing_about_their_hinge_and_stop_at_their_angle():
    door = Door(1.0, 1.0, heading=0.0, width=0.8, opens_at=2.0, speed=0.4, swing=np.pi / 2)
    assert door.box(1.0) == pytest.approx((1.0, 1.0, 0.0, 0.4, 0.025))  # closed: as a sliding door
    for t in (2.5, 3.0, 4.0, 60.0):
        x, y, angle, half, _ = door.box(t)
        hinge_end = (x - half * np.cos(angle), y - half * np.sin(angle))
        assert hinge_end == pytest.approx((0.6, 1.0))  # the hinge stays put
    assert door.box(3.0)[2] == pytest.approx(0.4 * 1.0 / 0.8)  # the free end at 0.4 m/s: 0.5 rad/s
    assert door.box(60.0)[:3] == pytest.approx((0.6, 1.4, np.pi / 2))  # open: turned by the swing
    opening_clockwise = Door(1.0, 1.0, width=0.8, opens_at=0.0, speed=0.4, swing=-np.pi / 2)
    assert opening_clockwise.box(60.0)[:3] == pytest.approx((0.6, 0.6, -np.pi / 2))


def test_movers_occlude_the_lidar_and_nothing_changes_without_them():
    occ = np.zeros((100, 100), bool)
    occ[:, -1] = True
    lidar = Lidar(LidarConfig(beams=4, noise_std=0.0, range_max=10.0), occ, GridMap.from_occupancy(occ, 0.05).spec)
    pose = np.array([[1.0, 1.0, 0.0]])
    plain = lidar.scan(pose)
    assert plain[0, 0] == pytest.approx(3.95) and np.array_equal(plain, lidar.scan(pose, None, np.zeros((0, 3))))
    discs = np.array([[3.0, 1.0, 0.25], [3.5, 1.0, 0.25]])  # the nearer one hides the other
    boxes = np.array([[1.0, 2.0, 0.3, 0.5, 0.2]])  # beam 1 (+y) meets its lower face
    ranges = lidar.scan(pose, None, discs, boxes)[0]
    assert ranges[0] == pytest.approx(1.75)
    # the +y ray from (1, 1) enters the box rotated by 0.3 rad at local y = -0.2
    assert ranges[1] == pytest.approx(1.0 - 0.2 / np.cos(0.3), abs=1e-9)
    assert ranges[2] == np.inf and ranges[3] == np.inf


def _corridor(movers: MoverSet) -> Scenario:
    occ = np.zeros((40, 120), bool)
    occ[0], occ[-1] = True, True
    grid = GridMap.from_occupancy(occ, 0.05)
    return Scenario("corridor", grid, (1.0, 1.0, 0.0), (5.0, 1.0), time_limit=10.0, movers=movers)


def test_a_walker_that_ignores_the_robot_collides_with_it():
    walker = Pedestrian(((3.0, 1.0), (0.3, 1.0)), speed=1.0)
    robot = SimulatedRobot(_corridor(MoverSet((walker,), social=SocialForceConfig(react_to_robot=False))))
    for _ in range(40):
        if robot.step([0.0, 0.0]):
            break
    assert robot.collided and robot.mover_collision
    with pytest.raises(InputError, match="a mover overlaps the robot"):
        SimulatedRobot(_corridor(MoverSet((Pedestrian(((1.2, 1.0),)),))))


def test_a_distracted_walker_ignores_the_robot_the_others_give_way():
    walkers = (Pedestrian(((3.0, 1.0), (0.3, 1.0)), speed=1.0, distracted=True),)
    robot = SimulatedRobot(_corridor(MoverSet(walkers)))  # the others would yield: react_to_robot
    for _ in range(40):
        if robot.step([0.0, 0.0]):
            break
    assert robot.collided and robot.mover_collision
    attentive = SimulatedRobot(_corridor(MoverSet((replace(walkers[0], distracted=False),))))
    for _ in range(40):
        assert not attentive.step([0.0, 0.0])
    # per walker in the kernel: the same forces as each alone with its own notice distance
    robot_xy = np.array([1.0, 0.0, 0.0, 0.0, 0.1])
    both = _social_force.social_forces(
        np.array([[0.0, 0.0], [0.0, 5.0]]), np.array([[1.0, 0.0], [1.0, 0.0]]), np.ones(2),
        np.array([[10.0, 0.0], [10.0, 5.0]]), np.full(2, -1), robot_xy, np.array([np.inf, -1.0]),
        NO_WALLS, GRID, NO_BOXES, SocialForceConfig().params(),
    )  # fmt: skip
    alone = _forces([[0, 0], [0, 5]], [[1, 0], [1, 0]], [[10, 0], [10, 5]], [1, 1], robot=robot_xy, notice=np.inf)
    ignoring = _forces([[0, 0], [0, 5]], [[1, 0], [1, 0]], [[10, 0], [10, 5]], [1, 1], robot=robot_xy, notice=-1.0)
    assert np.array_equal(both[0], alone[0]) and np.array_equal(both[1], ignoring[1])


def test_crowds_with_a_distracted_share_are_the_same_people():
    base = load_scenario("static")
    mine = with_walkers(base, 6, np.random.default_rng(5)).movers.pedestrians
    mixed = with_walkers(base, 6, np.random.default_rng(5), distracted=0.3).movers.pedestrians
    assert not any(p.distracted for p in mine) and sum(p.distracted for p in mixed) == 2  # round(0.3 * 6)
    assert [replace(p, distracted=False) for p in mixed] == list(mine)
    office = random_scenario("office", 3)
    crowd = with_crowd(office, 12, np.random.default_rng(3), distracted=1.0).movers.pedestrians
    assert all(p.distracted for p in crowd)
    assert [p.route for p in crowd] == [
        p.route for p in with_crowd(office, 12, np.random.default_rng(3)).movers.pedestrians
    ]
    with pytest.raises(ConfigError, match=r"crowds.distracted must be <= 1.0, got 1.5"):
        with_crowd(office, 4, np.random.default_rng(3), distracted=1.5)


def test_episode_records_people_and_is_deterministic():
    scenario = with_walkers(load_scenario("static"), 3, np.random.default_rng(5))
    assert len(scenario.movers.pedestrians) == 3
    again = with_walkers(load_scenario("static"), 3, np.random.default_rng(5))
    assert again.movers == scenario.movers
    a, b = run_episode(scenario, "dwa", seed=1), run_episode(again, "dwa", seed=1)
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.people, b.people)
    n = len(a.times)
    assert a.people.shape == (n, 3, 3) and a.people_distance.shape == (n,)
    expected = np.hypot(*(a.people[:, :, :2] - a.poses[:, None, :2]).transpose(2, 0, 1)) - a.people[:, :, 2] - 0.105
    assert np.allclose(a.people_distance, expected.min(axis=1))


def test_crowds_have_groups_and_stay_off_the_robot():
    scenario = with_crowd(random_scenario("office", 3), 12, np.random.default_rng(3))
    peds = scenario.movers.pedestrians
    assert len(peds) == 12 and any(p.group >= 0 for p in peds)
    starts = np.array([p.route[0] for p in peds])
    assert np.hypot(*(starts - scenario.start[:2]).T).min() >= 1.0


def _doorway(opens_at: float, swing: float = 0.0) -> Scenario:
    """A 6 x 1.5 m room split by a wall at x = 3 m with a 0.7 m doorway, shut by a sliding door
    (or, with `swing`, a hinged one)."""
    occ = np.zeros((30, 120), bool)
    occ[0], occ[-1], occ[:, 0], occ[:, -1], occ[:, 60] = True, True, True, True, True
    occ[8:22, 60] = False
    door = Door(3.025, 0.75, heading=np.pi / 2, width=0.7, thickness=0.05, opens_at=opens_at, speed=0.35, swing=swing)
    grid = GridMap.from_occupancy(occ, 0.05)
    return Scenario("door", grid, (1.0, 0.75, 0.0), (5.0, 0.75), time_limit=40.0, movers=MoverSet(doors=(door,)))


def test_the_robot_passes_a_door_once_it_opens_and_waits_at_a_shut_one():
    opened = run_episode(_doorway(4.0), "dwa", seed=0)
    assert opened.outcome == "success" and opened.times[-1] > 4.0
    shut = run_episode(_doorway(1000.0), "dwa", seed=0)
    assert shut.outcome == "timeout" and shut.poses[:, 0].max() < 3.0 and not shut.mover_collision
    swung = run_episode(_doorway(4.0, swing=-np.pi / 2), "dwa", seed=0)  # swings away from the robot
    assert swung.outcome == "success" and swung.times[-1] > 4.0 and not swung.mover_collision


def test_a_route_through_a_wall_is_refused_naming_its_leg(tmp_path):
    """A route or a cart's way across a wall was accepted, the person pressing against the wall
    for the whole run. Here a 4 m x 4 m room at 0.1 m with a wall along y = 2 m from x = 0 to 3 m."""
    from navlearn.maps import GridMap
    from navlearn.maps.io import write_map_server

    data = np.zeros((40, 40), np.int8)
    data[20, :30] = 100
    write_map_server(GridMap(data, 0.1), tmp_path / "room.yaml")
    head = "map: room.yaml\nstart: [3.5, 0.5, 0.0]\ngoal: [3.5, 3.5]\nmovers:\n"
    for body, message in (
        (
            "  pedestrians: [{route: [[1, 1], [1, 3]]}]\n",
            "movers.pedestrians[0]: the route from (1, 1) to (1, 3) runs through a wall",
        ),
        ("  carts: [{a: [2, 1], b: [2, 3]}]\n", "movers.carts[0]: the way from (2, 1) to (2, 3) runs through a wall"),
        (  # the loop's closing leg, from the last point back to the first
            "  pedestrians: [{route: [[1, 1], [3.5, 1], [3.5, 3], [1, 3]]}]\n",
            "movers.pedestrians[0]: the route from (1, 3) to (1, 1) runs through a wall",
        ),
    ):
        (tmp_path / "s.yaml").write_text(head + body)
        with pytest.raises(ConfigError, match=re.escape(message)):
            load_scenario(tmp_path / "s.yaml")
    (tmp_path / "s.yaml").write_text(head + "  pedestrians: [{route: [[1, 1], [3.5, 1], [3.5, 3], [3.2, 1]]}]\n")
    assert len(load_scenario(tmp_path / "s.yaml").movers.pedestrians) == 1  # around the wall's end


def test_scenario_files_declare_movers(tmp_path):
    text = (
        "map: office_open\nstart: [5.675, 8.925, -0.1974]\ngoal: [3.325, 6.725]\n"
        "movers:\n  pedestrians: [{route: [[2, 2], [4, 2]], speed: 1.0, group: 0, distracted: true}]\n"
        "  carts: [{a: [1, 1], b: [3, 1]}]\n  doors: [{x: 6, y: 6, opens_at: 2.0}]\n"
        "  social: {react_to_robot: false}\n"
    )
    (tmp_path / "s.yaml").write_text(text)
    movers = load_scenario(tmp_path / "s.yaml").movers
    assert movers.pedestrians[0].route == ((2, 2), (4, 2)) and movers.pedestrians[0].group == 0
    assert movers.pedestrians[0].distracted is True
    assert movers.carts[0].b == (3, 1) and movers.doors[0].opens_at == 2.0 and not movers.social.react_to_robot
    (tmp_path / "bad.yaml").write_text(text.replace("speed: 1.0", "pace: 1.0"))
    with pytest.raises(
        ConfigError, match=r"bad.yaml: movers.pedestrians\[0\]: Pedestrian: unknown field\(s\) \['pace'\]"
    ):
        load_scenario(tmp_path / "bad.yaml")
    (tmp_path / "bad.yaml").write_text(text.replace("distracted: true", "distracted: maybe"))
    with pytest.raises(ConfigError, match="Pedestrian.distracted must be true or false, got 'maybe'"):
        load_scenario(tmp_path / "bad.yaml")
    (tmp_path / "bad.yaml").write_text(
        text.replace(
            "pedestrians: [{route: [[2, 2], [4, 2]], speed: 1.0, group: 0, distracted: true}]", "pedestrians: 3"
        )
    )
    with pytest.raises(ConfigError, match=r"bad.yaml: movers.pedestrians must be a list of mappings$"):  # was
        load_scenario(tmp_path / "bad.yaml")  # "movers.social: movers.pedestrians must be ..."
    for wrong, message in (  # each names the mover; they were Python's words ("__init__() missing 1 required")
        ("route: [[2, 2], [4, 2]], ", r"movers.pedestrians\[0\]: Pedestrian: missing field\(s\) \['route'\]"),
        ("route: [[2, 2], [4, 2]]", r"movers.pedestrians\[0\]: Pedestrian.route must be a point \[x, y\], got 2"),
        ("a: [1, 1], ", r"movers.carts\[0\]: Cart: missing field\(s\) \['a'\]"),
    ):
        replacement = "route: [2, 2]" if wrong == "route: [[2, 2], [4, 2]]" else ""
        (tmp_path / "bad.yaml").write_text(text.replace(wrong, replacement, 1))
        with pytest.raises(ConfigError, match=message):
            load_scenario(tmp_path / "bad.yaml")
