"""`navlearn demo`: the whole method on its built-in default, in under two minutes on a 2-core CPU.

1. Global planners on the shipped TurtleBot3 world map: the cost-aware A* expert and the shipped
   neural planner (onnxruntime when installed) on the demo's start-goal pair and on `PAIRS`
   seeded random pairs (success, length, runtime).
2. The closed loop on the paper's static and obstacle scenarios: the conventional DWA and the
   learned DWA (the shipped BC and PPO models), each behind A* and behind the neural planner
   (neural+ppo is the paper's whole system), `RUNS` paired seeded runs each (the paper's
   metrics, mean +- std).
3. An animated GIF of the learned DWA (PPO) in the obstacle scenario.
4. Among people: the `dynamic` suite (the static and obstacle scenarios with up to 2-8 walkers, who
   give way to the robot as to another person), the DWA, the DWA that sees motion (`dwa_dynamic`
   on the lidar tracker's estimates) and PPO, `PEOPLE_RUNS` paired runs per base scenario, with the
   people's metrics, their tracks in the figure and a GIF among them.
5. A report: `report.html` (self-contained, figures embedded) and `report.md` beside the PNGs,
   with each metric's definition, the seeds, the commands that regenerate every number, the
   package version and the git commit; `summary.json` with the numbers.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from navlearn.atomic import write_text
from navlearn.evaluation import global_planners as gp
from navlearn.evaluation.records import PAIRED_METRICS, Outcome, RunResult, aggregate, paired_values
from navlearn.evaluation.report import (
    IDEAL_ZERO,
    metric_definitions,
    summary_table,
    write_figures,
    write_outputs,
)
from navlearn.evaluation.runner import build_trials, run_trial, scenario_for
from navlearn.maps import Costmap, resolve_map
from navlearn.navigation.navigator import NavigatorConfig
from navlearn.paths import claim_folder
from navlearn.planning.base import PlanResult
from navlearn.registry import make_global_planner
from navlearn.report import Section, definitions_table, run_meta, write_report
from navlearn.sim.episode import EpisodeConfig, run_episode
from navlearn.sim.render import save_episode_animation
from navlearn.sim.scenarios import load_scenario
from navlearn.viz import save_plan_figure

DEMO_MAP = "turtlebot3_world"
DEMO_START = (-2.0, -0.5)
"""Start [m], west of the pillar field."""
DEMO_GOAL = (1.9, 0.6)
"""Goal [m], on the east side, between pillars."""
ROBOT_RADIUS = 0.105
"""TurtleBot3 Burger radius [m]; the costmap keeps Nav2's default inflation (0.55 m, 3.0 / m)."""
PAIRS = 50
"""Random start-goal pairs on the demo map."""
PAIR_SEED = 0
SCENARIOS = ("static", "obstacle")
CONTROLLERS = ("dwa", "bc", "ppo")
GLOBAL_PLANNERS = ("astar", "neural_fallback")
"""The global planners of the closed loop: the neural one as deployed (the ROS node's choice), with
A* answering when its rollout fails; the report gives the share of plans A* answered."""
RUNS = 10
"""Seeded runs per scenario and controller (seeds FIRST_SEED .. FIRST_SEED + RUNS - 1)."""
FIRST_SEED = 0
ANIMATED = ("obstacle", "ppo", 0)
"""(scenario, controller, seed) of the animated run."""
PEOPLE_SUITE = "dynamic"
PEOPLE_CONTROLLERS = ("dwa", "dwa_dynamic", "ppo")
PEOPLE_RUNS = 3
"""Runs per base scenario of the people's suite (seeds FIRST_SEED .. FIRST_SEED + PEOPLE_RUNS - 1,
each a different crowd of 2 + seed mod 7 walkers)."""
PEOPLE_CONFIG = EpisodeConfig(navigation=NavigatorConfig(movers="lidar"))
"""The loop of the people's runs: the lidar tracker feeds the planners that take movers (`dwa_dynamic`)."""
PEOPLE_ANIMATED = "dwa_dynamic"
"""The controller whose run among people is shown in the figures and the GIF: the run of it that
came closest to a person (a run chosen by seed could show nobody near the robot)."""
HEADLINE = (
    ("Success rate (%)", "success_rate", 100.0),
    ("Time to goal (s)", "time_to_goal_s", 1.0),
    ("Path length (m)", "path_length_m", 1.0),
    ("RMS jerk linear (m/s^3)", "rms_jerk_linear", 1.0),
    ("RMS jerk angular (rad/s^3)", "rms_jerk_angular", 1.0),
    ("Tracking RMSE (m)", "tracking_rmse_m", 1.0),
    ("Tracking RMSE to the plan in force (m)", "plan_tracking_rmse_m", 1.0),
)
"""The rows of the learned-vs-DWA comparison: label, summary key, scale."""


def run_demo(out: Path) -> int:
    """Run the demo into `out`; 0 when both planners solve the demo pair and the runs behind A*
    show a working stack (`astar_runs_ok`), else 1. Runs behind the neural planner that miss the
    goal are reported, not an error: they measure the neural planner in closed loop."""
    t0 = time.perf_counter()
    out = claim_folder(out, "demo")  # another command's run, or a file, fails here, before any work
    command = f"navlearn demo --out {out}"
    meta = run_meta(command)
    print(f"navlearn demo (navlearn {meta['navlearn version']}, commit {meta['git commit']}); writing to {out}")
    sections, files, numbers = [], [], {}
    section, plans_ok, numbers["global_planners"] = _global_planners(out)
    sections.append(section)
    files.append(section.figures[0])
    runs_ok = True
    numbers["local_planners"] = {}
    for name in SCENARIOS:
        section, written, summary, ok = _local_planners(out, name)
        sections.append(section)
        files += written
        numbers["local_planners"][name] = summary
        runs_ok &= ok
    section, numbers["animation"] = _animation(out)
    sections.append(section)
    files += section.figures
    section, written, numbers["people"] = _people(out)
    sections.append(section)
    files += written
    sections += [_definitions(), _reproduce(out)]
    meta |= {
        "seeds": f"lidar noise {FIRST_SEED}..{FIRST_SEED + RUNS - 1} per scenario and controller, "
        f"{FIRST_SEED}..{FIRST_SEED + PEOPLE_RUNS - 1} among people; start-goal pairs {PAIR_SEED}",
        "robot, world": "each scenario's own robot (the TurtleBot3 Burger); the ideal realism profile; the "
        "navigation loop's defaults (the progress check on)",
        "wall time": f"{time.perf_counter() - t0:.0f} s",
    }
    files.append(write_text(out / "summary.json", json.dumps({"meta": meta, **numbers}, indent=1)))
    html_path, md_path = write_report(out, "navlearn demo report", sections, meta)
    print(f"\nwrote ({time.perf_counter() - t0:.0f} s):")
    for path, what in [(html_path, "the report, figures embedded (open it in a browser)"), (md_path, "as Markdown")]:
        print(f"  {path}  {what}")
    for path in files:
        print(f"  {path}")
    return 0 if plans_ok and runs_ok else 1


def _global_planners(out: Path) -> tuple[Section, bool, dict[str, Any]]:
    """A* and the neural planner on the demo pair (table and figure) and on PAIRS random pairs."""
    from navlearn.planning.neural.deploy import OnnxFastNet
    from navlearn.planning.neural.planner import NeuralPlanner

    grid = resolve_map(DEMO_MAP)
    costmap = Costmap.from_grid(grid, robot_radius=ROBOT_RADIUS)
    planners: dict[str, Any] = {name: make_global_planner(name) for name in ("astar", "neural")}
    neural = planners["neural"]
    assert isinstance(neural, NeuralPlanner)
    backend = "onnxruntime" if isinstance(neural.model, OnnxFastNet) else "torch"
    print(
        f"\nGlobal planners on {DEMO_MAP} ({grid.shape[1]}x{grid.shape[0]} cells at {grid.resolution} m): "
        f"cost-aware A* and the shipped neural planner ({backend})"
    )
    for planner in planners.values():
        planner.plan(costmap, DEMO_START, DEMO_GOAL)  # the first call compiles (or loads) kernels, opens the session
    results: dict[str, PlanResult] = {name: p.plan(costmap, DEMO_START, DEMO_GOAL) for name, p in planners.items()}
    pair = _pair_table(results)
    records = gp.run_pairs([costmap], planners, PAIRS, PAIR_SEED)
    summary = gp.summarise(records)
    title = f"{PAIRS} random start-goal pairs on {DEMO_MAP}, seed {PAIR_SEED}"
    table = gp.results_table(title, summary)
    print(pair + "\n" + table)
    figure = save_plan_figure(
        out / "plan.png",
        costmap,
        {"A*": results["astar"], "neural": results["neural"]},
        DEMO_START,
        DEMO_GOAL,
        title=f"{DEMO_MAP}: A* (red) and the neural planner (blue)",
    )
    text = (
        f"The shipped map `{DEMO_MAP}` on its Nav2 costmap (robot radius {ROBOT_RADIUS} m, inflation 0.55 m, "
        "cost scaling 3.0 / m). A* is the cost-aware expert (cost weight 3.0, turn weight 0.5); the neural "
        f"planner is the shipped fast model ({backend} backend, backtrack {neural.backtrack}, "
        f"{neural.tries} symmetries, no A* fallback). "
        "Times are wall times of one plan call after a warm-up call.\n\n"
        f"The demo pair, start {DEMO_START} m, goal {DEMO_GOAL} m:\n\n{pair}\n{table}"
    )
    ok = all(r.ok for r in results.values())
    numbers = {
        "map": DEMO_MAP,
        "start": DEMO_START,
        "goal": DEMO_GOAL,
        "backend": backend,
        "demo_pair": {k: r.to_dict(include_path=False) for k, r in results.items()},
        "random_pairs": summary,
    }
    return Section("Global planners: A* and the neural planner", text, [figure]), ok, numbers


def _pair_table(results: dict[str, PlanResult]) -> str:
    lines = ["| Planner | Status | Length (m) | Time (ms) | Expansions / rollout steps |", "|---|---|---|---|---|"]
    for name, r in results.items():
        length = f"{r.length_m:.2f}" if r.ok else "-"
        lines.append(f"| {name} | {r.status.name} | {length} | {1e3 * r.runtime_s:.2f} | {r.expansions} |")
    return "\n".join(lines) + "\n"


def _local_planners(out: Path, name: str) -> tuple[Section, list[Path], dict[str, Any], bool]:
    """RUNS paired runs of each controller on scenario `name`: tables, per-run files, figures."""
    from tqdm import tqdm

    trials = build_trials(name, CONTROLLERS, RUNS, FIRST_SEED, global_planners=GLOBAL_PLANNERS)
    results = [run_trial(t) for t in tqdm(trials, desc=f"{name} runs", unit="run", leave=False)]
    summary = aggregate(results)
    folder = out / name
    written = write_outputs(folder, name, results, summary)
    figures = write_figures(folder, scenario_for(trials[0]), results)
    table, ratios = summary_table(name, summary), _ratio_table(summary, results)
    print(
        f"\nThe {name} scenario: DWA and the learned DWA (BC, PPO) behind A* and the neural planner, "
        f"seeds {FIRST_SEED}..{FIRST_SEED + RUNS - 1}"
    )
    print(ratios + "\n" + table)
    text = (
        f"The paper's {name} scenario, {RUNS} paired runs per planner pair (the same map, start, goal, obstacles "
        f"and lidar-noise seeds {FIRST_SEED}..{FIRST_SEED + RUNS - 1}); `dwa` is the conventional DWA, `bc` and "
        "`ppo` the learned DWA with the shipped behaviour-cloning and PPO-refined models, all behind the A* expert; "
        "`neural_fallback+...` the same behind the shipped neural global planner as deployed, with A* answering "
        "when its rollout fails (`neural_fallback+ppo` is the paper's whole system; the row 'Global plans by the "
        "fallback' says how often A* answered). Figures: the first run of each pair.\n\n"
        "Headline, means and each pair's ratio to A*+DWA (success: the difference in points; time and path "
        f"length: over the runs both reached):\n\n{ratios}\n{table}"
    )
    failed = [f"{r.planners} seed {r.seed}: {r.outcome.value}" for r in results if not r.succeeded]
    if failed:
        print(f"runs that did not reach the goal: {'; '.join(failed)}")
    section = Section(f"Local planners: the {name} scenario", text, figures)
    return section, [*written, *figures], summary, astar_runs_ok(results)


def astar_runs_ok(results: list[RunResult]) -> bool:
    """Whether the runs behind A* show a working stack: none collides or finds no path (on the
    scenario's known, solvable map either is a defect) and each local planner reaches the goal in
    at least half of its runs. A timeout is a measured outcome, not a defect: the stall recovery
    leaves A*+DWA one timeout in the obstacle scenario (README, "The progress check")."""
    behind = [r for r in results if r.global_planner == "astar"]
    if any(r.outcome in (Outcome.COLLISION, Outcome.NO_PATH) for r in behind):
        return False
    return all(
        2 * sum(r.succeeded for r in behind if r.planners == name) >= sum(r.planners == name for r in behind)
        for name in {r.planners for r in behind}
    )


def _ratio_table(summary: dict[str, dict[str, Any]], results: list[RunResult]) -> str:
    """HEADLINE metrics: each controller's mean and, for the others, the ratio to the DWA's (for the
    success rate, the difference in percentage points; for time and path length, the ratio of the
    means over the runs both reached, with their number: each mean alone is over its own successes)."""
    names = list(summary)
    head = [*names, *(f"{n} / dwa" for n in names if n != "dwa")]
    lines = ["| Metric | " + " | ".join(head) + " |", "|---" * (len(head) + 1) + "|"]
    for label, key, scale in HEADLINE:
        means = {n: summary[n].get(key) for n in names}
        cells = ["n/a" if m is None else f"{scale * m:.4g}" for m in means.values()]
        base = means.get("dwa")
        for n in names:
            if n == "dwa":
                continue
            m = means[n]
            if key == "success_rate":  # a ratio of rates reads 1.11x for one run in ten
                cells.append("n/a" if m is None or base is None else f"{scale * (m - base):+.0f} points")
            elif key in PAIRED_METRICS:
                pairs = paired_values(results, n, "dwa", PAIRED_METRICS[key])
                mine, theirs = (sum(v) for v in zip(*pairs, strict=True)) if pairs else (0.0, 0.0)
                cells.append(f"{mine / theirs:.2f}x ({len(pairs)} runs)" if theirs else "n/a")
            else:
                cells.append("n/a" if m is None or not base else f"{m / base:.2f}x")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _animation(out: Path) -> tuple[Section, dict[str, Any]]:
    scenario_name, controller, seed = ANIMATED
    scenario = load_scenario(scenario_name)
    record = run_episode(scenario, controller=controller, seed=seed, keep_scans=True)
    gif = save_episode_animation(out / f"{scenario_name}_{controller}.gif", scenario, record, fps=10, max_frames=120)
    duration = len(record.poses) * record.dt
    print(
        f"\nAnimation: {controller} in the {scenario_name} scenario, seed {seed}: {record.outcome} after "
        f"{duration:.1f} s ({gif.stat().st_size / 1e6:.1f} MB)"
    )
    text = (
        f"The learned DWA (`{controller}`) in the {scenario_name} scenario, seed {seed}: {record.outcome} after "
        f"{duration:.1f} s, {record.replans} re-plans. The robot (footprint and heading), its trail, the plan it "
        "follows (dashed red; A* re-plans every 1 s on the map plus the lidar returns seen so far, so the unmapped "
        "obstacles in purple are planned around) and the lidar returns of each cycle (cyan), at most 120 frames "
        "played at 10 frames per second."
    )
    numbers = {"scenario": scenario_name, "controller": controller, "seed": seed, "outcome": record.outcome}
    return Section("Animation: the learned DWA in the obstacle scenario", text, [gif]), numbers


def _people(out: Path) -> tuple[Section, list[Path], dict[str, Any]]:
    """The people's suite: paired runs of PEOPLE_CONTROLLERS, table, figures and a GIF of one run."""
    from tqdm import tqdm

    trials = build_trials(PEOPLE_SUITE, PEOPLE_CONTROLLERS, PEOPLE_RUNS, FIRST_SEED, config=PEOPLE_CONFIG)
    results = [run_trial(t) for t in tqdm(trials, desc="runs among people", unit="run", leave=False)]
    summary = aggregate(results)
    folder = out / PEOPLE_SUITE
    written = write_outputs(folder, PEOPLE_SUITE, results, summary)
    controller = PEOPLE_ANIMATED
    runs = [r for r in results if r.controller == controller and r.min_people_distance_m is not None]
    closest = min(runs, key=lambda r: r.min_people_distance_m or 0.0)
    shown = next(t for t in trials if t.controller == controller and (t.key, t.seed) == (closest.key, closest.seed))
    scenario = scenario_for(shown)
    figures = write_figures(folder, scenario, [r for r in results if r.key == shown.key])
    record = run_episode(scenario, controller=controller, seed=shown.seed, keep_scans=True, config=PEOPLE_CONFIG)
    gif = save_episode_animation(out / f"people_{controller}.gif", scenario, record, fps=10, max_frames=120)
    table = summary_table(PEOPLE_SUITE, summary)
    print(
        f"\nAmong people ({PEOPLE_SUITE} suite, {len(trials) // len(PEOPLE_CONTROLLERS)} scenarios, "
        f"seeds {FIRST_SEED}..{FIRST_SEED + PEOPLE_RUNS - 1} per base scenario; GIF: {controller} on {shown.key}, "
        f"{record.outcome})\n{table}"
    )
    text = (
        f"The `{PEOPLE_SUITE}` suite: the paper's static and obstacle scenarios with 2 to 8 pedestrians asked "
        "for (fewer where no more fit) driven by the social-force model, crossing and walking the robot's route; "
        f"they give way to the robot as to another person. {PEOPLE_RUNS} paired runs per base scenario (seeds "
        f"{FIRST_SEED}..{FIRST_SEED + PEOPLE_RUNS - 1}, each seed its own crowd). `dwa` and `ppo` see people only "
        "as lidar returns; `dwa_dynamic` adds the dynamic critic over the lidar tracker's estimates of their "
        "positions and velocities (constant-velocity prediction over the rollout). The figures are the runs on "
        f"`{shown.key}` with the people's tracks in grey; the GIF is `{controller}` on it ({record.outcome} after "
        f"{len(record.poses) * record.dt:.1f} s), people as grey discs.\n\n{table}"
    )
    numbers = {"suite": PEOPLE_SUITE, "summary": summary, "animated": {"key": shown.key, "outcome": record.outcome}}
    section = Section("Among people: the dynamic suite", text, [*figures, gif])
    return section, [*written, *figures, gif], numbers


def _definitions() -> Section:
    text = (
        "Local planners (one row per metric in the scenario tables; cells are mean +- std (n) over the n runs a metric "
        "is over (the successful ones for path length and time to goal), or "
        f"{IDEAL_ZERO!r} for a metric that the ideal simulator makes 0):\n\n"
        + definitions_table(metric_definitions(*SCENARIOS, PEOPLE_SUITE))
        + "\nGlobal planners (columns of the random-pairs table; the demo pair's table gives one plan's status, "
        "length, wall time and A* expansions or neural rollout steps):\n\n"
        + definitions_table(gp.METRIC_DEFINITIONS, header="Column")
    )
    return Section("Metric definitions", text)


def _reproduce(out: Path) -> Section:
    seeds = f"--runs {RUNS} --seed {FIRST_SEED}"
    start, goal = ",".join(map(str, DEMO_START)), ",".join(map(str, DEMO_GOAL))
    text = (
        "Every number here comes from seeded runs; wall times vary with the machine. The whole report:\n\n"
        f"```bash\nnavlearn demo --out {out}\n```\n\n"
        "Its parts, one command each (the same seeds and settings):\n\n"
        "```bash\n"
        f"navlearn plan --map {DEMO_MAP} --start {start} --goal {goal}                    # A* on the demo pair\n"
        f"navlearn plan --map {DEMO_MAP} --start {start} --goal {goal} --planner neural   # the neural planner\n"
        f"navlearn evaluate global --maps {DEMO_MAP} --pairs {PAIRS} --seed {PAIR_SEED} --planner astar,neural\n"
        + "".join(
            f"navlearn evaluate local --suite {name} --controller {','.join(CONTROLLERS)} "
            f"--global-planner {','.join(GLOBAL_PLANNERS)} {seeds}\n"
            for name in SCENARIOS
        )
        + f"navlearn simulate --scenario {ANIMATED[0]} --controller {ANIMATED[1]} --seed {ANIMATED[2]}"
        "   # the animated run\n"
        f"navlearn evaluate local --suite {PEOPLE_SUITE} --controller {','.join(PEOPLE_CONTROLLERS)} --movers lidar "
        f"--runs {PEOPLE_RUNS} --seed {FIRST_SEED}   # among people\n```\n\n"
        "Seeds: the lidar noise of run i is seeded with i "
        f"({FIRST_SEED}..{FIRST_SEED + RUNS - 1}, the same for every controller: paired runs); the random "
        f"start-goal pairs are drawn with seed {PAIR_SEED}."
    )
    return Section("Reproduce", text)
