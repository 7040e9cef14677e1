"""The executors (`navlearn.parallel`) on this machine, and a scaling model fitted on them.

    python benchmarks/bench_executors.py [--smoke] [--only overhead,evaluation,data,ppo] [--worlds N] [--json OUT]

Measures, each with the local executor and with Ray (a local cluster of as many CPUs as workers,
started here; its start-up timed apart), at 1 and 2 workers:
- evaluation: BARN runs (the first vendored worlds x dwa, teacher, bc, ppo x ideal, realistic);
- data generation: the paper preset's expert dataset (984 episodes at S = 192, 17 shards);
- PPO: `navlearn.train.ppo.train` over 4 environments (a DummyVecEnv, or 1 and 2 Ray actors), and
  the environments' own stepping rate (DummyVecEnv, SubprocVecEnv, 2 Ray actors);
- per-task overhead: empty tasks (`abs`) through each executor;
and, at one local worker, the per-task time of the other jobs the paper preset runs (teacher
episodes of the paper BC preset; static, obstacle and random runs) and the caller's cost of
writing one run to runs.jsonl. From these, `model` predicts wall times:
T = start + max(N (t + o) / W, t_max) for N tasks of mean time t (longest t_max) and per-task
overhead o on W workers, never under the caller's serial N d (d: its cost per result).
Every entry records the load average around it: the machine is shared.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from navlearn.evaluation.runner import build_trials, run_suite, run_trial
from navlearn.parallel import Executor, LocalExecutor

HERE = Path(__file__).resolve().parent
BARN = HERE.parent / "tests" / "data" / "external" / "barn"
CONTROLLERS = ("dwa", "teacher", "bc", "ppo")
PROFILES = ("ideal", "realistic")


def executor(kind: str, workers: int) -> tuple[Executor, float]:
    """A fresh executor and its start-up time [s] (a local Ray cluster's start)."""
    t0 = time.perf_counter()
    if kind == "local":
        return LocalExecutor(workers), 0.0
    from navlearn.parallel.ray_cluster import RayExecutor

    ex = RayExecutor(None, workers)
    return ex, time.perf_counter() - t0


def timed(fn: Any, kind: str, workers: int) -> dict[str, Any]:
    """Wall time [s] of fn(executor) on a fresh executor ("wall_s": cold, its workers starting
    too) and, on Ray, of a second call on the same executor ("warm_s": the workers running; the
    local executor starts its processes on every call); the load average around them."""
    load = os.getloadavg()[0]
    ex, start = executor(kind, workers)
    row: dict[str, Any] = {"start_s": start, "load_before": load}
    with ex:
        for key in ("wall_s", "warm_s") if kind == "ray" else ("wall_s",):
            t0 = time.perf_counter()
            fn(ex)
            row[key] = time.perf_counter() - t0
    row["load_after"] = os.getloadavg()[0]
    return row


def each_executor(fn: Any, tasks: int, kinds: tuple[str, ...] = ("local", "ray")) -> dict[str, Any]:
    """fn timed on each of `kinds` at 1 and 2 workers; tasks/s and the 1 -> 2 speed-ups."""
    out: dict[str, Any] = {"tasks": tasks}
    for kind in kinds:
        for workers in (1, 2):
            row = timed(fn, kind, workers)
            row["tasks_per_s"] = tasks / row["wall_s"]
            out[f"{kind}_{workers}"] = row
            warm = f", warm {row['warm_s']:.2f} s" if "warm_s" in row else ""
            print(f"  {kind} x{workers}: {row['wall_s']:.2f} s{warm} (load {load_text(row)})", file=sys.stderr)
        out[f"{kind}_speedup"] = out[f"{kind}_1"]["wall_s"] / out[f"{kind}_2"]["wall_s"]
    out["ray_warm_speedup"] = out["ray_1"]["warm_s"] / out["ray_2"]["warm_s"]
    return out


def load_text(row: dict[str, Any]) -> str:
    return f"{row['load_before']:.1f} -> {row['load_after']:.1f}"


def bench_overhead(n: int) -> dict[str, Any]:
    """Per-task overhead [ms] of empty tasks: (wall(n) - wall(2)) x workers / (n - 2), per executor
    (the local one over 50 n: its pool's start-up, in both, varies more than n tasks cost)."""
    out = {}
    for kind in ("local", "ray"):
        tasks = 50 * n if kind == "local" else n
        for workers in (1, 2):
            ex, start = executor(kind, workers)
            with ex:
                t0 = time.perf_counter()
                list(ex.map(abs, list(range(-2, 0))))
                small = time.perf_counter() - t0
                t0 = time.perf_counter()
                list(ex.map(abs, list(range(-tasks, 0))))
                big = time.perf_counter() - t0
            per_task = max(big - small, 0.0) * workers / (tasks - 2)
            out[f"{kind}_{workers}"] = {"per_task_ms": 1e3 * per_task, "start_s": start, "first_map_s": small}
            print(f"  overhead {kind} x{workers}: {1e3 * per_task:.2f} ms/task", file=sys.stderr)
    return out


def barn_trials(worlds: int) -> list[Any]:
    """The first `worlds` vendored BARN worlds x 4 controllers x 2 realism profiles, one seed."""
    from navlearn.sim.realism import realism_profile

    ids = sorted(int(p.stem.split("_")[-1]) for p in (BARN / "grid_files").glob("*.npy"))[:worlds]
    return [
        t
        for profile in PROFILES
        for t in build_trials("barn", CONTROLLERS, 1, 0, barn_dir=BARN, worlds=ids, realism=realism_profile(profile))
    ]


def bench_evaluation(trials: list[Any], folder: Path) -> dict[str, Any]:
    """The trials as one suite on each executor."""
    counter = iter(range(100))
    return each_executor(
        lambda ex: run_suite(trials, folder / f"eval{next(counter)}", progress=False, executor=ex), len(trials)
    )


def per_task(trials: list[Any]) -> dict[str, float]:
    """Seconds per run by planner|profile, one at a time in this process."""
    times: dict[str, list[float]] = {}
    for trial in trials:
        t0 = time.perf_counter()
        run_trial(trial)
        times.setdefault(f"{trial.planners}|{trial.realism.name}", []).append(time.perf_counter() - t0)
    return {k: float(np.mean(v)) for k, v in times.items()}


def bench_data(smoke: bool, folder: Path) -> dict[str, Any]:
    """The paper preset's expert dataset (984 episodes, S = 192, 17 shards of 64; smoke: 2 episodes)."""
    from navlearn.planning.neural.dataset import generate_dataset, preset

    config = preset("paper")
    if smoke:
        config = replace(config, episodes={"train": 2, "val": 0, "test": 0}, shard_size=1)
    assert config.episodes is not None
    shards = sum(-(-n // config.shard_size) for n in config.episodes.values())
    counter = iter(range(100))
    result = each_executor(
        lambda ex: generate_dataset(config, folder / f"data{next(counter)}", progress=False, executor=ex), shards
    )
    result["episodes"] = sum(config.episodes.values())
    return result


def bench_teacher(episodes: int) -> dict[str, Any]:
    """Seconds per teacher episode of the paper BC preset, one local worker."""
    from navlearn.train import bc

    data = replace(bc.preset("paper").data, episodes={"train": episodes, "val": 1, "meta": 1})
    t0 = time.perf_counter()
    bc.collect_split(data, "train")
    return {"episodes": episodes, "s_per_episode": (time.perf_counter() - t0) / episodes}


def bench_ppo(timesteps: int, folder: Path) -> dict[str, Any]:
    """navlearn's PPO fine-tuning over 4 environments at 1 and 2 workers; SB3's fps."""
    from navlearn.control.learned.selector import shipped_model_path
    from navlearn.train import bc, ppo

    data = folder / "bc_data"
    bc.load_or_collect(bc.preset("tiny").data, data, progress=False)
    config = replace(
        ppo.preset("quick"), timesteps=timesteps, n_envs=4, n_steps=timesteps // 4, batch_size=256, eval_every=timesteps
    )
    config = replace(config, eval_episodes=1)
    counter = iter(range(100))

    def train(ex: Executor) -> None:
        out = folder / f"ppo{next(counter)}"
        ppo.train(config, shipped_model_path("bc"), out, data=data, progress=False, executor=ex)

    result = each_executor(train, timesteps, ("ray",))  # local: one DummyVecEnv whatever --workers
    result["local_1"] = timed(train, "local", 1)
    result["env_steps_per_s"] = bench_vec_env(200 if timesteps >= 2048 else 20)
    return result


def bench_vec_env(steps: int) -> dict[str, Any]:
    """Environment steps/s (random actions) of 4 environments: DummyVecEnv (local_1), SubprocVecEnv
    (subproc_4: a process each) and 2 Ray actors (ray_2)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from navlearn.sim.env import DWASelectEnv
    from navlearn.train.ppo import PPO_SEEDS

    out = {}
    for kind, workers in (("local", 1), ("subproc", 4), ("ray", 2)):
        ex, _ = executor("local" if kind == "subproc" else kind, workers)
        with ex:
            cls = (lambda fns: SubprocVecEnv(fns, start_method="spawn")) if kind == "subproc" else ex.vec_env
            vec = make_vec_env(DWASelectEnv, 4, 0, env_kwargs={"scenario_seeds": PPO_SEEDS}, vec_env_cls=cls)
            vec.reset()
            rng = np.random.default_rng(0)
            t0 = time.perf_counter()
            for _ in range(steps):
                vec.step(rng.integers(0, vec.action_space.n, 4))
            rate = 4 * steps / (time.perf_counter() - t0)
            vec.close()
        out[f"{kind}_{workers}"] = {"steps_per_s": rate, "per_worker": rate / workers}
        print(f"  env steps {kind} x{workers}: {rate:.0f}/s", file=sys.stderr)
    return out


def bench_write(trial: Any, folder: Path, repeats: int = 20) -> float:
    """The caller's cost [s] of appending one run to runs.jsonl (JSON, write, fsync)."""
    result = run_trial(trial)
    path = folder / "write.jsonl"
    t0 = time.perf_counter()
    with open(path, "a") as fh:
        for _ in range(repeats):
            fh.write(json.dumps(result.to_dict()) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
    return (time.perf_counter() - t0) / repeats


def wall(n: int, t: float, o: float, workers: int, t_max: float, d: float = 0.0, start: float = 0.0) -> float:
    """Predicted wall time [s] of n tasks of mean t [s] (longest t_max), overhead o [s], caller cost d [s]."""
    return start + max(n * (t + o) / workers, t_max, n * d)


def ppo_model(p: dict[str, Any]) -> dict[str, Any]:
    """PPO's wall time: a vector step of n environments on W actors takes (n / W) t_env + o_rt
    (t_env: one environment step in one process; o_rt: the actors' round trip, fitted on 2 actors
    of 2 environments); the update and validation cost u per step stays in the caller."""
    t_env = 1 / p["env_steps_per_s"]["local_1"]["steps_per_s"]
    o_rt = max(4 / p["env_steps_per_s"]["ray_2"]["steps_per_s"] - 2 * t_env, 0.0)
    u = max(p["local_1"]["wall_s"] / p["tasks"] - t_env, 0.0)

    def wall_s(steps: int, envs: int, actors: int) -> float:
        """actors = 0: every environment in the caller (DummyVecEnv)."""
        vector = envs * t_env if actors == 0 else envs / actors * t_env + o_rt
        return steps / envs * vector + steps * u

    return {"t_env_s": t_env, "round_trip_s": o_rt, "update_s_per_step": u, "wall_s": wall_s}


def model(r: dict[str, Any]) -> dict[str, Any]:
    """The scaling model's parameters and its predictions (100 workers unless said)."""
    o = r["overhead"]["ray_2"]["per_task_ms"] / 1e3
    start = r["overhead"]["ray_2"]["start_s"]
    barn = r["barn_per_run_s"]
    t_barn = float(np.mean(list(barn.values())))
    d = r["write_s_per_run"]
    runs = 250 * 4 * 2 * 10
    t_ep = r["data"]["local_1"]["wall_s"] / r["data"]["episodes"]
    suites = r["paper_suite_per_run_s"]
    t_suite = float(np.mean(list(suites.values())))
    t_teacher = r["teacher"]["s_per_episode"]
    ppo_fit = ppo_model(r["ppo"])
    paper = {
        "global_data_shards64_s": wall(17, 64 * t_ep, o, 100, 64 * t_ep, start=start),
        "global_data_shards10_s": wall(99, 10 * t_ep, o, 100, 10 * t_ep, start=start),
        "global_data_one_worker_s": 984 * t_ep,
        "bc_teacher_episodes_s": wall(94, t_teacher, o, 100, t_teacher, start=start),
        "bc_teacher_one_worker_s": 94 * t_teacher,
        "local_eval_runs": 90,
        "local_eval_s": wall(90, t_suite, o, 100, max(suites.values()), d, start),
        "local_eval_one_worker_s": 90 * t_suite,
        "ppo_8_actors_s": ppo_fit["wall_s"](200_000, 8, 8),
        "ppo_one_process_s": ppo_fit["wall_s"](200_000, 8, 0),
    }
    t_eval = r["evaluation"]["local_1"]["wall_s"] / r["evaluation"]["tasks"]
    check = {  # local: a pool started per call (first_map_s); Ray: warm workers
        f"{job}_{kind}_2": {
            "predicted_s": wall(n, t, r["overhead"][f"{kind}_2"]["per_task_ms"] / 1e3, 2, t)
            + (r["overhead"]["local_2"]["first_map_s"] if kind == "local" else 0.0),
            "measured_s": r[job][f"{kind}_2"]["wall_s" if kind == "local" else "warm_s"],
        }
        for job, n, t in (
            ("evaluation", r["evaluation"]["tasks"], t_eval),
            ("data", r["data"]["tasks"], r["data"]["local_1"]["wall_s"] / r["data"]["tasks"]),
        )
        for kind in ("local", "ray")
    }
    return {
        "ppo": {k: v for k, v in ppo_fit.items() if k != "wall_s"},
        "fit_check_2_workers": check,
        "ray_overhead_s_per_task": o,
        "ray_start_s": start,
        "barn_s_per_run": t_barn,
        "barn_s_per_run_max": max(barn.values()),
        "caller_s_per_run": d,
        "barn_250x4x2x10": {
            "runs": runs,
            "one_worker_s": runs * t_barn,
            "workers_100_s": wall(runs, t_barn, o, 100, max(barn.values()), d, start),
            "caller_bound_s": runs * d,
        },
        "paper_preset": paper,
    }


PARTS = ("overhead", "evaluation", "data", "ppo")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--smoke", action="store_true", help="everything at its smallest (seconds; numbers mean nothing)"
    )
    parser.add_argument("--only", help=f"comma-separated parts of {PARTS} (default all, and the model)")
    parser.add_argument("--worlds", type=int, default=6, help="BARN worlds of the evaluation (default 6: 48 runs)")
    parser.add_argument("--json", type=Path, help="write the results here")
    parser.add_argument("--refit", type=Path, help="recompute the model of a results JSON (in place); measure nothing")
    args = parser.parse_args()
    if args.refit:
        r = json.loads(args.refit.read_text())
        r["model"] = model(r)
        args.refit.write_text(json.dumps(r, indent=1))
        print(json.dumps(r["model"], indent=1))
        return
    small = args.smoke
    parts = args.only.split(",") if args.only else PARTS
    if set(parts) - set(PARTS):
        parser.error(f"--only takes {PARTS}")
    r: dict[str, Any] = {"cpus": os.cpu_count(), "load_start": os.getloadavg()}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if "overhead" in parts:
            print("per-task overhead", file=sys.stderr)
            r["overhead"] = bench_overhead(10 if small else 400)
        if "evaluation" in parts:
            print("evaluation (BARN)", file=sys.stderr)
            trials = barn_trials(1 if small else args.worlds)
            r["barn_per_run_s"] = per_task(trials)  # first: this process is warm for the local 1-worker run
            r["evaluation"] = bench_evaluation(trials, folder)
            r["write_s_per_run"] = bench_write(trials[0], folder, 2 if small else 20)
            suite_trials = [
                t for s in ("static", "obstacle", "random") for t in build_trials(s, ["dwa", "bc", "ppo"], 1, 0)
            ]
            r["paper_suite_per_run_s"] = per_task(suite_trials[:2] if small else suite_trials)
        if "data" in parts:
            print("data generation (paper shards)", file=sys.stderr)
            r["data"] = bench_data(small, folder)
            r["teacher"] = bench_teacher(1 if small else 4)
        if "ppo" in parts:
            print("PPO", file=sys.stderr)
            r["ppo"] = bench_ppo(256 if small else 4096, folder)
    r["load_end"] = os.getloadavg()
    if set(parts) == set(PARTS):
        r["model"] = model(r)
    text = json.dumps(r, indent=1)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
