import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWAConfig, DWAPlanner
from navlearn.control.dwa import _kernels as dwa_kernels
from navlearn.control.dwa.window import candidate_lattice, dynamic_window
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.errors import ConfigError, InputError
from tests.reference.sim_reference import reference_clearance

ANGLES = np.arange(360) * np.pi / 180


def _planner() -> DWAPlanner:
    p = DWAPlanner()
    p.set_plan(np.stack([np.linspace(0, 4, 81), np.zeros(81)], axis=1))
    return p


def _wall_scan(x_wall: float) -> Scan:
    """Ranges from the origin facing +x to a wall x = x_wall (beams facing away: no return)."""
    c = np.cos(ANGLES)
    r = np.where(c > 1e-6, x_wall / np.maximum(c, 1e-6), np.inf)
    return Scan(np.where(r <= 3.5, r, np.inf), ANGLES)


def test_lattice_is_fixed_order_and_inside_the_window():
    prof = TURTLEBOT3_BURGER
    window = dynamic_window(prof, np.array([0.1, 0.5]))
    assert window == pytest.approx((0.0, 0.22, 0.18, 0.82))
    cmds = candidate_lattice(window, 7, 9)
    assert cmds.shape == (63, 2)
    assert (
        np.allclose(cmds[0], [0.0, 0.18]) and np.allclose(cmds[8], [0.0, 0.82]) and np.allclose(cmds[62], [0.22, 0.82])
    )
    assert (np.diff(cmds[:9, 1]) > 0).all() and (np.diff(cmds[::9, 0]) > 0).all()


def test_cycle_exposes_the_objects_the_learned_selector_uses():
    p = _planner()
    cycle = p.cycle(RobotState(np.zeros(3), np.array([0.1, 0.0])), Scan(np.full(360, np.inf), ANGLES))
    assert cycle.commands.shape == (63, 2) and cycle.trajectories.shape == (63, 17, 3)
    assert cycle.raw.shape == (63, 6) and cycle.normalised.shape == (63, 6) and cycle.valid.shape == (63,)
    minmax = cycle.normalised[:, list(cycle.observed)]  # the paper's four critics, min-max normalised
    assert cycle.observed == (0, 1, 2, 3) and cycle.valid.all() and minmax.min() >= 0 and minmax.max() <= 1
    assert np.array_equal(cycle.normalised[:, 4:], cycle.raw[:, 4:])  # the smoothness terms: raw
    assert np.array_equal(cycle.score, cycle.total)  # weight 0 in the DWA
    assert cycle.mode == "select" and cycle.command[0] == pytest.approx(0.22) and abs(cycle.command[1]) < 0.2


def test_within_the_margin_moves_that_do_not_get_closer_stay_valid():
    p = _planner()
    cycle = p.cycle(RobotState(np.zeros(3), np.zeros(2)), _wall_scan(0.115))  # clearance 0.01 < margin 0.02
    assert cycle.valid[4] and not cycle.valid[6 * 9 + 4]


def test_candidates_into_a_wall_are_invalid_and_turning_remains():
    p = _planner()
    cycle = p.cycle(RobotState(np.zeros(3), np.array([0.2, 0.0])), _wall_scan(0.3))
    fast_straight = 6 * 9 + 4  # v = 0.22, w = 0
    assert not cycle.valid[fast_straight]
    assert cycle.valid[4]  # v = 0: turning in place keeps the clearance
    assert cycle.index >= 0 and cycle.valid[cycle.index]


def test_recovery_when_nothing_is_valid_and_goal_mode():
    p = _planner()
    # the wall 0.10 m away touches the 0.105 m footprint: no candidate is valid
    cycle = p.cycle(RobotState(np.array([0.0, 0.0, np.pi / 2]), np.zeros(2)), _wall_scan(0.10))
    assert not cycle.valid.any() and cycle.mode == "recovery"
    assert cycle.command[0] == 0.0 and cycle.command[1] < 0  # turns toward the path (+x) clockwise
    done = p.cycle(RobotState(np.array([3.9, 0.0, 0.0]), np.zeros(2)), Scan(np.full(360, np.inf), ANGLES))
    assert done.mode == "goal" and np.all(done.command == 0)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -1.0, 0.05, 0.2, 1.0, 3.0]), min_size=360, max_size=360),
    st.floats(-3, 3),
    st.floats(-0.5, 0.5),
    st.floats(-5, 5),
)
def test_never_nan_or_outside_limits_for_any_scan(ranges, theta, v, w):  # type: ignore[no-untyped-def]
    p = _planner()
    cmd = p.compute(RobotState(np.array([1.0, 0.1, theta]), np.array([v, w])), Scan(np.array(ranges), ANGLES))
    assert np.isfinite([cmd.v, cmd.w]).all()
    assert TURTLEBOT3_BURGER.v_min <= cmd.v <= TURTLEBOT3_BURGER.v_max
    assert abs(cmd.w) <= TURTLEBOT3_BURGER.w_max


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(0, 40))
def test_clearance_kernel_matches_brute_force(seed, m):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    points = rng.uniform(-2, 2, size=(5, 7, 3))
    obstacles = rng.uniform(-2, 2, size=(m, 2))
    centre = rng.uniform(-1, 1, size=2)
    got = dwa_kernels.min_clearance(points, centre, obstacles, 1.3)
    assert np.allclose(got, reference_clearance(points, obstacles, 1.3).min(axis=1))


def test_bad_input():
    with pytest.raises(ConfigError, match="n_v"):
        DWAConfig(n_v=0)
    with pytest.raises(InputError, match="set_plan"):
        DWAPlanner().cycle(RobotState(np.zeros(3), np.zeros(2)), Scan(np.full(360, np.inf), ANGLES))
    with pytest.raises(InputError, match="path"):
        DWAPlanner().set_plan(np.array([[0.0, np.nan]]))


STATE0 = RobotState(np.zeros(3), np.zeros(2))


@pytest.mark.parametrize(
    ("state", "scan", "message"),
    [
        (STATE0, Scan(np.full(360, 0.3), np.zeros(10)), r"one angle per range, got \(360,\) ranges and \(10,\) angles"),
        (STATE0, Scan(np.full((360, 1), 0.3), np.zeros(360)), r"got \(360, 1\) ranges"),
        (STATE0, Scan(np.full(4, 0.3), np.array([0.0, np.nan, 1.0, 2.0])), "beam angles must be finite"),
        (STATE0, Scan(np.zeros(0), np.zeros(0)), "at least one beam"),
        (RobotState(np.zeros(2), np.zeros(0)), Scan(np.full(4, 0.3), np.zeros(4)), r"got \(2,\) and \(0,\)"),
    ],
)
def test_the_dwa_refuses_scans_and_states_its_kernels_would_misread(state, scan, message):  # type: ignore[no-untyped-def]
    planner = DWAPlanner()
    planner.set_plan(np.array([[0.0, 0.0], [1.0, 0.0]]))
    with pytest.raises(InputError, match=message):
        planner.compute(state, scan)


def test_the_dwa_refuses_goals_and_movers_of_the_wrong_shape():
    planner = DWAPlanner()
    with pytest.raises(InputError, match="goal must be two finite numbers"):
        planner.set_plan(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([1.0, 0.0, 0.0]))
    with pytest.raises(InputError, match=r"movers must be finite \(M, 5\) rows .* got shape \(3,\)"):
        planner.set_movers(np.zeros(3))


def test_a_goal_tolerance_beyond_barn_s_metre_is_refused():
    from navlearn.control.dwa.planner import MAX_GOAL_TOLERANCE

    assert DWAConfig(goal_tolerance=MAX_GOAL_TOLERANCE).goal_tolerance == 1.0
    with pytest.raises(ConfigError, match="goal_tolerance"):
        DWAConfig(goal_tolerance=15.0)  # meant as cm: every run a success at its start


@pytest.mark.parametrize(("field", "value"), [("radius", 120.0), ("v_max", 22.0), ("w_max", 160.0)])
def test_robot_profiles_beyond_any_indoor_robot_are_refused(field: str, value: float) -> None:
    from navlearn.control.kinematics import RobotProfile

    with pytest.raises(ConfigError, match=f"RobotProfile.{field}"):
        RobotProfile(**{field: value})  # mm, cm/s or deg/s for m, m/s or rad/s


def test_the_distance_left_falls_by_what_the_robot_advances_along_the_path():
    """It was measured to the tracked path point itself: driving past a point (0.05 m apart)
    read as moving away until the next was tracked, so the env's per-step progress reward had
    the wrong sign on 40 % of forward steps (a Gymnasium review's finding)."""
    planner = _planner()  # a straight path (0, 0) -> (4, 0), points 0.05 m apart
    scan = _wall_scan(10.0)
    left = []
    for x in np.arange(0.0, 1.0, 0.013):
        pose = np.array([x, 0.02, 0.0])
        planner.compute(RobotState(pose, np.array([0.1, 0.0])), scan)  # tracks the path index as a cycle does
        left.append(planner.remaining_distance(pose[:2]))
    assert np.allclose(np.diff(left), -0.013, atol=1e-9)  # every step: exactly the advance
    assert left[0] == pytest.approx(4.0 + 0.02)  # and the lateral offset
