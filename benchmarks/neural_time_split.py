"""Where a neural global planner query's time goes, beside A*'s, on the same pairs.

    OMP_NUM_THREADS=1 python benchmarks/neural_time_split.py [--maps MAP ...] [--pairs 10] [--seed 0]

The pairs of `navlearn evaluate global --maps ... --pairs N --seed S` (the same draw; default the
public ROS maps), planned by A* and by the shipped model in onnxruntime with its defaults. Per
query: the plan call's wall time, the encoder passes (onnxruntime's `run`), what
`OnnxFastNet.rollout_arrays` adds around its `run` (the inputs' float32 copies and the outputs'
shape and finiteness checks) and the rest (windows, resampling, connectivity,
rollout, shortening). Prints medians in ms and the encoder passes' median time per window side.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

from navlearn.evaluation.global_planners import run_pairs
from navlearn.maps import Costmap, load_map
from navlearn.planning.neural.deploy import OnnxFastNet
from navlearn.planning.neural.planner import NeuralPlanner, shipped_model_path

ROS_MAPS = sorted(Path("tests/data/external/ros_maps").glob("*/*.yaml"))


class Timed:
    """Calls `call` and records (seconds, last axis of its first array argument, in a mapping
    too) of each call."""

    def __init__(self, call: Callable[..., Any]) -> None:
        self.call, self.calls = call, []  # type: ignore[var-annotated]

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        out = self.call(*args, **kwargs)
        arrays = [a for arg in args for a in (arg.values() if isinstance(arg, dict) else [arg])]
        side = next((a.shape[-1] for a in arrays if hasattr(a, "shape")), 0)
        self.calls.append((time.perf_counter() - t0, side))
        return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=Path, nargs="+", default=ROS_MAPS)
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    costmaps = [Costmap.from_grid(load_map(m), robot_radius=0.105) for m in args.maps]
    planner = NeuralPlanner.from_checkpoint(str(shipped_model_path().with_suffix(".onnx")))
    model = planner.model
    assert isinstance(model, OnnxFastNet)
    run_pairs(costmaps[:1], {"neural": planner}, 2, args.seed)  # warm up (numba, onnxruntime)
    session_run, arrays = Timed(model.session.run), Timed(model.rollout_arrays)
    model.session.run, model.rollout_arrays = session_run, arrays  # type: ignore[method-assign]
    per_query: list[tuple[float, float, float]] = []
    plan_cells = planner.plan_cells

    def timed_plan(*plan_args: Any) -> Any:
        n = len(session_run.calls)
        result = plan_cells(*plan_args)
        passes = sum(t for t, _ in session_run.calls[n:])
        per_query.append((result.runtime_s, passes, sum(t for t, _ in arrays.calls[n:]) - passes))
        return result

    planner.plan_cells = timed_plan  # type: ignore[method-assign]
    records = run_pairs(costmaps, {"neural": planner}, args.pairs, args.seed)

    def ms(values: list[float]) -> str:
        return f"{1e3 * statistics.median(values):.3f}"

    total, passes, checks = (list(v) for v in zip(*per_query, strict=True))
    print(f"{len(records)} pairs on {len(costmaps)} maps, seed {args.seed}; medians [ms]:")
    print(f"  A* plan {ms([r.expert.runtime_s for r in records])}")
    print(f"  neural plan {ms(total)}: encoder passes {ms(passes)}, around them {ms(checks)}, "
          f"rest {ms([t - p - c for t, p, c in per_query])}")  # fmt: skip
    by_side: dict[int, list[float]] = defaultdict(list)
    for seconds, side in session_run.calls:
        by_side[side].append(seconds)
    for side, values in sorted(by_side.items()):
        print(f"  encoder pass at side {side}: {len(values)} passes, median {ms(values)}")


if __name__ == "__main__":
    main()
