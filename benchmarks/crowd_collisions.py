"""Who walks into the robot: every collision with a person in a people's suite, replayed.

    python benchmarks/crowd_collisions.py [--suite crowd] [--walkers mixed] [--controller dwa] [--model FILE]
                                          [--runs 20] [--seed 0] [--realism realistic] [--movers lidar]
                                          [--dwa-config paper|motion|FILE] [--config FILE]

Runs the suite's trials as `navlearn evaluate local` does (the same scenarios, seeds and
outcomes) and, for each run that ends touching a person, prints the robot's mean speed over its
last 0.5 s, whether that person is `distracted` (never notices the robot), and the bearing of
the person from the robot's heading one second before contact (0: straight ahead, +-180:
behind). A collision from behind at walking speed is out of a slow robot's reach, whatever its
local planner; a head-on one is not.
"""

from __future__ import annotations

import argparse

import numpy as np

from navlearn.cli.common import (
    add_episode_config_options,
    add_realism_option,
    episode_config_from_args,
    realism_from_args,
)
from navlearn.evaluation.runner import build_trials, scenario_for
from navlearn.sim.episode import EpisodeRecord, run_episode


def contact(record: EpisodeRecord, distracted: list[bool]) -> tuple[float, bool, float]:
    """(robot speed over the last 0.5 s [m/s], whether the nearest person at the end is
    distracted, that person's bearing from the robot's heading 1 s before [deg])."""
    dt = float(np.diff(record.times).mean())
    last = max(1, round(0.5 / dt))
    steps = np.hypot(*np.diff(record.poses[-last - 1 :, :2], axis=0).T)
    speed = float(steps.sum() / (record.times[-1] - record.times[-last - 1]))
    gaps = np.hypot(*(record.people[-1, :, :2] - record.poses[-1, None, :2]).T) - record.people[-1, :, 2]
    person = int(np.argmin(gaps))
    before = max(0, len(record.times) - 1 - round(1.0 / dt))
    dx, dy = record.people[before, person, :2] - record.poses[before, :2]
    bearing = (np.degrees(np.arctan2(dy, dx) - record.poses[before, 2]) + 180.0) % 360.0 - 180.0
    return speed, distracted[person], float(bearing)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", default="crowd", choices=["dynamic", "crowd"])
    parser.add_argument("--walkers", default="mixed")
    parser.add_argument("--controller", default="dwa")
    parser.add_argument("--model", help="model file of a learned controller")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    add_realism_option(parser)
    add_episode_config_options(parser)  # --config, --dwa-config, --movers
    parser.set_defaults(realism="realistic", movers="lidar")
    args = parser.parse_args()
    trials = build_trials(
        args.suite,
        [args.controller],
        args.runs,
        args.seed,
        models={args.controller: args.model} if args.model else None,
        config=episode_config_from_args(args),
        realism=realism_from_args(args),
        walkers=args.walkers,
    )
    hits = []
    for trial in trials:
        scenario = scenario_for(trial)
        record = run_episode(
            scenario,
            controller=trial.controller,
            seed=trial.seed,
            model=trial.model or None,
            config=trial.config,
            realism=trial.realism,
        )
        if not record.mover_collision:
            print(f"{trial.key}: {record.outcome}")
            continue
        speed, distracted, bearing = contact(record, [p.distracted for p in scenario.movers.pedestrians])
        hits.append((speed, distracted, bearing))
        print(
            f"{trial.key}: person hit at {record.times[-1]:.1f} s, robot at {speed:.2f} m/s, "
            f"person distracted: {distracted}, bearing 1 s before {bearing:+.0f} deg"
        )
    if hits:
        bearings = np.abs([h[2] for h in hits])
        ahead, side = int((bearings <= 45).sum()), int(((bearings > 45) & (bearings <= 90)).sum())
        print(
            f"{len(hits)} of {len(trials)} runs hit a person: {sum(h[1] for h in hits)} distracted; "
            f"bearing within 45 deg {ahead}, 45-90 {side}, beyond 90 (side or behind) {len(hits) - ahead - side}"
        )


if __name__ == "__main__":
    main()
