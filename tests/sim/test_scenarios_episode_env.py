import dataclasses
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import navlearn.sim.env  # noqa: F401  (registers navlearn/DWASelect-v0)
from navlearn.control.learned.features import observation_size
from navlearn.errors import ConfigError, InputError
from navlearn.evaluation.metrics import episode_summary
from navlearn.navigation import NavigatorConfig
from navlearn.sim.env import ENV_ID, DWASelectEnv, make_vector_env
from navlearn.sim.episode import EpisodeConfig, run_episode
from navlearn.sim.scenarios import builtin_scenarios, load_scenario, random_scenario


def test_builtin_scenarios_match_the_paper():
    assert builtin_scenarios() == ["obstacle", "static"]
    static, obstacle = load_scenario("static"), load_scenario("obstacle")
    assert not static.obstacles and len(obstacle.obstacles) >= 3
    assert 5.5 < episode_summary(run_episode(static, seed=0))["reference_length_m"] < 6.5
    assert 7.5 < episode_summary(run_episode(obstacle, seed=0))["reference_length_m"] < 8.5


@pytest.mark.parametrize("name", ["static", "obstacle"])
def test_dwa_reaches_the_goal_in_10_of_10_seeded_runs(name):  # type: ignore[no-untyped-def]
    # the DWA on its own: the default stall check sends obstacle seed 5 another way, where it
    # times out (README, "The progress check")
    scenario = load_scenario(name)
    alone = EpisodeConfig(navigation=NavigatorConfig(progress_timeout=0.0))
    records = [run_episode(scenario, "dwa", seed=s, config=alone) for s in range(10)]
    assert [r.outcome for r in records] == ["success"] * 10
    assert all(r.clearance.min() > 0 for r in records)


def test_same_seed_same_episode():
    a, b = (run_episode(load_scenario("static"), seed=3) for _ in range(2))
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.commands, b.commands)


def test_random_scenarios_are_seeded_and_within_length():
    a, b = random_scenario("obstacle_rich", 5, n_obstacles=2), random_scenario("obstacle_rich", 5, n_obstacles=2)
    assert a.start == b.start and a.obstacles == b.obstacles and len(a.obstacles) == 2
    rec = run_episode(a, seed=0)
    assert 3.0 <= episode_summary(rec)["reference_length_m"] <= 10.5


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("map: office_open\nstart: [1, 2]\ngoal: [3, 3]\n", "start must be"),
        ("start: [1, 2, 0]\ngoal: [3, 3]\n", "missing scenario field 'map'"),
        ("map: office_open\nstart: [1, 2, 0]\ngoal: [3, 3]\nspeed: 3\n", "unknown scenario field"),
        ("map: office_open\nstart: [1, 2, 0]\ngoal: [3, 3]\nobstacles: [{cone: [1, 1]}]\n", "unknown kind"),
        ("map: office_open\nstart: [1, 2, 0]\ngoal: [3, 3]\nrobot: tank\n", "unknown robot profile"),
        ("map: [unclosed\n", "not valid YAML"),
        ("map: office_open\nstart: [1, 2, 0]\ngoal: [3, 3]\nobstacles: [{circle: [2, 2, -1]}]\n", "radius"),
        # booleans and quoted numbers were taken as numbers (true as 1, '5.6' as 5.6): a fuzz run's finding
        ("map: office_open\nstart: [1, 2, 0]\ngoal: [3, true]\n", "goal must be a list of numbers"),
        ("map: office_open\nstart: ['1', '2', '0']\ngoal: [3, 3]\n", "start must be a list of numbers"),
        ("map: office_open\nstart: [1, 2, 0]\ngoal: [3, 3]\ntime_limit: true\n", "time_limit must be a number"),
        ("map: office_open\nstart: [1, 2, 0]\ngoal: [3, 3]\nobstacles: [{circle: [true, 2, 0.1]}]\n", "bad values"),
    ],
)
def test_malformed_scenarios_are_named(tmp_path: Path, content, message):  # type: ignore[no-untyped-def]
    path = tmp_path / "s.yaml"
    path.write_text(content)
    with pytest.raises(ConfigError, match=message) as info:
        load_scenario(path)
    assert str(path) in str(info.value)  # every error names the file


def test_unknown_scenario_and_start_in_a_wall(tmp_path: Path):
    with pytest.raises(ConfigError, match="built-in scenarios"):
        load_scenario("mars")
    path = tmp_path / "wall.yaml"
    path.write_text("map: office_open\nstart: [0.05, 0.05, 0]\ngoal: [3, 3]\n")
    with pytest.raises(InputError, match=r"footprint \(radius 0.105 m\) overlaps a wall"):
        run_episode(load_scenario(path))
    # a start by the map's edge was said to overlap a wall where the footprint left the map (a fuzz finding)
    edge = dataclasses.replace(load_scenario(path), start=(0.05, 4.8, 0.0))
    with pytest.raises(InputError, match="overlaps a wall or obstacle or leaves the map"):
        run_episode(edge)


def test_env_passes_check_env_and_is_seeded():
    env = gym.make("navlearn/DWASelect-v0", scenario="static")
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (observation_size(63),) == (511,)
    assert env.action_space.n == 63
    o1, _ = env.reset(seed=4)
    o2, _ = env.reset(seed=4)
    assert np.array_equal(o1, o2)


def test_observation_is_built_from_the_dwa_cycle():
    env = DWASelectEnv(scenario="static")
    obs, info = env.reset(seed=0)
    cycle = env.cycle
    per = obs[7:].reshape(63, 8)
    assert np.allclose(per[:, :2], cycle.commands) and np.allclose(per[:, 2:6], cycle.normalised[:, :4])
    assert np.allclose(per[:, 6], cycle.total, atol=1e-6) and np.array_equal(per[:, 7] == 1, cycle.valid)
    assert (
        obs[3] == 0
        and obs[4] == 0
        and obs[5] == pytest.approx(np.hypot(*(env.sim.robot.goal - env.sim.robot.pose[:2])))
    )


def test_env_dwa_choice_reaches_the_goal_and_collision_terminates():
    env = DWASelectEnv(scenario="static")
    obs, info = env.reset(seed=0)
    total, outcome = 0.0, None
    for _ in range(600):
        per = obs[7:].reshape(63, 8)
        action = int(np.argmin(np.where(per[:, 7] == 1, per[:, 6], np.inf)))
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            outcome = info["outcome"]
            break
    assert outcome == "success" and total > 20
    env.reset(seed=1)
    for _ in range(600):  # always the fastest straight candidate: it must hit something
        obs, reward, terminated, truncated, info = env.step(6 * 9 + 4)
        if terminated or truncated:
            break
    assert info["outcome"] == "collision" and reward < -40


def test_vector_env_steps_batches():
    envs = make_vector_env(2, scenario="static")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 511)
    obs, rewards, term, trunc, _ = envs.step(np.array([30, 31]))
    assert rewards.shape == (2,) and np.isfinite(obs).all()
    import gymnasium as gym

    same = make_vector_env(2, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP, scenario="static")
    assert same.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP  # it took no mode
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP


def test_barn_embedding_follows_barn_geometry(external_data):  # type: ignore[no-untyped-def]
    from navlearn.sim.scenarios import barn_scenario

    grid_file = external_data / "barn" / "grid_files" / "grid_3.npy"
    raw = np.load(grid_file)
    sc = barn_scenario(grid_file)
    assert sc.robot == "jackal" and sc.time_limit == 100.0
    assert sc.start == (-2.0, 3.0, np.pi / 2) and sc.goal == (-2.0, 13.0)
    for r, c in [(5, 17), (1, 7), (8, 16), (10, 10)]:  # BARN cell centre x = -4.425 + 0.15 r, y = 5.175 + 0.15 c
        cell, inside = sc.grid.world_to_cell([(-4.425 + 0.15 * r, 5.175 + 0.15 * c)])
        assert inside[0] and sc.grid.occupied[cell[0, 0], cell[0, 1]] == bool(raw[r, c])
    start_cell, _ = sc.grid.world_to_cell([sc.start[:2]])
    assert sc.grid.free[start_cell[0, 0], start_cell[0, 1]]


def test_dwa_with_the_jackal_profile_on_the_barn_worlds(external_data):  # type: ignore[no-untyped-def]
    from navlearn.sim.scenarios import barn_scenario

    files = sorted((external_data / "barn" / "grid_files").glob("grid_*.npy"))
    outcomes = [run_episode(barn_scenario(f), seed=0).outcome for f in files]
    assert len(outcomes) == 50
    assert outcomes.count("success") >= 45 and outcomes.count("collision") <= 2


@pytest.mark.parametrize("action", [-1, 63, 1.5, "3", True, np.float64(2.0)])
def test_env_refuses_actions_outside_its_space(action):  # type: ignore[no-untyped-def]
    env = DWASelectEnv(scenario="static")
    env.reset(seed=0)
    with pytest.raises(InputError, match=r"action must be an integer candidate index in \[0, 63\)"):
        env.step(action)
    env.step(np.int64(31))  # a valid action still runs after a refused one


def test_env_refuses_a_step_before_reset_and_after_the_episode_ended():  # type: ignore[no-untyped-def]
    env = DWASelectEnv(scenario="static")
    with pytest.raises(InputError, match=r"step before reset\(\)"):
        env.step(np.int64(31))
    env.reset(seed=0)
    env.sim.robot.max_steps = 2  # type: ignore[union-attr]  # a timeout at the second step
    assert env.step(np.int64(31))[3] is False
    assert env.step(np.int64(31))[3] is True
    with pytest.raises(InputError, match=r"the episode has ended \(timeout\): call reset\(\) before step\(\)"):
        env.step(np.int64(31))  # it paid the terminal reward again before
    env.reset(seed=1)
    env.step(np.int64(31))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_obstacles": -1}, "n_obstacles must be >= 0"),
        ({"n_obstacles": 2.5}, "n_obstacles must be an integer"),
        ({"scenario": 5}, "scenario must be str or Path or Scenario or None, got 5"),
        ({"dwa": {"n_v": 3}}, "dwa must be str or DWAConfig or None"),
        ({"dwa": "fancy"}, "dwa must be paper, motion or a DWAConfig, got 'fancy'"),
        ({"robots": "jackal"}, "robots must be a tuple of robot profile names, got 'jackal'"),  # was 'j', 'a', ...
        ({"walkers": (1.7, 3.9)}, "walkers must be (low, high) integers"),  # was (1, 3)
        ({"walkers": 5}, "walkers must be (low, high) integers"),  # a TypeError
        ({"react_to_robot": "no"}, "react_to_robot must be True or False, got 'no'"),  # was true
        ({"global_planner": None}, "global_planner must be a name (str), got None"),
        ({"scenario": "static", "walkers": (2, 4)}, "walkers and robots apply to random scenarios"),  # none came
        ({"scenario": "static", "robots": ("jackal",)}, "walkers and robots apply to random scenarios"),
        ({"reward": {"goal": 1}}, "reward must be RewardConfig or None"),
        ({"realism": 3}, "realism must be str or RealismConfig or None"),
        ({"scenario_seeds": 5}, "scenario_seeds must be integers"),
        ({"scenario_seeds": (0.5, 3.7)}, "scenario_seeds must be integers"),
    ],
)
def test_env_refuses_settings_of_the_wrong_kind(kwargs, message):  # type: ignore[no-untyped-def]
    with pytest.raises(ConfigError, match=re.escape(message)):
        DWASelectEnv(**kwargs)


def test_env_takes_an_observation_variant_by_name_and_says_which_robot_it_drew():  # type: ignore[no-untyped-def]
    env = DWASelectEnv(dwa="motion", robots=("turtlebot3_burger", "jackal"))
    assert env.observation_space.shape == (700,)  # the CLI's --dwa-config motion
    assert {env.reset(seed=s)[1]["robot"] for s in range(6)} == {"turtlebot3_burger", "jackal"}


@pytest.mark.parametrize("realism", [None, "realistic"])
def test_the_map_progress_reward_pays_nothing_to_a_robot_standing_still(realism):  # type: ignore[no-untyped-def]
    """Along the plan, a robot standing still was paid -2.07 at a re-plan (ideal) and more under
    realism (the path index follows the estimate); on the map's distances it is paid nothing."""
    from navlearn.evaluation.suites import shortest_path_length
    from navlearn.sim.env import MapDistance, RewardConfig

    progress = {}
    for measure in ("plan", "map"):
        env = DWASelectEnv(scenario="obstacle", reward=RewardConfig(progress_on=measure), realism=realism)
        env.reset(seed=0)
        steps = []
        for _ in range(25):  # past two re-plans
            before = env._remaining
            env.step(np.int64(int(np.argmin(np.abs(env.cycle.commands).sum(1)))))  # the candidate (0, 0)
            steps.append(before - env._remaining)
        progress[measure] = np.abs(steps).max()
    assert progress["plan"] > 0.05 and progress["map"] == 0.0
    scenario = load_scenario("obstacle")
    distance = MapDistance(scenario)
    assert distance(np.asarray(scenario.goal)) < 0.05  # the goal cell's centre is within a cell
    assert 0.98 < distance(scenario.start[:2]) / shortest_path_length(scenario) < 1.1  # 8-connected, not taut
    with pytest.raises(ConfigError, match=r"progress_on must be one of \('plan', 'map'\), got 'route'"):
        RewardConfig(progress_on="route")


def test_env_renders_rgb_frames_for_gymnasiums_video_recorder():  # type: ignore[no-untyped-def]
    """render_mode was refused (a TypeError) and render() raised NotImplementedError."""
    import gymnasium as gym

    env = gym.make(ENV_ID, walkers=(2, 2), render_mode="rgb_array")
    env.reset(seed=1)
    first = env.render()
    for _ in range(10):
        env.step(np.int64(31))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape == first.shape and not np.array_equal(frame, first)  # the robot and people moved
    plain = DWASelectEnv(scenario="static")
    plain.reset(seed=0)
    assert plain.render() is None  # no render mode: Gymnasium's answer
    with pytest.raises(ConfigError, match="render_mode must be 'rgb_array' or None, got 'human'"):
        DWASelectEnv(render_mode="human")


def test_env_takes_any_registered_global_planner():  # type: ignore[no-untyped-def]
    from navlearn.planning.neural.planner import NeuralPlanner

    env = DWASelectEnv(scenario="static", global_planner="neural")
    obs, _ = env.reset(seed=0)
    assert isinstance(env.global_planner, NeuralPlanner) and obs.shape == (observation_size(63),)
    with pytest.raises(ConfigError, match="unknown global planner 'rrt'"):
        DWASelectEnv(scenario="static", global_planner="rrt")


def test_env_draws_a_robot_per_episode_and_drives_it_with_its_own_dwa():
    robots = ("turtlebot3_burger", "jackal_fast")
    env = DWASelectEnv(scenario_seeds=(0, 1000), robots=robots)
    check_env(env, skip_render_check=True)
    seen = set()
    for seed in range(8):
        env.reset(seed=seed)
        assert env.sim is not None and env.planner is env.planners[env.sim.robot.scenario.robot]
        assert env.planner.profile.name == env.sim.robot.scenario.robot
        env.step(np.int64(31))
        seen.add(env.sim.robot.scenario.robot)
    assert seen == set(robots)
    # one robot: no draw, the episodes as before the robots option (numbers recorded on 99c8b5e^)
    one = DWASelectEnv(scenario_seeds=(0, 1000), robots=("turtlebot3_burger",))
    rows, reward = [], 0.0
    for seed in (3, 4):
        rows.append(one.reset(seed=seed)[0])
        for action in (31, 40, 22):
            obs, reward, *_ = one.step(np.int64(action))
            rows.append(obs)
    x = np.concatenate(rows).astype(np.float64)
    # the reward since session 41's progress along the path (0.368 before: a path point's sawtooth)
    assert (x.sum(), np.abs(x).sum(), reward) == pytest.approx((1981.4099701006198, 2071.0099680979038, 0.01306302))
    with pytest.raises(ConfigError, match="robots needs at least one"):
        DWASelectEnv(robots=())
    with pytest.raises(ConfigError, match="unknown robot"):
        DWASelectEnv(robots=("roomba",))


def test_the_env_runs_without_the_stall_check():  # type: ignore[no-untyped-def]
    # an episode's outcome is the policy's (and the DWA recovery's), as the shipped models were trained
    assert NavigatorConfig().progress_timeout > 0
    assert DWASelectEnv().navigation.progress_timeout == 0.0


def test_a_scenario_drives_a_robot_profile_of_a_yaml_file_beside_it(tmp_path):  # type: ignore[no-untyped-def]
    from navlearn.control.kinematics import robot_profile
    from navlearn.sim.scenarios import load_scenario

    (tmp_path / "bot.yaml").write_text("name: bot\nradius: 0.2\nv_max: 0.4\nw_max: 2.0\nacc_v: 1.0\nacc_w: 2.0\n")
    (tmp_path / "scen.yaml").write_text(
        "map: turtlebot3_world\nstart: [-2.0, -0.5, 0.0]\ngoal: [0.5, -0.5]\nrobot: bot.yaml\n"
    )
    scenario = load_scenario(tmp_path / "scen.yaml")
    assert robot_profile(scenario.robot).v_max == 0.4 and scenario.robot == str(tmp_path / "bot.yaml")


def test_a_robot_file_must_state_its_footprint_and_limits(tmp_path):  # type: ignore[no-untyped-def]
    """A robot file with only radius and v_max drove with the Burger's w_max 2.84 and accelerations."""
    from navlearn.control.kinematics import robot_profile

    (tmp_path / "bot.yaml").write_text("radius: 0.2\nv_max: 0.4\n")
    with pytest.raises(
        ConfigError, match=re.escape("bot.yaml: RobotProfile: missing field(s) ['w_max', 'acc_v', 'acc_w']")
    ):
        robot_profile(str(tmp_path / "bot.yaml"))


def test_scenario_files_with_obstacles_or_movers_off_the_map_are_refused(tmp_path):  # type: ignore[no-untyped-def]
    from navlearn.sim.scenarios import load_scenario

    base = "map: turtlebot3_world\nstart: [-2.0, -0.5, 0.0]\ngoal: [0.5, -0.5]\n"
    for extra, needle in (
        ("obstacles: [{circle: [40.0, 0.0, 0.2]}]\n", "obstacles[0]: the centre (40, 0) is off the map"),
        (
            "movers: {pedestrians: [{route: [[0.0, 0.0], [0.0, -30.0]]}]}\n",
            "movers.pedestrians[0]: the route point (0, -30) is off the map",
        ),
        ("movers: {carts: [{a: [0.0, 0.0], b: [99.0, 0.0]}]}\n", "movers.carts[0]: the end (99, 0) is off the map"),
        ("movers: {doors: [{x: 0.0, y: 50.0}]}\n", "movers.doors[0]: the closed centre (0, 50) is off the map"),
    ):
        (tmp_path / "s.yaml").write_text(base + extra)
        with pytest.raises(ConfigError, match=re.escape(needle)):
            load_scenario(tmp_path / "s.yaml")


@pytest.mark.parametrize("copy_env", ["deepcopy", "pickle"])
def test_an_env_copied_mid_episode_steps_on_as_the_original(copy_env):  # type: ignore[no-untyped-def]
    """After reset() an env could not be copied (the navigator's planner lock): search-based RL
    and tools that snapshot an env need it. The copy and the original, given the same actions,
    see the same observations and rewards, people, realism draws and the neural planner included."""
    import copy
    import pickle

    env = DWASelectEnv(walkers=(3, 3), realism="realistic", global_planner="neural")
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.int64(40))
    twin = copy.deepcopy(env) if copy_env == "deepcopy" else pickle.loads(pickle.dumps(env))
    for action in (40, 31, 22, 40, 40, 13, 31, 31):
        a, b = env.step(np.int64(action)), twin.step(np.int64(action))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]


def test_the_env_says_whether_the_true_pose_arrived_and_gives_masks_for_maskable_ppo():  # type: ignore[no-untyped-def]
    """Success is judged on the estimate: under `realistic` 26 of 58 env successes had the true
    pose outside the tolerance, and nothing in info said so (a Gymnasium review's finding)."""
    arrivals = []
    for seed in (870, 871):  # fresh seeds: the true pose arrives in 870 only
        env = DWASelectEnv(scenario="static", realism="realistic")
        obs, _ = env.reset(seed=seed)
        assert np.array_equal(env.action_masks(), env.cycle.valid)  # type: ignore[union-attr]
        info: dict = {}
        while info.get("outcome") is None:
            per = obs[7:].reshape(63, 8)  # the valid candidate of least total cost: the DWA's choice
            obs, _, _, _, info = env.step(int(np.argmin(np.where(per[:, 7] == 1, per[:, 6], np.inf))))
        assert info["outcome"] == "success"
        arrivals.append(info["arrived_true"])
    assert arrivals == [True, False]
    with pytest.raises(InputError, match="before reset"):
        DWASelectEnv(scenario="static").action_masks()
