"""Every benchmark in one run, and one JSON of their ratios, times and memory.

    python benchmarks/run_all.py [--smoke] [--out benchmarks/results/run_all.json]

Each job runs in its own process (`sys.executable`), so that its peak resident memory is its own
(`os.wait4`'s ru_maxrss: the largest of the process and the children it waited for). Jobs: A*
against pyastar2d (`bench_astar.py`), the neural planner against A* (`bench_neural.py`,
`bench_neural_scaling.py`, and on the public ROS maps `bench_neural_maps.py`), the DWA and
learned-DWA control cycles (`bench_learned_dwa.py`), DWA against a scalar cycle and the simulator
against ir-sim (`bench_dwa_sim.py`), and the wall time, CPU time and peak memory of `navlearn
evaluate local` on the random and BARN suites (dwa, bc, ppo; BARN at one run per world and at issue
17's 250 worlds, `--runs 5`), batched as by default and one run at a time (`--batch 1`, the
`_one_at_a_time` jobs), and of `navlearn demo`. The JSON holds every job's own output (`results`)
and a flat `summary` of the numbers issue 17 tracks; no thresholds are checked here (BENCHMARKS.md
says what they mean).

`--smoke` runs every job at its smallest (seconds each, a minute or two in all): the test suite
runs it (`tests/benchmarks/test_run_all.py`), so that no benchmark rots unnoticed. Its numbers mean
nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
BARN = HERE.parent / "tests" / "data" / "external" / "barn"
ROS_MAPS = sorted(str(p) for p in (HERE.parent / "tests" / "data" / "external" / "ros_maps").glob("*/*.yaml"))

RANDOM = ["-m", "navlearn.cli.main", "evaluate", "local", "--suite", "random"]
BARN_SUITE = ["-m", "navlearn.cli.main", "evaluate", "local", "--suite", "barn", "--barn-dir", str(BARN)]

FULL: dict[str, list[str]] = {
    "astar": ["bench_astar.py"],
    "neural": ["bench_neural.py"],
    "neural_scaling": ["bench_neural_scaling.py", "--sides", "100", "200", "500", "1000", "2000"],
    "neural_maps": ["bench_neural_maps.py", "--maps", *ROS_MAPS],
    "control_cycle": ["bench_learned_dwa.py", "--cycles", "300", "--repeats", "5"],
    "dwa_sim": ["bench_dwa_sim.py"],
    "suite_random": [*RANDOM, "--runs", "100"],
    "suite_random_one_at_a_time": [*RANDOM, "--runs", "100", "--batch", "1"],
    "suite_barn": [*BARN_SUITE, "--runs", "1"],  # one run per world, as BARN scores them
    "suite_barn250": [*BARN_SUITE, "--runs", "5"],  # issue 17's 250 worlds: the 50 vendored, 5 seeds each
    "suite_barn250_one_at_a_time": [*BARN_SUITE, "--runs", "5", "--batch", "1"],
    "demo": ["-m", "navlearn.cli.main", "demo"],
}
"""Each job's command after `python` (a script of this folder, or a module)."""

SMOKE: dict[str, list[str]] = {
    "astar": ["bench_astar.py", "--sizes", "64", "--queries", "2", "--large-queries", "0"],
    "neural": ["bench_neural.py", "--pairs", "1"],
    "neural_scaling": ["bench_neural_scaling.py", "--sides", "100", "--pairs", "1"],
    "neural_maps": ["bench_neural_maps.py", "--maps", *ROS_MAPS[:1], "--pairs", "1", "--rounds", "1"],
    "control_cycle": ["bench_learned_dwa.py", "--cycles", "10", "--repeats", "1"],
    "dwa_sim": ["bench_dwa_sim.py", "--cycles", "5", "--envs", "2", "--steps", "5"],
    "suite_random": ["-m", "navlearn.cli.main", "evaluate", "local", "--suite", "static", "--runs", "1"],
    "suite_random_one_at_a_time": [
        "-m",
        "navlearn.cli.main",
        "evaluate",
        "local",
        "--suite",
        "static",
        "--runs",
        "1",
        "--batch",
        "1",
    ],  # fmt: skip
    "suite_barn": [
        "-m",
        "navlearn.cli.main",
        "evaluate",
        "local",
        "--suite",
        "barn",
        "--barn-dir",
        str(BARN),
        "--worlds",
        "105",
    ],  # fmt: skip
}
"""The same jobs at their smallest; the demo (two minutes at least) is left out."""

SUITE_OPTIONS = ["--controller", "dwa,bc,ppo", "--workers", "2", "--seed", "0", "--json"]


def run_job(name: str, command: list[str], folder: Path) -> dict[str, Any]:
    """Run one job; its wall time [s], CPU time [s] (user + system, of the process and the
    children it waited for: what other load on the machine changes least), peak RSS [MB], exit
    status and JSON output."""
    out = folder / f"{name}.json"
    args = [sys.executable, *command]
    if command[0].endswith(".py"):
        args[1] = str(HERE / command[0])
        args += ["--json", str(out)]
    elif "evaluate" in command:
        args += [*SUITE_OPTIONS, "--out", str(folder / name)]
    else:
        args += ["--out", str(folder / name)]
    t0 = time.perf_counter()
    with open(folder / f"{name}.stdout", "w") as stdout, open(folder / f"{name}.stderr", "w") as stderr:
        process = subprocess.Popen(args, cwd=HERE, stdout=stdout, stderr=stderr)
        _, status, usage = os.wait4(process.pid, 0)
    exit_code = os.waitstatus_to_exitcode(status)
    record: dict[str, Any] = {
        "command": " ".join(["python", *command]),
        "wall_s": time.perf_counter() - t0,
        "cpu_s": usage.ru_utime + usage.ru_stime,
        "peak_rss_mb": usage.ru_maxrss / 1024,
        "exit": exit_code,
    }
    if exit_code != 0:
        record["stderr_tail"] = (folder / f"{name}.stderr").read_text()[-2000:]
    elif out.is_file():
        record["output"] = json.loads(out.read_text())
    elif "evaluate" in command:
        record["output"] = json.loads((folder / f"{name}.stdout").read_text())
    return record


def summarise(results: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The numbers issue 17 tracks, flat: ratios against the peers, cycle times, suite wall times
    and peak memory (None where a job failed or a peer is not installed)."""
    out: dict[str, Any] = {}

    def output(name: str) -> Any:
        return results.get(name, {}).get("output")

    if rows := output("astar"):
        out["astar_over_pyastar2d_max"] = max(r["A* / pyastar2d"] for r in rows)
        out["astar_turns_over_pyastar2d_max"] = max(r["A*+turns / pyastar2d"] for r in rows)
    if neural := output("neural"):
        out["neural_over_astar_mean"] = {n: r["ratio_to_astar"] for n, r in neural["planners"].items()}
    if rows := output("neural_scaling"):
        out["neural_over_astar_median_by_side"] = {str(r["side"]): r["median_ratio"] for r in rows}
    if maps := output("neural_maps"):
        out["neural_over_astar_median_real_maps"] = maps["median_ratio"]
    if cycle := output("control_cycle"):
        out["dwa_cycle_ms"] = cycle["cycle_ms"]["DWAPlanner.cycle"]
        out["learned_cycle_ms"] = cycle["cycle_ms"]["LearnedDWAPlanner.cycle, numpy"]
    if sim := output("dwa_sim"):
        rates = sim["sim_steps_per_s"]
        out["dwa_over_scalar_speedup"] = sim["dwa"]["scalar_cycle_ms"] / sim["dwa"]["dwa_cycle_ms"]
        out["sim_steps_per_s"] = {k: v for k, v in rates.items() if k != "ir-sim"}
        peer = rates.get("ir-sim")
        out["sim_over_irsim"] = {k: v / peer for k, v in rates.items() if k != "ir-sim"} if peer else None
    for name in (*(n for n in FULL if n.startswith("suite_")), "demo"):
        if name in results:
            out[f"{name}_wall_s"] = results[name]["wall_s"]
            out[f"{name}_cpu_s"] = results[name]["cpu_s"]
            out[f"{name}_peak_rss_mb"] = results[name]["peak_rss_mb"]
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--smoke", action="store_true", help="every job at its smallest (numbers mean nothing)")
    parser.add_argument("--out", type=Path, default=HERE / "results" / "run_all.json", help="the JSON written")
    parser.add_argument("--only", help="comma-separated job names (default: all)")
    args = parser.parse_args(argv)
    jobs = SMOKE if args.smoke else FULL
    names = args.only.split(",") if args.only else list(jobs)
    unknown = sorted(set(names) - set(jobs))
    if unknown:
        parser.error(f"unknown job(s) {unknown}; jobs: {', '.join(jobs)}")
    results = {}
    with tempfile.TemporaryDirectory(prefix="navlearn-bench-") as tmp:
        for name in names:
            results[name] = run_job(name, jobs[name], Path(tmp))
            state = "ok" if results[name]["exit"] == 0 else f"exit {results[name]['exit']}"
            print(
                f"{name}: {state}, {results[name]['wall_s']:.1f} s, {results[name]['peak_rss_mb']:.0f} MB", flush=True
            )
    report = {"smoke": args.smoke, "summary": summarise(results), "results": results}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=1))
    print(json.dumps(report["summary"], indent=1))
    return report


if __name__ == "__main__":
    main()
