"""The paper's tables that are not a suite's metric table: Table VI (offline accuracy of the
learned DWA)."""

from __future__ import annotations

from typing import Any


def table_vi(table: dict[str, dict[str, Any]]) -> str:
    """Table VI in the paper's layout: accuracy and loss on the validation split (against the
    teacher's labels, and the accuracy against the plain DWA's), Meta Val. Acc. on held-out maps."""
    names = list(table)
    rows = [
        ("Accuracy (val, teacher labels)", lambda s: s["val"]["accuracy"]),
        ("Loss (val, cross-entropy)", lambda s: s["val"]["loss"]),
        ("Accuracy (val, plain DWA labels)", lambda s: s["val"]["dwa_accuracy"]),
        ("Meta Val. Acc. (held-out maps, mean per episode)", lambda s: s["meta"]["episode_accuracy"]),
        ("Samples val / meta", lambda s: f"{s['val']['samples']} / {s['meta']['samples']}"),
    ]
    lines = ["| Metric | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for label, get in rows:
        cells = [get(table[n]) for n in names]
        lines.append(f"| {label} | " + " | ".join(c if isinstance(c, str) else f"{c:.4f}" for c in cells) + " |")
    return "\n".join(lines)
