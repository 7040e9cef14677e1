"""The learned DWA's `motion` observation (issue 14 item 5): per candidate, the predicted closest
approach to the movers and its time; its training among people (BC data, the env's reward)."""

import json

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from navlearn.cli.main import main
from navlearn.control.dwa import DWAConfig, DWAPlanner
from navlearn.control.dwa.critics import closest_approach, dynamic_cost
from navlearn.control.dwa.planner import DWA_CRITICS, MOTION_CRITICS, OBSERVATION_VARIANTS
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.control.learned.features import observation_size
from navlearn.errors import ConfigError
from navlearn.navigation import NavigatorConfig
from navlearn.registry import make_local_planner
from navlearn.sim.crowds import with_walkers
from navlearn.sim.env import DWASelectEnv, RewardConfig
from navlearn.sim.episode import PERSONAL_SPACE, EpisodeConfig, run_episode
from navlearn.sim.scenarios import load_scenario
from navlearn.train.bc import DataConfig, collect_split
from navlearn.train.ppo import PPOConfig

MOTION = DWAConfig(critics=MOTION_CRITICS)


def test_closest_approach_of_a_head_on_mover_and_without_movers():
    times = 0.1 * np.arange(1, 11)
    straight = np.zeros((1, 10, 3))
    straight[0, :, 0] = times  # 1 m/s along x
    mover = np.array([[2.0, 0.0, -1.0, 0.0, 0.2]])  # from 2 m ahead toward the robot at 1 m/s
    distance, when = closest_approach(straight, times, mover, 0.1, 3.0)
    gaps = np.abs(times - (2.0 - times)) - 0.1 - 0.2
    assert distance[0] == pytest.approx(gaps.min()) and when[0] == pytest.approx(times[np.argmin(gaps)])
    distance, when = closest_approach(straight, times, np.zeros((0, 5)), 0.1, 3.0)
    assert distance[0] == 3.0 and when[0] == pytest.approx(1.0)  # nobody: the cap at the horizon


def test_the_dynamic_critic_is_one_over_the_capped_closest_approach():
    rng = np.random.default_rng(0)
    traj, times = rng.uniform(-2, 2, (5, 8, 3)), 0.1 * np.arange(1, 9)
    movers = np.column_stack([rng.uniform(-2, 2, (3, 2)), rng.uniform(-1, 1, (3, 2)), np.full(3, 0.25)])
    centres = movers[None, None, :, :2] + movers[None, None, :, 2:4] * times[None, :, None, None]
    gaps = np.linalg.norm(traj[:, :, None, :2] - centres, axis=-1) - 0.105 - 0.25
    clearance = np.minimum(gaps.min(axis=(1, 2)), 1.5)
    limits = np.array([0.0, 0.22, 2.84, 2.5, 3.2, 0.1, 0.105])
    cost = dynamic_cost(None, traj, times, None, None, None, None, movers, limits, np.array([1.5]))
    assert cost == pytest.approx(1.0 / (np.maximum(clearance, 0.0) + 0.05))


def test_the_motion_observation_reads_the_features_raw_and_keeps_the_paper_layout_apart():
    assert OBSERVATION_VARIANTS == {"paper": DWA_CRITICS, "motion": MOTION_CRITICS}
    paper, motion = DWAPlanner(TURTLEBOT3_BURGER), DWAPlanner(TURTLEBOT3_BURGER, MOTION)
    assert observation_size(63, len(paper.observed)) == 511
    assert observation_size(63, len(motion.observed)) == 7 + 63 * 11 == 700
    names = [MOTION.table[i].feature for i in motion.observed]
    assert names == ["c_obs", "c_goal", "c_speed", "c_path", "c_dyn", "d_mover", "t_mover"]
    assert MOTION.weights[[MOTION.critics.index(c) for c in ("mover_distance", "mover_time")]].tolist() == [0, 0]


def test_without_movers_the_motion_dwa_drives_as_the_dwa(capsys):  # type: ignore[no-untyped-def]
    runs = {}
    for variant in ("paper", "motion"):
        assert main(["simulate", "--scenario", "obstacle", "--dwa-config", variant, "--json"]) == 0
        runs[variant] = json.loads(capsys.readouterr().out)
    assert runs["paper"] == runs["motion"]  # the features weigh 0, the dynamic critic is flat without movers


def test_bc_episodes_among_walkers_observe_them():
    data = DataConfig(
        episodes={"train": 1, "val": 1, "meta": 1}, max_length=6.0, walkers=(4, 4), movers="oracle", dwa=MOTION
    )
    arrays = collect_split(data, "train")
    obs = arrays["obs"]
    assert obs.shape[1] == 700 and len(obs) == len(arrays["label"]) > 10
    per = obs[:, 7:].reshape(len(obs), 63, 11)
    d_mover, t_mover = per[:, :, 9], per[:, :, 10]
    assert (d_mover < 3.0).any() and np.all(d_mover <= 3.0) and np.all((t_mover > 0) & (t_mover <= MOTION.horizon))
    with pytest.raises(ConfigError, match="DataConfig.walkers"):
        DataConfig(walkers=(5, 2))
    with pytest.raises(ConfigError, match="movers"):
        DataConfig(movers="radar")
    for bad in (lambda: DataConfig(distracted=1.5), lambda: PPOConfig(distracted=-0.1)):
        with pytest.raises(ConfigError, match="distracted"):
            bad()
    with pytest.raises(ConfigError, match="DWASelectEnv.distracted"):
        DWASelectEnv(walkers=(2, 2), distracted=2.0)


def test_the_env_among_walkers_penalises_intrusion_and_passes_check_env():
    kwargs = dict(walkers=(6, 6), movers="oracle", dwa=MOTION, n_obstacles=0)
    check_env(DWASelectEnv(**kwargs), skip_render_check=True)  # type: ignore[arg-type]
    returns, inside = {}, 0
    for weight in (0.0, 10.0):
        env = DWASelectEnv(**kwargs, reward=RewardConfig(intrusion=weight))  # type: ignore[arg-type]
        obs, info = env.reset(seed=0)
        rewards, inside = [], 0
        for _ in range(100):
            assert env.sim is not None and env.cycle is not None
            action = int(np.argmin(np.where(env.cycle.valid, env.cycle.score, np.inf)))  # the DWA's, in both runs
            obs, reward, terminated, truncated, info = env.step(np.int64(action))
            rewards.append(reward)
            inside += env.sim.robot.people_distance() < PERSONAL_SPACE
            if terminated or truncated:
                break
        returns[weight] = np.array(rewards)
    assert inside > 0
    assert returns[0.0].sum() - returns[10.0].sum() == pytest.approx(10.0 * 0.1 * inside)


def test_the_shipped_crowd_models_read_the_motion_observation_among_walkers():
    tuned = DWAConfig(critic_settings={"speed": {"weight": 0.3}})
    for name in ("bc_crowd", "ppo_crowd"):
        planner = make_local_planner(name, TURTLEBOT3_BURGER, tuned, None)
        assert planner.selector.obs_size == 700 and planner.config.critics == MOTION_CRITICS  # type: ignore[attr-defined]
        assert planner.config.setting("speed", "weight") == 0.3  # type: ignore[attr-defined]
    scenario = with_walkers(load_scenario("static"), 4, np.random.default_rng(0))
    loop = EpisodeConfig(navigation=NavigatorConfig(movers="lidar", clear_scans=True))  # walkers leave no trails
    record = run_episode(scenario, "ppo_crowd", seed=0, config=loop)
    assert record.outcome == "success" and record.people_distance.min() > 0.0
