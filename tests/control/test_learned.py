"""The learned DWA: observation layout, soft validity mask, shield, numpy deployment, planner,
model files and their errors."""

import contextlib
from pathlib import Path

import numpy as np
import pytest
import torch

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWAConfig, DWAPlanner
from navlearn.control.learned.features import (
    CONTEXT_NAMES,
    build_observation,
    candidate_names,
    feature_index,
    observation_size,
    validity_of,
)
from navlearn.control.learned.model import SelectorConfig, SelectorMLP, load_model, save_model
from navlearn.control.learned.selector import LearnedDWAPlanner, NumpySelector, shield
from navlearn.control.learned.teacher import teacher_config, teacher_index
from navlearn.errors import ConfigError, InputError

ANGLES = np.arange(360) * np.pi / 180


def _wall_scan(x_wall: float) -> Scan:
    """Ranges from a robot facing +x to a wall at distance x_wall ahead."""
    c = np.cos(ANGLES)
    r = np.where(c > 1e-6, x_wall / np.maximum(c, 1e-6), np.inf)
    return Scan(np.where(r <= 3.5, r, np.inf), ANGLES)


def _cycle(x_wall: float = 0.4, velocity=(0.1, 0.3)):
    planner = DWAPlanner()
    planner.set_plan(np.stack([np.linspace(0, 4, 81), np.linspace(0, 1, 81)], axis=1))
    state = RobotState(np.array([0.0, 0.0, 0.2]), np.array(velocity))
    scan = _wall_scan(x_wall)
    return planner, planner.evaluate(state, scan), state, scan


def _model(seed: int = 0, hidden=(16,), beta: float = -10.0) -> SelectorMLP:
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    d = observation_size(63)
    return SelectorMLP(SelectorConfig(hidden=hidden, beta=beta), rng.normal(size=d), rng.uniform(0.5, 2, size=d))


def test_observation_layout_names_every_index():
    planner, cycle, state, scan = _cycle()
    obs = build_observation(cycle, state, planner.goal, scan)
    assert obs.shape == (511,) and obs.dtype == np.float32
    positions = {feature_index(n) for n in CONTEXT_NAMES} | {
        feature_index(n, i) for i in range(63) for n in candidate_names()
    }
    assert positions == set(range(511))
    goal = planner.goal  # (4, 1) seen from (0, 0, 0.2)
    c, s = np.cos(0.2), np.sin(0.2)
    expected = {
        "dx_g": c * goal[0] + s * goal[1],
        "dy_g": -s * goal[0] + c * goal[1],
        "v": 0.1,
        "w": 0.3,
        "d_g": np.hypot(*goal),
        "d_min": 0.4,
    }
    expected["dtheta_g"] = np.arctan2(expected["dy_g"], expected["dx_g"])
    for name, value in expected.items():
        assert obs[feature_index(name)] == pytest.approx(value, abs=1e-5), name
    columns = {"v": cycle.commands[:, 0], "w": cycle.commands[:, 1], "c_total": cycle.total, "m": cycle.valid}
    columns |= {n: cycle.normalised[:, j] for j, n in enumerate(("c_obs", "c_goal", "c_speed", "c_path"))}
    for name, values in columns.items():
        for i in (0, 17, 62):
            assert obs[feature_index(name, i)] == pytest.approx(float(values[i]), abs=1e-6), (name, i)
    assert np.array_equal(validity_of(obs), cycle.valid.astype(np.float32))
    assert 0 < cycle.valid.sum() < 63  # the wall makes some candidates invalid: the test sees both


def test_soft_mask_adjusts_only_invalid_logits_by_beta():
    model = _model(beta=-7.5)
    planner, cycle, state, scan = _cycle()
    obs = torch.from_numpy(build_observation(cycle, state, planner.goal, scan))[None]
    z, zt = model.logits(obs)[0], model(obs)[0]
    valid = torch.from_numpy(cycle.valid)
    assert torch.allclose(zt[valid], z[valid])
    assert torch.allclose(zt[~valid], z[~valid] - 7.5)
    with pytest.raises(ConfigError, match="beta"):
        SelectorConfig(beta=0.0)
    with pytest.raises(ConfigError, match="hidden"):
        SelectorConfig(hidden=(0,))


def test_shield_takes_the_best_valid_candidate_or_recovers():
    valid = np.array([False, True, True, False])
    assert shield(np.array([0.0, 1.0, 3.0, -1.0]), valid) == (2, False)
    assert shield(np.array([9.0, 1.0, 3.0, 5.0]), valid) == (2, True)
    assert shield(np.array([9.0, 4.0, 3.0, 5.0]), valid) == (1, True)
    assert shield(np.array([9.0, 4.0, 3.0, 5.0]), np.zeros(4, bool)) == (-1, False)


def test_numpy_selector_matches_torch():
    model = _model(seed=3, hidden=(32, 16))
    selector = NumpySelector.from_model(model)
    rng = np.random.default_rng(1)
    for _ in range(5):
        obs = rng.normal(size=511).astype(np.float32)
        obs[7 + 7 :: 8] = rng.integers(0, 2, 63)
        with torch.no_grad():
            expected = model(torch.from_numpy(obs)[None])[0].numpy()
        assert np.allclose(selector.adjusted(obs), expected, atol=1e-4)


def test_rows_of_observations_give_exactly_each_rows_logits():
    selector = NumpySelector.from_model(_model(seed=4, hidden=(64, 32)))
    rng = np.random.default_rng(2)
    for n in (1, 2, 7, 16):
        obs = rng.normal(size=(n, 511)).astype(np.float32)
        obs[:, 7 + 7 :: 8] = rng.integers(0, 2, (n, 63))
        assert np.array_equal(selector.adjusted_rows(obs), np.stack([selector.adjusted(o) for o in obs]))
    with pytest.raises(InputError, match=r"shape \(N, 511\)"):
        selector.adjusted_rows(np.zeros(511, np.float32))
    bad = np.zeros((2, 511), np.float32)
    bad[1, 3] = np.inf
    with pytest.raises(InputError, match="NaN or infinite"):
        selector.adjusted_rows(bad)


def test_bad_observations_raise_input_error():
    selector = NumpySelector.from_model(_model())
    obs = np.zeros(511, np.float32)
    obs[20] = np.nan
    with pytest.raises(InputError, match="NaN"):
        selector.adjusted(obs)
    with pytest.raises(InputError, match="shape"):
        selector.adjusted(np.zeros(510, np.float32))


def test_nan_ranges_in_a_scan_are_no_return_and_give_a_finite_observation():
    planner, _, state, scan = _cycle()
    ranges = scan.ranges.copy()
    ranges[::3] = np.nan
    noisy = Scan(ranges, scan.angles)
    cycle = planner.evaluate(state, noisy)
    obs = build_observation(cycle, state, planner.goal, noisy)
    assert np.isfinite(obs).all()
    learned = LearnedDWAPlanner(NumpySelector.from_model(_model()))
    learned.set_plan(planner.path, planner.goal)
    command = learned.compute(state, noisy)
    assert np.isfinite([command.v, command.w]).all()


def _adversarial_selector() -> NumpySelector:
    """A network that always scores the invalid candidates highest (beyond |beta|), then the
    fast ones toward the goal."""
    d = observation_size(63)
    w = np.zeros((d, 63), np.float32)
    for i in range(63):
        w[7 + 8 * i + 7, i] = -100.0  # valid (m = 1) -> -100
        w[7 + 8 * i, i] = 10.0  # + 10 v_i
        w[7 + 8 * i + 3, i] = -10.0  # - 10 c_goal
    return NumpySelector([w], [np.zeros(63, np.float32)], beta=-10.0)


def test_planner_never_executes_an_invalid_candidate_and_counts_the_shield():
    planner = LearnedDWAPlanner(_adversarial_selector())
    planner.set_plan(np.stack([np.linspace(0, 4, 81), np.zeros(81)], axis=1))
    state = RobotState(np.zeros(3), np.array([0.2, 0.0]))
    cycle = planner.cycle(state, _wall_scan(0.35))
    assert 0 < cycle.valid.sum() < 63
    assert cycle.mode == "select" and cycle.valid[cycle.index]
    assert cycle.shielded


def test_selector_must_match_the_lattice():
    with pytest.raises(ConfigError, match="candidates"):
        LearnedDWAPlanner(NumpySelector([np.zeros((511, 10), np.float32)], [np.zeros(10, np.float32)], -1.0))


def test_teacher_without_smoothness_is_the_dwa_and_prefers_small_changes_with_it():
    planner, cycle, state, _ = _cycle(x_wall=3.0, velocity=(0.0, 0.0))
    dwa = int(np.argmin(np.where(cycle.valid, cycle.total, np.inf)))
    assert teacher_index(cycle, DWAConfig().weights) == dwa
    weights = teacher_config(settings={"smooth_v": {"weight": 3.0}, "smooth_w": {"weight": 1.0}}).weights
    smooth = teacher_index(cycle, weights)
    assert abs(cycle.commands[smooth, 0]) < abs(cycle.commands[dwa, 0])  # ramps up from rest


def test_model_file_round_trip_and_errors(tmp_path: Path):
    model = _model(seed=5)
    path = save_model(tmp_path / "m.pt", model, {"note": "test"})
    loaded, card = load_model(path)
    assert card == {"note": "test"} and loaded.config == model.config
    x = torch.randn(3, 511)
    with torch.no_grad():
        assert torch.allclose(loaded(x), model(x))
    with pytest.raises(InputError, match="no such"):
        load_model(tmp_path / "missing.pt")
    (tmp_path / "corrupt.pt").write_bytes(path.read_bytes()[:200])
    with pytest.raises(InputError, match="cannot read"):
        load_model(tmp_path / "corrupt.pt")
    torch.save({"format": "other"}, tmp_path / "foreign.pt")
    with pytest.raises(InputError, match="not a learned-DWA model"):
        load_model(tmp_path / "foreign.pt")
    payload = torch.load(path, weights_only=True)
    payload["config"]["hidden"] = [8]
    torch.save(payload, tmp_path / "mismatch.pt")
    with pytest.raises(InputError, match="do not match"):
        load_model(tmp_path / "mismatch.pt")


def test_a_model_file_loads_from_its_cached_numpy_weights_exactly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("NAVLEARN_CACHE_DIR", str(tmp_path / "cache"))
    path = save_model(tmp_path / "m.pt", _model(seed=6), {})
    first = NumpySelector.load(path)
    assert len(list((tmp_path / "cache" / "selectors").glob("*.npz"))) == 1
    monkeypatch.setattr("navlearn.control.learned.model.load_model", None)  # a second load must not need torch
    second = NumpySelector.load(path)
    for a, b in zip(first.weights + first.biases, second.weights + second.biases, strict=True):
        assert a.dtype == b.dtype == np.float32 and np.array_equal(a, b)
    assert second.beta == first.beta
    save_model(path, _model(seed=7), {})  # another file's contents: another cache entry
    monkeypatch.undo()
    monkeypatch.setenv("NAVLEARN_CACHE_DIR", str(tmp_path / "cache"))
    assert not np.array_equal(NumpySelector.load(path).weights[0], first.weights[0])
    for cached in (tmp_path / "cache" / "selectors").glob("*.npz"):  # damaged entries are made again
        cached.write_bytes(cached.read_bytes()[:100])
    again = NumpySelector.load(path)
    assert np.array_equal(again.weights[0], NumpySelector.load(path).weights[0])
    sizes = sorted(len(f.read_bytes()) for f in (tmp_path / "cache" / "selectors").glob("*.npz"))
    assert sizes[0] == 100 and sizes[1] > 100  # this file's entry written anew, the other's left


def test_an_empty_or_unwritable_cache_is_no_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    import navlearn.cache

    monkeypatch.setenv("NAVLEARN_CACHE_DIR", str(tmp_path / "cache"))
    path = save_model(tmp_path / "m.pt", _model(seed=6), {})
    expected = NumpySelector.load(path).weights[0]
    (entry,) = (tmp_path / "cache" / "selectors").glob("*.npz")
    entry.write_bytes(b"")  # a crash between create and write: np.load raises EOFError
    assert np.array_equal(NumpySelector.load(path).weights[0], expected)
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    monkeypatch.setenv("NAVLEARN_CACHE_DIR", str(blocker))  # cannot be made: a private folder per process
    monkeypatch.setattr(navlearn.cache, "_private", {})
    for _ in range(3):
        assert np.array_equal(NumpySelector.load(path).weights[0], expected)
    assert len(navlearn.cache._private) == 1
    private = navlearn.cache._private["selectors"]
    assert len(list(private.glob("*.npz"))) == 1  # reused within the process, not one folder per load
    monkeypatch.setattr("navlearn.control.learned.selector.atomic_path", _failing_write)
    monkeypatch.setattr(navlearn.cache, "_private", {})
    assert np.array_equal(NumpySelector.load(path).weights[0], expected)  # a failed cache write: still loads


@contextlib.contextmanager
def _failing_write(path: Path, suffix: str = ""):  # type: ignore[no-untyped-def]
    raise OSError(28, "No space left on device")
    yield path


@pytest.mark.parametrize("name", ["bc", "ppo"])
def test_shipped_models_load_carry_a_card_and_drive_an_episode(name: str):
    from navlearn.control.kinematics import TURTLEBOT3_BURGER
    from navlearn.control.learned.selector import shipped_model_path
    from navlearn.registry import make_local_planner
    from navlearn.sim.episode import run_episode
    from navlearn.sim.scenarios import load_scenario

    path = shipped_model_path(name)
    assert path.stat().st_size < 1_000_000
    model, card = load_model(path)
    assert {"method", "command", "config", "data", "metrics"} <= set(card)
    assert card["command"].startswith(f"navlearn train {name}") and model.config.n_candidates == 63
    planner = make_local_planner(name, TURTLEBOT3_BURGER)
    assert isinstance(planner, LearnedDWAPlanner)
    record = run_episode(load_scenario("static"), name, seed=0)
    assert record.outcome == "success" and set(record.modes) == {"select"}
    with pytest.raises(ConfigError, match="unknown shipped"):
        shipped_model_path("dagger")


def test_an_adversarial_network_behind_the_shield_never_collides(monkeypatch: pytest.MonkeyPatch):
    """A network that always prefers invalid candidates drives the obstacle scenario: the shield
    acts, the record counts it, and the robot never collides."""
    from navlearn.sim import episode
    from navlearn.sim.scenarios import load_scenario

    record = episode.run_episode(load_scenario("obstacle"), LearnedDWAPlanner(_adversarial_selector()), seed=0)
    assert record.outcome != "collision" and record.shield_acts > 10
    assert episode.run_episode(load_scenario("static"), "dwa", seed=0).shield_acts == 0
