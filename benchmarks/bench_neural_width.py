"""What a narrower fast-variant encoder would save: onnxruntime time of one encoder pass against
the network's width, before training one.

    OMP_NUM_THREADS=1 python benchmarks/bench_neural_width.py [--widths 16,12,8] [--bottlenecks 4,2]
                                                              [--sizes 64,128] [--repeats 40] [--json out.json]

Each `FastNet` (`ModelConfig(variant="fast", width=W, bottleneck=B)`, untrained: the time does
not depend on the weights) is exported with `navlearn export onnx`'s exporter and run in the
planner's own onnxruntime session (one thread) on random static channels of side S, after 5
warm-up passes. Reports the parameter count and the fastest and median thread CPU time [ms] of
`OnnxFastNet.rollout_arrays` (the encoder plus the action head's weights, as a query runs it).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from navlearn.planning.neural.deploy import OnnxFastNet, export_onnx
from navlearn.planning.neural.model import ModelConfig, build_model, save_model


def encoder_ms(net: OnnxFastNet, size: int, repeats: int, rng: np.random.Generator) -> tuple[float, float]:
    """(fastest, median) thread CPU time [ms] of one encoder pass at side `size`."""
    static = rng.random((3, size, size), dtype=np.float32)
    goal = np.zeros((size, size), np.float32)
    goal[size // 3, size // 2] = 1.0
    for _ in range(5):
        net.rollout_arrays(static, goal)
    times = []
    for _ in range(repeats):
        t0 = time.thread_time()
        net.rollout_arrays(static, goal)
        times.append((time.thread_time() - t0) * 1e3)
    return min(times), statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--widths", default="16,12,8")
    parser.add_argument("--bottlenecks", default="4,2")
    parser.add_argument("--sizes", default="64,128")
    parser.add_argument("--repeats", type=int, default=40)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    rng = np.random.default_rng(0)
    rows = []
    print("| width | bottleneck | parameters | " + " | ".join(f"S = {s}: fastest / median (ms)" for s in sizes) + " |")
    print("|---|---|---|" + "---|" * len(sizes))
    with tempfile.TemporaryDirectory() as tmp:
        for width in (int(w) for w in args.widths.split(",")):
            for bottleneck in (int(b) for b in args.bottlenecks.split(",")):
                config = ModelConfig(variant="fast", size=64, width=width, bottleneck=bottleneck)
                torch.manual_seed(0)
                model = build_model(config).eval()
                name = Path(tmp) / f"w{width}_b{bottleneck}"
                onnx = export_onnx(save_model(name.with_suffix(".pt"), model, config), name.with_suffix(".onnx"))
                net = OnnxFastNet(onnx)
                times = {s: encoder_ms(net, s, args.repeats, rng) for s in sizes}
                params = sum(p.numel() for p in model.parameters())
                rows.append({"width": width, "bottleneck": bottleneck, "parameters": params, "ms": times})
                cells = " | ".join(f"{t[0]:.2f} / {t[1]:.2f}" for t in times.values())
                print(f"| {width} | {bottleneck} | {params:,} | {cells} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
