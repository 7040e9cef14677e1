"""The DWA cycle of many robots at once: every robot's candidates, rollouts and critics in one
kernel call per critic table (`fused.batch_kernel`), then each planner class's choice for all
its robots in one call (the learned selector's network over all their observations), then each
planner's special cases. Each robot's cycle is exactly its own planner's `cycle`: the kernel
runs the same per-robot code, the choices are the planners' own.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np

from navlearn.control.base import Command, RobotState, Scan
from navlearn.control.dwa.planner import DWACycle, DWAPlanner, command_of


def evaluate_many(
    planners: Sequence[DWAPlanner], states: Sequence[RobotState], scans: Sequence[Scan]
) -> list[DWACycle]:
    """`planner.evaluate(state, scan)` of each robot, one kernel call per group of planners of one
    critic table, lattice, horizon and beam count."""
    inputs = [p.kernel_inputs(s, scan) for p, s, scan in zip(planners, states, scans, strict=True)]
    groups: dict[Hashable, list[int]] = defaultdict(list)
    for i, (p, args) in enumerate(zip(planners, inputs, strict=True)):
        groups[(id(p.batch_kernel), args[6], args[7], len(args[5]), len(args[2]), args[11].shape)].append(i)
    cycles: list[DWACycle | None] = [None] * len(planners)
    for group in groups.values():
        outputs = _run(planners[group[0]], [inputs[i] for i in group])
        for row, i in enumerate(group):
            arrays = [out[row] for out in outputs]
            commands, traj, raw, norm, total, score, valid, min_clear = arrays
            target = inputs[i][12]
            cycles[i] = DWACycle(
                commands, traj, raw, norm, total, score, planners[i].observed, valid, min_clear, target
            )
    return [c for c in cycles if c is not None]


def _run(planner: DWAPlanner, rows: list[tuple[Any, ...]]) -> list[np.ndarray]:
    """The batched kernel over the kernel inputs of a group's robots -> its eight outputs, stacked."""
    n = len(rows)

    def stack(j: int) -> np.ndarray:
        return np.array([r[j] for r in rows], dtype=np.float64)

    def padded(j: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        lengths = np.array([len(r[j]) for r in rows], np.int64)
        out = np.zeros((n, max(1, int(lengths.max())), width))
        for k, r in enumerate(rows):
            out[k, : lengths[k]] = r[j]
        return out, lengths

    windows, window_len = padded(13, 2)
    movers, movers_len = padded(14, 5)
    k, t, c = rows[0][6] * rows[0][7], len(rows[0][5]), rows[0][11].shape[0]
    outputs = [
        np.empty((n, k, 2)), np.empty((n, k, t, 3)), np.empty((n, k, c)), np.empty((n, k, c)),
        np.empty((n, k)), np.empty((n, k)), np.empty((n, k), np.bool_), np.empty((n, k)),
    ]  # fmt: skip
    planner.batch_kernel(
        stack(0), stack(1), stack(2), stack(3), stack(4), stack(5), rows[0][6], rows[0][7],
        np.array([r[8] for r in rows]), np.array([r[9] for r in rows]), stack(10), stack(11), stack(12),
        windows, window_len, movers, movers_len, *outputs,
    )  # fmt: skip
    return outputs


def compute_many(planners: Sequence[DWAPlanner], states: Sequence[RobotState], scans: Sequence[Scan]) -> list[Command]:
    """`planner.compute(state, scan)` of each robot: `evaluate_many`, then each class's `choose`
    over its planners of one `choice_key`, then each planner's `finish`."""
    cycles = evaluate_many(planners, states, scans)
    groups: dict[tuple[type[DWAPlanner], Hashable], list[int]] = defaultdict(list)
    for i, p in enumerate(planners):
        groups[(type(p), p.choice_key)].append(i)
    picks: list[tuple[int, bool]] = [(-1, False)] * len(planners)
    for group in groups.values():
        chosen = type(planners[group[0]]).choose(
            [planners[i] for i in group], [cycles[i] for i in group], [states[i] for i in group],
            [scans[i] for i in group],
        )  # fmt: skip
        for i, pick in zip(group, chosen, strict=True):
            picks[i] = pick
    return [
        command_of(p.finish(c, s, index, shielded))
        for p, c, s, (index, shielded) in zip(planners, cycles, states, picks, strict=True)
    ]
