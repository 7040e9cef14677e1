"""One Markdown table per folder written by benchmarks/neural_eval.sh (test) or neural_val.sh (validation).

python benchmarks/neural_eval_table.py OUT [OUT2 ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

MAPS = {
    "real": "7 public ROS maps (70 pairs)",
    "gen": "12 held-out generated `real`-preset maps (120 pairs)",
    "open": "generated open test maps (100 pairs)",
    "obstacle_rich": "generated obstacle-rich test maps (100 pairs)",
    "valgen_real": "12 generated `real`-preset validation-seed maps (120 pairs)",
    "valgen_quick": "12 generated `quick`-preset (paper families) validation-seed maps (120 pairs)",
}
ROLLOUTS = {
    "bt8": "tries 4, backtrack 8 (the old defaults)",
    "bt32": "defaults (tries 4, backtrack 32)",
    "bt64": "tries 4, backtrack 64",
    "bt128": "tries 4, backtrack 128",
    "paper": "paper (tries 1, backtrack 0)",
    "refine": "defaults + `--refine on`",
    "bidir": "defaults + `--bidirectional on`",
    "bidir_refine": "defaults + `--bidirectional on --refine on`",
}


def table(folder: Path) -> str:
    lines = [
        f"{folder}:",
        "",
        "| maps | rollout | success (%) | length / A* | median ms neural / A* | median ratio |",
        "|---|---|---|---|---|---|",
    ]
    for where, label in MAPS.items():
        for n, rollout in ROLLOUTS.items():
            f = folder / f"{where}_{n}.json"
            if not f.is_file() or not f.stat().st_size:
                continue
            d = json.loads(f.read_text())["planners"]
            a, m = d["astar"], d["neural"]
            lines.append(
                f"| {label} | {rollout} | {100 * m['success_rate']:.1f} | {m['path_length_ratio']:.3f} "
                f"| {m['runtime_ms_median']:.2f} / {a['runtime_ms_median']:.2f} "
                f"| {m['runtime_ms_median'] / a['runtime_ms_median']:.2f} |"
            )
    for split in sorted({f.name.split("_")[1] for f in folder.glob("split_*_*.json")}):
        for n, rollout in ROLLOUTS.items():
            f = folder / f"split_{split}_{n}.json"
            if f.is_file() and f.stat().st_size:
                d = json.loads(f.read_text())
                lines.append(
                    f"| {split} episodes ({d['episodes']}) | {rollout} | {100 * d['success_rate']:.1f} | | | |"
                )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print("\n".join(table(Path(arg)) for arg in sys.argv[1:]))
