"""The neural planner's encoder pass against the window side: time and memory (issue 15).

    python benchmarks/bench_neural_window_side.py [--model PATH.onnx] [--sides 64 128 ... 1024] [--json out.json]

One encoder pass (`OnnxFastNet.rollout_arrays`: the features and the action head's arrays) of the
shipped ONNX model (or `--model`) on an empty window of each side, in the planner's onnxruntime
session on one thread: thread CPU time, fastest and median of `--repeats` passes after one
warm-up, and the process's peak resident set after the side's passes (`ru_maxrss`, so it only
grows: run the sides in increasing order).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import time
from pathlib import Path

import numpy as np

from navlearn.planning.neural.deploy import OnnxFastNet
from navlearn.planning.neural.planner import shipped_model_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=shipped_model_path().with_suffix(".onnx"))
    parser.add_argument("--sides", type=int, nargs="+", default=[64, 128, 192, 256, 384, 512, 768, 1024])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    net = OnnxFastNet(args.model)
    rows = []
    print("| side (coarse cells) | fastest (ms) | median (ms) | peak RSS (MB) |\n|---|---|---|---|")
    for side in sorted(args.sides):
        static = np.zeros((3, side, side), np.float32)
        goal = np.zeros((side, side), np.float32)
        goal[side // 2, side // 3] = 1.0
        net.rollout_arrays(static, goal)
        times = []
        for _ in range(args.repeats):
            t0 = time.thread_time()
            net.rollout_arrays(static, goal)
            times.append(1e3 * (time.thread_time() - t0))
        row = {
            "side": side,
            "fastest_ms": min(times),
            "median_ms": statistics.median(times),
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        }
        rows.append(row)
        print(f"| {side} | {row['fastest_ms']:.1f} | {row['median_ms']:.1f} | {row['peak_rss_mb']:.0f} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
