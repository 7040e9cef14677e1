"""Against a real Ray cluster (`ray_cluster`): the Ray executor writes what the local one writes
(runs, shards and checksums, BC samples, global plans), resumes a folder the same way, completes
a suite whose worker is killed mid-run, and PPO's environments as Ray actors step as DummyVecEnv's."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from navlearn.evaluation.records import aggregate
from navlearn.evaluation.runner import build_trials, run_suite
from navlearn.parallel import LocalExecutor, TasksFailed
from tests.regression.record import TIMING_KEYS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def ray_executor(ray_cluster: str):
    from navlearn.parallel.ray_cluster import RayExecutor

    with RayExecutor(ray_cluster) as executor:
        yield executor


def _untimed(path: Path) -> list[dict]:
    """runs.jsonl's rows in file order, timing fields dropped."""
    return [_untimed_value(json.loads(line)) for line in path.read_text().splitlines()]


def _untimed_value(value):
    """`value` with the timing fields dropped at every depth."""
    if isinstance(value, dict):
        return {k: _untimed_value(v) for k, v in value.items() if k not in TIMING_KEYS}
    return value


def _summary(results) -> dict:
    return _untimed_value(aggregate(results))


@pytest.fixture(scope="module")
def trials():
    return build_trials("static", ["dwa", "teacher"], 2, 0)


@pytest.fixture(scope="module")
def local_suite(trials, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("local")
    run_suite(trials, out, progress=False, executor=LocalExecutor(1))
    return out


def test_suite_on_ray_writes_what_the_local_executor_writes(ray_executor, trials, local_suite, tmp_path) -> None:
    results = run_suite(trials, tmp_path, progress=False, executor=ray_executor)
    assert _untimed(tmp_path / "runs.jsonl") == _untimed(local_suite / "runs.jsonl")
    local = run_suite(trials, local_suite, progress=False)  # all done: read back
    assert _summary(results) == _summary(local)


def test_resume_on_ray_runs_only_the_rest(ray_executor, trials, local_suite, tmp_path) -> None:
    run_suite(trials[:2], tmp_path, progress=False)
    before = (tmp_path / "runs.jsonl").read_text().splitlines()
    run_suite(trials, tmp_path, progress=False, executor=ray_executor)
    assert (tmp_path / "runs.jsonl").read_text().splitlines()[:2] == before
    assert _untimed(tmp_path / "runs.jsonl") == _untimed(local_suite / "runs.jsonl")


def _task_workers(head_pid: int) -> list[int]:
    """PIDs of the Ray workers running a navlearn task now (process title ray::call) that descend
    from the head process `head_pid` (so another run's cluster on this machine is left alone)."""
    parents = {}
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            try:
                stat = Path(entry.path, "stat").read_text()
                title = Path(entry.path, "cmdline").read_bytes().split(b"\0")[0]
            except OSError:
                continue
            parents[int(entry.name)] = (int(stat.rsplit(")", 1)[1].split()[1]), title.startswith(b"ray::call"))
    pids = []
    for pid, (_, is_task) in parents.items():
        ancestor = pid
        while is_task and ancestor in parents and ancestor != head_pid:
            ancestor = parents[ancestor][0]
        if is_task and ancestor == head_pid:
            pids.append(pid)
    return pids


def test_a_worker_killed_mid_suite_is_replaced_and_the_suite_completes(
    ray_head, ray_executor, trials, local_suite, tmp_path
) -> None:
    killed: list[int] = []

    def kill_one() -> None:
        deadline = time.monotonic() + 120
        while not killed and time.monotonic() < deadline:
            pids = _task_workers(ray_head.process.pid)
            if pids:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])
            time.sleep(0.05)

    killer = threading.Thread(target=kill_one)
    killer.start()
    run_suite(trials, tmp_path, progress=False, executor=ray_executor)
    killer.join()
    assert killed, "no worker was running a task to kill"
    assert _untimed(tmp_path / "runs.jsonl") == _untimed(local_suite / "runs.jsonl")


def _inverse(x: int) -> float:
    return 1 / x


def test_a_task_that_raises_is_named_and_the_rest_kept(ray_executor) -> None:
    kept = {}
    with pytest.raises(TasksFailed, match=r"1 of 4 tasks failed .*item 0: ZeroDivisionError"):
        for index, value in ray_executor.map(_inverse, [1, 0, 2, 4], name=lambda x: f"item {x}"):
            kept[index] = value
    assert kept == {0: 1.0, 2: 0.5, 3: 0.25}


def test_dataset_on_ray_has_the_local_shards_and_checksums(ray_executor, tmp_path) -> None:
    from navlearn.planning.neural.dataset import generate_dataset, preset

    config = preset("tiny")
    local, written = generate_dataset(config, tmp_path / "local", progress=False)
    assert generate_dataset(config, tmp_path / "ray", progress=False, executor=ray_executor) == (local, written)
    assert (tmp_path / "ray" / "meta.json").read_bytes() == (tmp_path / "local" / "meta.json").read_bytes()
    for name in local["shards"]:
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()


def test_teacher_episodes_on_ray_are_the_local_ones(ray_executor) -> None:
    from navlearn.train.bc import collect_split, preset

    data = preset("tiny").data
    local, on_ray = collect_split(data, "val"), collect_split(data, "val", executor=ray_executor)
    assert local.keys() == on_ray.keys()
    for key in local:
        assert np.array_equal(local[key], on_ray[key]) and local[key].dtype == on_ray[key].dtype


def test_global_pairs_on_ray_are_the_local_ones(ray_executor) -> None:
    from navlearn.evaluation.global_planners import run_pairs
    from navlearn.maps import Costmap, MapGenConfig, generate_map
    from navlearn.registry import make_global_planner

    costmaps = [
        Costmap.from_grid(generate_map(MapGenConfig.for_family("open"), 7_000_000 + i), robot_radius=0.105)
        for i in range(3)
    ]
    planners = {"astar": make_global_planner("astar"), "neural": make_global_planner("neural")}

    def plans(records):
        return [
            (r.map_index, r.start.tolist(), name, res.status.name, res.cells.tolist())
            for r in records
            for name, res in r.results.items()
        ]

    local = run_pairs(costmaps, planners, 3, seed=1)
    assert plans(run_pairs(costmaps, planners, 3, seed=1, executor=ray_executor)) == plans(local)


def test_ppo_environments_as_ray_actors_step_as_dummy_vec_env(ray_executor) -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from navlearn.sim.env import DWASelectEnv
    from navlearn.train.ppo import PPO_SEEDS

    kwargs = {"n_obstacles": 1, "scenario_seeds": PPO_SEEDS}
    dummy = make_vec_env(DWASelectEnv, 3, seed=5, env_kwargs=kwargs, vec_env_cls=DummyVecEnv)
    actors = make_vec_env(DWASelectEnv, 3, seed=5, env_kwargs=kwargs, vec_env_cls=ray_executor.vec_env)
    try:
        assert np.array_equal(dummy.reset(), actors.reset())
        rng = np.random.default_rng(0)
        for _ in range(60):
            actions = rng.integers(0, dummy.action_space.n, 3)
            a, b = dummy.step(actions), actors.step(actions)
            for x, y in zip(a[:3], b[:3], strict=True):
                assert np.array_equal(x, y)
            assert [i.get("episode") for i in a[3]] == [i.get("episode") for i in b[3]]
            assert [i.keys() for i in dummy.reset_infos] == [i.keys() for i in actors.reset_infos]
        assert actors.get_attr("render_mode") == dummy.get_attr("render_mode")
    finally:
        dummy.close()
        actors.close()


def test_more_env_workers_than_cpus_step_and_a_lost_actor_is_a_worker_error(ray_executor) -> None:
    """4 actors of one CPU each on the 2-CPU cluster waited for a CPU for ever; a killed actor was
    Ray's 56-line ActorDiedError traceback."""
    import ray

    from navlearn.errors import WorkerError
    from navlearn.parallel.ray_vec_env import RayVecEnv
    from navlearn.sim.env import DWASelectEnv

    cpus = int(ray.cluster_resources()["CPU"])
    envs = RayVecEnv([lambda: DWASelectEnv(scenario="static") for _ in range(cpus + 2)], cpus + 2)
    try:
        assert len(envs.actors) == cpus
        envs.reset()
        envs.step(np.zeros(cpus + 2, np.int64))
        ray.kill(envs.actors[0])
        with pytest.raises(WorkerError, match="a Ray environment actor was lost .*resume from the last checkpoint"):
            envs.step(np.zeros(cpus + 2, np.int64))
    finally:
        envs.close()


def test_ppo_on_ray_actors_learns_what_it_learns_in_one_process(ray_executor, tmp_path) -> None:
    import torch

    from navlearn.control.learned.selector import shipped_model_path
    from navlearn.train import bc, ppo

    data = tmp_path / "bc"
    bc.load_or_collect(bc.preset("tiny").data, data, progress=False)
    config = ppo.preset("tiny")
    ppo.train(config, shipped_model_path("bc"), tmp_path / "one", data=data, progress=False)
    ppo.train(config, shipped_model_path("bc"), tmp_path / "ray", data=data, progress=False, executor=ray_executor)
    assert (tmp_path / "ray" / "validation.csv").read_text() == (tmp_path / "one" / "validation.csv").read_text()
    curves = [_untimed_csv(tmp_path / d / "metrics.csv") for d in ("one", "ray")]
    assert curves[0] == curves[1] and len(curves[0]) >= 2 and "train/approx_kl" in curves[0][0]
    one, on_ray = (torch.load(tmp_path / d / "best.pt", weights_only=True)["state_dict"] for d in ("one", "ray"))
    assert one.keys() == on_ray.keys() and all(torch.equal(one[k], on_ray[k]) for k in one)


def _untimed_csv(path: Path) -> list[dict[str, str]]:
    """SB3's metrics rows without the time/ columns (wall time, fps)."""
    import csv

    with open(path, newline="") as fh:
        return [{k: v for k, v in row.items() if not k.startswith("time/")} for row in csv.DictReader(fh)]


def test_cli_runs_a_suite_on_the_cluster_at_an_address(ray_cluster, trials, local_suite, tmp_path, capsys) -> None:
    from navlearn.cli.main import main

    argv = ["evaluate", "local", "--suite", "static", "--controller", "dwa,teacher", "--runs", "2"]
    argv += ["--executor", "ray", "--ray-address", ray_cluster, "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["out"] == str(tmp_path)
    assert _untimed(tmp_path / "runs.jsonl") == _untimed(local_suite / "runs.jsonl")


def test_cli_in_its_own_process_joins_the_cluster_and_writes_the_local_shards(ray_cluster, tmp_path) -> None:
    argv = ["-m", "navlearn.cli.main", "data", "global", "--preset", "tiny"]
    for folder, options in (("local", []), ("ray", ["--executor", "ray", "--ray-address", ray_cluster])):
        done = subprocess.run(
            [sys.executable, *argv, "--out", str(tmp_path / folder), *options], capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "ray" / "meta.json").read_bytes() == (tmp_path / "local" / "meta.json").read_bytes()


def test_no_address_starts_a_local_cluster_whatever_ray_address_says(ray_cluster, tmp_path) -> None:
    """With RAY_ADDRESS set, --workers was Ray's ValueError traceback and without it the run joined
    that cluster; the docs say no --ray-address starts a local one."""
    argv = ["-m", "navlearn.cli.main", "evaluate", "local", "--suite", "static", "--runs", "1", "--executor", "ray"]
    argv += ["--workers", "1", "--out", str(tmp_path), "--json"]
    env = {**os.environ, "RAY_ADDRESS": ray_cluster}
    done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Started a local Ray instance" in done.stderr


def test_cli_names_an_unreachable_ray_address(ray_installed, tmp_path) -> None:
    argv = ["-m", "navlearn.cli.main", "data", "global", "--preset", "tiny", "--out", str(tmp_path)]
    argv += ["--executor", "ray", "--ray-address", "127.0.0.1:1"]
    done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=120)
    assert done.returncode != 0
    assert "--ray-address 127.0.0.1:1: no Ray cluster answers there" in done.stderr


def _without_runtimes(value):
    """`value` without the fields measured in wall-clock time (keys naming runtime)."""
    if isinstance(value, dict):
        return {k: _without_runtimes(v) for k, v in value.items() if "runtime" not in k}
    return value


def test_reproduce_tiny_on_ray_writes_what_it_writes_locally(ray_executor, tmp_path) -> None:
    import torch

    from navlearn.experiments.reproduce import reproduce

    for name, executor in (("local", None), ("ray", ray_executor)):
        reproduce("tiny", tmp_path / name, progress=False, executor=executor)
    local, ray = tmp_path / "local", tmp_path / "ray"
    for name in ("global_data/meta.json", "ppo/validation.csv", "local_eval/table_vi.json"):
        assert (ray / name).read_bytes() == (local / name).read_bytes(), name
    for split in ("train", "val", "meta"):
        with np.load(ray / "bc" / f"data_{split}.npz") as a, np.load(local / "bc" / f"data_{split}.npz") as b:
            assert all(np.array_equal(a[k], b[k]) for k in b.files)
    results = [json.loads((d / "global_eval" / "results.json").read_text()) for d in (local, ray)]
    assert _without_runtimes(results[0]) == _without_runtimes(results[1])
    # A model file's bytes hold torch.save's archive name, the random name of its temporary file,
    # so the runs' model fingerprints (id) differ between any two trainings; the weights do not.
    for model in ("bc", "ppo"):
        a, b = (torch.load(d / model / "best.pt", weights_only=True)["state_dict"] for d in (local, ray))
        assert all(torch.equal(a[k], b[k]) for k in a)
    runs = [_untimed(d / "local_eval" / "static" / "runs.jsonl") for d in (local, ray)]
    paths = ("id", "fingerprint", "model")
    assert [{k: v for k, v in r.items() if k not in paths} for r in runs[0]] == [
        {k: v for k, v in r.items() if k not in paths} for r in runs[1]
    ]
