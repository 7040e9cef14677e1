"""What the learned DWA adds to the DWA control cycle on the CPU, measured side by side, with the
selector network in numpy (the default), in onnxruntime and in torch.

    python benchmarks/bench_learned_dwa.py [--cycles 300] [--repeats 5] [--model PATH]

States are recorded along the `obstacle` scenario driven by DWA. At each state, one full cycle
of the DWAPlanner (evaluate + weighted argmin + special cases) and one of the LearnedDWAPlanner
(evaluate + 511-dim observation + MLP + soft mask + shield + special cases) per selector backend,
over all states in turn, the planners alternating for --repeats passes; medians per cycle. The
learned cycle's own parts (observation, network per backend, shield) are timed alone as well,
one part at a time over all states.
Model: the shipped BC model, or --model; its ONNX file is exported on the fly. onnxruntime and
torch run on one thread each.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from numpy.typing import NDArray

from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa import DWAPlanner
from navlearn.control.learned.deploy import export_onnx
from navlearn.control.learned.features import build_observation
from navlearn.control.learned.model import SelectorMLP, load_model
from navlearn.control.learned.selector import LearnedDWAPlanner, NumpySelector, shield, shipped_model_path
from navlearn.navigation import NavigatorConfig
from navlearn.sim.episode import EpisodeConfig, run_episode
from navlearn.sim.scenarios import load_scenario


def recorded_states(n: int) -> tuple[np.ndarray, list[tuple[RobotState, Scan]]]:
    """(the path, (state, scan) at n cycles) along the obstacle scenario driven by DWA."""
    planner = DWAPlanner()
    out: list[tuple[RobotState, Scan]] = []
    no_replans = EpisodeConfig(NavigatorConfig(replan_period=0.0))
    record = run_episode(
        load_scenario("obstacle"), planner, seed=0, config=no_replans, on_cycle=lambda s, scan, _: out.append((s, scan))
    )

    return record.reference_path, out[:n]


def per_call(fn: Callable[[RobotState, Scan], object], states: list[tuple[RobotState, Scan]]) -> list[float]:
    """Seconds of fn at each state."""
    times = []
    for state, scan in states:
        t0 = time.perf_counter()
        fn(state, scan)
        times.append(time.perf_counter() - t0)
    return times


class TorchSelector:
    """The selector in torch (no grad), with the planner's selector interface."""

    def __init__(self, model: SelectorMLP) -> None:
        self.model = model
        self.n_candidates = model.config.n_candidates
        self.obs_size = model.config.obs_size

    def logits(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        with torch.no_grad():
            return self.model.logits(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()

    def adjusted(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        with torch.no_grad():
            return self.model(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()

    def adjusted_rows(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        return np.stack([self.adjusted(row) for row in obs])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--model", default=str(shipped_model_path("bc")))
    parser.add_argument("--json", type=Path, help="also write the medians [ms] as JSON")
    args = parser.parse_args()
    torch.set_num_threads(1)
    path, states = recorded_states(args.cycles)
    model = load_model(args.model)[0]
    with tempfile.TemporaryDirectory() as tmp:
        onnx = LearnedDWAPlanner.from_file(export_onnx(args.model, Path(tmp) / "model.onnx"))
    planners: dict[str, DWAPlanner] = {
        "DWAPlanner.cycle": DWAPlanner(),
        "LearnedDWAPlanner.cycle, numpy": LearnedDWAPlanner(NumpySelector.from_model(model)),
        "LearnedDWAPlanner.cycle, onnxruntime": onnx,
        "LearnedDWAPlanner.cycle, torch": LearnedDWAPlanner(TorchSelector(model)),
    }
    for p in planners.values():
        p.set_plan(path)
        p.cycle(*states[0])  # JIT warm-up
    cycle_t: dict[str, list[float]] = {name: [] for name in planners}
    for _ in range(args.repeats):
        for name, p in planners.items():
            p.set_plan(path)
            cycle_t[name] += per_call(p.cycle, states)
    learned = planners["LearnedDWAPlanner.cycle, numpy"]
    assert isinstance(learned, LearnedDWAPlanner)
    cycles = [learned.evaluate(s, sc) for s, sc in states]
    obs = [build_observation(c, s, learned.goal, sc) for c, (s, sc) in zip(cycles, states, strict=True)]
    z = [learned.selector.adjusted(o) for o in obs]
    selectors = {name.split(", ")[1]: p.selector for name, p in planners.items() if isinstance(p, LearnedDWAPlanner)}
    parts: dict[str, Callable[[int], object]] = {
        "observation": lambda i: build_observation(cycles[i], states[i][0], learned.goal, states[i][1]),
        **{f"network, {b}": (lambda i, sel=sel: sel.adjusted(obs[i])) for b, sel in selectors.items()},
        "shield": lambda i: shield(z[i], cycles[i].valid),
    }
    part_t: dict[str, list[float]] = {name: [] for name in parts}
    for _ in range(args.repeats):
        for name, fn in parts.items():  # one part at a time over all states, as in a cycle: warm caches
            for i in range(len(states)):
                t0 = time.perf_counter()
                fn(i)
                part_t[name].append(time.perf_counter() - t0)
    median = {name: 1e3 * statistics.median(t) for name, t in cycle_t.items()}
    md = median["DWAPlanner.cycle"]
    print(f"Control cycle over {len(states)} states of the obstacle scenario x {args.repeats} passes (median ms)")
    print(f"model: {args.model} (hidden widths {model.config.hidden})")
    print("| cycle | median ms | ratio to DWA | added to DWA [ms] |")
    print("|---|---|---|---|")
    for name, m in median.items():
        print(f"| {name} | {m:.4f} | {m / md:.2f}x | {m - md:.4f} |")
    print("targets (issue 17): DWA cycle <= 0.1 ms, learned cycle <= 0.15 ms")
    print("| learned part alone | median ms |")
    print("|---|---|")
    parts_ms = {name: 1e3 * statistics.median(t) for name, t in part_t.items()}
    for name, m in parts_ms.items():
        print(f"| {name} | {m:.4f} |")
    if args.json:
        args.json.write_text(json.dumps({"cycle_ms": median, "part_ms": parts_ms}, indent=1))


if __name__ == "__main__":
    main()
