"""DWA cycle time and simulator throughput, side by side with peers.

    python benchmarks/bench_dwa_sim.py [--cycles 300] [--envs 16] [--steps 200]

1. One DWA control cycle (63 candidates, 1.7 s horizon, obstacle cost from a 360-beam scan) at
   states recorded along the `obstacle` scenario: navlearn's DWAPlanner against a scalar
   implementation of the same cycle (benchmarks/scalar_dwa.py, Python loops), which must pick
   the same candidate.
2. Simulator steps per second with a 360-beam lidar on a 10 x 10 m world with 20 circles of 0.2 m
   (random, seeded): navlearn batched over --envs robots (lidar + motion + collision, and the
   same plus the DWA features of every robot each step) against ir-sim (PyPI `ir-sim`) on the
   equivalent world, when it is installed. Variants: the `realistic` realism profile (its base:
   latency, motor lag, wheel errors and odometry, batched in one kernel; the LDS-01 lidar with
   range-dependent noise and dropouts), and --walkers pedestrians (social force, stepped once per
   period, walking between random points and yielding to robot 0) that occlude every robot's
   lidar and count in its collision check.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.dwa.selector import valid_argmin
from navlearn.control.kinematics import TURTLEBOT3_BURGER
from navlearn.maps import GridMap
from navlearn.navigation import NavigatorConfig
from navlearn.sim.drive import drive_period
from navlearn.sim.episode import EpisodeConfig, run_episode
from navlearn.sim.lidar import Lidar
from navlearn.sim.movers import Movers, MoverSet, Pedestrian
from navlearn.sim.realism import realism_profile
from navlearn.sim.robot import step_robots
from navlearn.sim.scenarios import load_scenario
from navlearn.sim.world import Obstacle, World
from scalar_dwa import scalar_cycle  # noqa: E402  (benchmarks/ is the working directory's sibling)


def recorded_states(n: int) -> list[tuple[DWAPlanner, RobotState, Scan]]:
    """(planner, state, scan) at n cycles along the obstacle scenario driven by DWA."""
    planner = DWAPlanner()
    out: list[tuple[DWAPlanner, RobotState, Scan]] = []
    run_episode(
        load_scenario("obstacle"),
        planner,
        seed=0,
        config=EpisodeConfig(NavigatorConfig(replan_period=0.0)),
        on_cycle=lambda s, scan, _: out.append((planner, s, scan)),
    )
    return out[:n]


def bench_dwa(n_cycles: int) -> dict[str, float]:
    """Each implementation runs over all recorded states in turn (interleaving them per state
    would leave the fast one with caches the slow one just evicted)."""
    states = recorded_states(n_cycles)
    ours, scalar, choices = [], [], []
    for planner, state, scan in states:
        t0 = time.perf_counter()
        cycle = planner.evaluate(state, scan)
        index = valid_argmin(cycle.score, cycle.valid)
        ours.append(time.perf_counter() - t0)
        choices.append((index, cycle.target, planner._track(state.pose[:2])[1]))
    agree = 0
    for (planner, state, scan), (index, target, window) in zip(states, choices, strict=True):
        t0 = time.perf_counter()
        ref = scalar_cycle(planner, state, scan, target, window)
        scalar.append(time.perf_counter() - t0)
        agree += int(ref == index)
    mo, ms = 1e3 * statistics.median(ours), 1e3 * statistics.median(scalar)
    print(f"DWA cycle over {len(states)} recorded states of the obstacle scenario (median ms):")
    print("| implementation | median ms | speed-up |")
    print("|---|---|---|")
    print(f"| navlearn DWAPlanner | {mo:.3f} | {ms / mo:.0f}x |")
    print(f"| scalar Python loops (same cycle) | {ms:.1f} | 1x |")
    print(f"same choice in {agree} of {len(states)} cycles")
    return {"dwa_cycle_ms": mo, "scalar_cycle_ms": ms, "same_choice": agree / len(states)}


def clutter_world(seed: int = 0) -> tuple[World, list[tuple[float, float]]]:
    rng = np.random.default_rng(seed)
    centres = [tuple(rng.uniform(1, 9, 2)) for _ in range(20)]
    known = GridMap(np.zeros((200, 200), np.int8), 0.05)
    return World(known, [Obstacle("circle", float(x), float(y), radius=0.2) for x, y in centres]), centres


def walkers(world: World, n: int, rng: np.random.Generator) -> Movers:
    """n pedestrians walking back and forth between two random points 0.4 m clear of obstacles."""
    centres = world.known.cell_to_world(np.argwhere(np.ones(world.known.shape, bool)))
    free = centres[world.clearance(centres) > 0.4]
    peds = tuple(Pedestrian(tuple(map(tuple, free[rng.integers(len(free), size=2)]))) for _ in range(n))
    return Movers(MoverSet(peds), world.true_occupied, world.spec)


def bench_variants(n_envs: int, n_steps: int, n_walkers: int) -> dict[str, float]:
    """Robot-steps/s of the realistic simulator, and of either with walkers (the ideal one without
    them is `bench_sim`'s "navlearn")."""
    world, _ = clutter_world()
    prof = TURTLEBOT3_BURGER
    realism = realism_profile("realistic")
    act, robot_realism = realism.actuation, realism.robot(prof.name)
    real_lidar = Lidar(robot_realism.lidar, world.true_occupied, world.spec)
    rng = np.random.default_rng(1)
    free = np.argwhere(~world.true_occupied)
    poses = np.zeros((n_envs, 3))
    poses[:, :2] = world.known.cell_to_world(free[rng.integers(len(free), size=n_envs)])
    cmd = np.tile([0.15, 0.3], (n_envs, 1))
    limits = np.array([prof.acc_v, prof.acc_w])
    history_len = int(np.ceil(act.latency / prof.dt + 1e-9)) + 1
    results = {}
    for realistic in (False, True):
        for with_walkers in (False, True) if realistic else (True,):
            movers = walkers(world, n_walkers, np.random.default_rng(2)) if with_walkers else None
            p_, v_, est = poses.copy(), np.zeros((n_envs, 2)), poses.copy()
            history = np.zeros((n_envs, history_len, 2))
            wheels = 1.0 + rng.normal(0.0, act.wheel_scale_std, (n_envs, 2))
            lidar = real_lidar if realistic else world.lidar
            t0 = time.perf_counter()
            for _ in range(n_steps):
                discs = movers.discs() if movers is not None else None
                lidar.scan(p_, rng, discs)
                if realistic:
                    history = np.roll(history, 1, axis=1)
                    history[:, 0] = prof.clip_command(cmd)
                    slip = wheels * (1.0 + rng.normal(0.0, act.slip_std, (n_envs, 2)))
                    drive_period(p_, est, v_, history, slip, limits, robot_realism.track_width, act.latency,
                                 act.motor_tau, prof.dt, prof.substeps)  # fmt: skip
                else:
                    p_, v_ = step_robots(prof, p_, v_, cmd)
                hits = world.collides(p_[:, :2], prof.radius)
                if movers is not None:
                    v = v_[0, 0]
                    agent = np.array([p_[0, 0], p_[0, 1], v * np.cos(p_[0, 2]), v * np.sin(p_[0, 2]), prof.radius])
                    movers.step(prof.dt, agent)
                    gaps = np.hypot(*(p_[:, None, :2] - movers.pos[None]).transpose(2, 0, 1)) - movers.radii
                    hits |= (gaps < prof.radius).any(axis=1)
            name = ("navlearn, realistic" if realistic else "navlearn") + (
                f" + {n_walkers} walkers" if with_walkers else ""
            )
            results[name] = n_envs * n_steps / (time.perf_counter() - t0)
    return results


def bench_sim(n_envs: int, n_steps: int) -> dict[str, float]:
    world, _ = clutter_world()
    prof = TURTLEBOT3_BURGER
    rng = np.random.default_rng(1)
    free = np.argwhere(~world.true_occupied)
    poses = np.zeros((n_envs, 3))
    poses[:, :2] = world.known.cell_to_world(free[rng.integers(len(free), size=n_envs)])
    vel = np.zeros((n_envs, 2))
    cmd = np.tile([0.15, 0.3], (n_envs, 1))
    results = {}
    for with_dwa in (False, True):
        planners = [DWAPlanner() for _ in range(n_envs)]
        for p in planners:
            p.set_plan(np.array([[1.0, 1.0], [9.0, 9.0]]))
        p_, v_ = poses.copy(), vel.copy()
        world.lidar.scan(p_, rng)
        t0 = time.perf_counter()
        for _ in range(n_steps):
            ranges = world.lidar.scan(p_, rng)
            if with_dwa:
                for i, p in enumerate(planners):
                    p.evaluate(RobotState(p_[i], v_[i]), Scan(ranges[i], world.lidar.angles))
            p_, v_ = step_robots(prof, p_, v_, cmd)
            world.collides(p_[:, :2], prof.radius)
        results["navlearn + DWA features" if with_dwa else "navlearn"] = n_envs * n_steps / (time.perf_counter() - t0)
    return results


IRSIM_WORLD = """
world:
  {{height: 10, width: 10, step_time: 0.1, sample_time: 0.1, offset: [0, 0], collision_mode: 'stop',
   control_mode: 'auto'}}
robot:
  - kinematics: {{name: 'diff'}}
    shape: {{name: 'circle', radius: 0.105}}
    state: [0.5, 0.5, 0]
    goal: [9, 9, 0]
    vel_max: [0.22, 2.84]
    sensors:
      - {{name: 'lidar2d', range_min: 0.12, range_max: 3.5, angle_range: 6.283185, number: 360, noise: True, std: 0.01}}
obstacle:
{obstacles}
"""


def bench_irsim(n_steps: int) -> float | None:
    try:
        import irsim
    except ImportError:
        return None
    import tempfile

    _, centres = clutter_world()
    obstacles = "\n".join(
        f"  - {{shape: {{name: 'circle', radius: 0.2}}, state: [{x:.3f}, {y:.3f}, 0]}}" for x, y in centres
    )
    with tempfile.TemporaryDirectory() as folder:  # ir-sim reads its world from a file, once
        world = Path(folder) / "world.yaml"
        world.write_text(IRSIM_WORLD.format(obstacles=obstacles))
        env = irsim.make(str(world), display=False)
    for _ in range(5):
        env.step()
    t0 = time.perf_counter()
    for _ in range(n_steps):
        env.step()
        env.get_lidar_scan()
    return n_steps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=300)
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--json", type=Path, help="also write the results as JSON")
    parser.add_argument("--walkers", type=int, default=10)
    args = parser.parse_args()
    results: dict[str, object] = {"dwa": bench_dwa(args.cycles)}
    print()
    rates = bench_sim(args.envs, args.steps)
    bench_variants(args.envs, 5, args.walkers)  # compile the kernels first
    rates |= bench_variants(args.envs, args.steps, args.walkers)
    irsim_rate = bench_irsim(args.steps)
    print(f"Simulator throughput, 360-beam lidar, {args.envs} robots batched (steps/s, robot-steps):")
    print("| simulator | steps/s | vs ir-sim |")
    print("|---|---|---|")
    for name, rate in rates.items():
        ratio = f"{rate / irsim_rate:.1f}x" if irsim_rate else "n/a"
        print(f"| {name} | {rate:.0f} | {ratio} |")
    print(f"| ir-sim | {irsim_rate:.0f} | 1x |" if irsim_rate else "| ir-sim | not installed | |")
    results["sim_steps_per_s"] = {**rates, "ir-sim": irsim_rate}
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
