"""`navlearn demo`: the built-in TurtleBot3 map, its costmap, A* with and without the turning
penalty, then the conventional DWA driving the paper's static and obstacle scenarios in the
simulator; a summary on stdout, figures and a JSON summary in the output folder."""

from __future__ import annotations

import json
import time
from pathlib import Path

from navlearn.atomic import write_text
from navlearn.evaluation.metrics import episode_summary
from navlearn.maps import Costmap, resolve_map
from navlearn.planning import AStarConfig, AStarPlanner
from navlearn.sim.episode import run_episode
from navlearn.sim.render import save_episode_figure
from navlearn.sim.scenarios import load_scenario
from navlearn.viz import save_plan_figure

DEMO_MAP = "turtlebot3_world"
DEMO_START = (-2.0, -0.5)
"""Start [m], west of the pillar field."""
DEMO_GOAL = (1.9, 0.6)
"""Goal [m], on the east side, between pillars."""


def run_demo(out: Path) -> int:
    """Run the demo and write `out`/demo_plan.png and `out`/summary.json."""
    t0 = time.perf_counter()
    grid = resolve_map(DEMO_MAP)
    costmap = Costmap.from_grid(grid, robot_radius=0.105, inflation_radius=0.55, cost_scaling_factor=3.0)
    planners = {
        "A* (cost + turn penalties)": AStarPlanner(AStarConfig(cost_weight=3.0, turn_weight=0.5)),
        "A* (shortest, no penalties)": AStarPlanner(AStarConfig(cost_weight=0.0, turn_weight=0.0)),
    }
    results = {}
    print(
        f"navlearn demo: map {DEMO_MAP} ({grid.shape[1]}x{grid.shape[0]} cells at {grid.resolution} m), "
        f"start {DEMO_START}, goal {DEMO_GOAL}"
    )
    for name, planner in planners.items():
        planner.plan(costmap, DEMO_START, DEMO_GOAL)  # first call compiles (or loads) the kernel
        result = planner.plan(costmap, DEMO_START, DEMO_GOAL)
        results[name] = result
        if result.ok:
            print(
                f"  {name:30s} {result.length_m:6.2f} m  cost {result.cost:7.2f}  "
                f"{result.expansions:6d} expansions  {1e3 * result.runtime_s:6.2f} ms"
            )
        else:
            print(f"  {name:30s} {result.status.name}: {result.message}")
    out.mkdir(parents=True, exist_ok=True)
    figure = save_plan_figure(
        out / "demo_plan.png",
        costmap,
        results,
        DEMO_START,
        DEMO_GOAL,
        title=f"{DEMO_MAP}: cost-aware A* on the Nav2 costmap",
    )
    figures = [figure]
    episodes = {}
    for name in ("static", "obstacle"):
        scenario = load_scenario(name)
        record = run_episode(scenario, controller="dwa", seed=0)
        e = episodes[name] = episode_summary(record)
        print(
            f"  DWA on the {name} scenario: {e['outcome']} in {e['time_s']} s, driven {e['path_length_m']} m "
            f"(A* reference {e['reference_length_m']} m), min clearance {e['min_clearance_m']} m"
        )
        figures.append(
            save_episode_figure(out / f"demo_{name}_dwa.png", scenario, [record], f"{name} scenario: conventional DWA")
        )
    summary = out / "summary.json"
    plans = {k: r.to_dict(include_path=False) for k, r in results.items()}
    body = {"map": DEMO_MAP, "start": DEMO_START, "goal": DEMO_GOAL, "plans": plans, "episodes": episodes}
    write_text(summary, json.dumps(body, indent=2))
    print(f"wrote {', '.join(str(f) for f in figures)} and {summary} ({time.perf_counter() - t0:.1f} s)")
    ok = all(r.ok for r in results.values()) and all(e["outcome"] == "success" for e in episodes.values())
    return 0 if ok else 1
