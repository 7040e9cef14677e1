"""Brute-force Nav2 inflation: for each cell, the distance to the nearest lethal cell by looping
over all lethal cells, then Nav2's cost rule."""

from __future__ import annotations

import math

import numpy as np


def reference_inflation(
    static: np.ndarray, resolution: float, inscribed: float, inflation_radius: float, scaling: float
) -> np.ndarray:
    lethal = np.argwhere(static == 254)
    out = static.copy()
    for r in range(static.shape[0]):
        for c in range(static.shape[1]):
            if len(lethal) == 0:
                continue
            d = min(math.hypot(r - lr, c - lc) for lr, lc in lethal) * resolution
            if d == 0:
                cost = 254
            elif d <= inscribed:
                cost = 253
            elif d <= inflation_radius:
                cost = int(math.floor(252 * math.exp(-scaling * (d - inscribed))))
            else:
                cost = 0
            old = int(static[r, c])
            if old == 255:
                out[r, c] = cost if cost >= 253 else 255
            else:
                out[r, c] = max(old, cost)
    return out
