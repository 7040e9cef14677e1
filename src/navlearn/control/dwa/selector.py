"""The classical DWA selection step: per-cycle min-max normalisation over the valid candidates,
weighted sum, argmin over valid candidates. The learned selector replaces only this step.
Numba functions, so the planner's fused cycle kernel calls them too."""

from __future__ import annotations

import numpy as np

from navlearn._jit import finite_kernel


@finite_kernel
def normalise(raw, valid):
    """Min-max normalise each critic column of raw (K, C) over the valid rows (over all rows when
    none is valid), clipped to [0, 1]; a column with no spread is 0."""
    k_n, c_n = raw.shape
    any_valid = valid.any()
    out = np.zeros((k_n, c_n))
    for c in range(c_n):
        lo = np.inf
        hi = -np.inf
        for k in range(k_n):
            if valid[k] or not any_valid:
                lo = min(lo, raw[k, c])
                hi = max(hi, raw[k, c])
        span = hi - lo
        if span > 1e-12:
            for k in range(k_n):
                out[k, c] = min(max((raw[k, c] - lo) / span, 0.0), 1.0)
    return out


@finite_kernel
def weighted_argmin(normalised, weights, valid):
    """(index of the valid candidate with the least weighted cost or -1 if none, totals (K,))."""
    k_n, c_n = normalised.shape
    total = np.zeros(k_n)
    for k in range(k_n):
        for c in range(c_n):
            total[k] += weights[c] * normalised[k, c]
    best = -1
    for k in range(k_n):
        if valid[k] and (best < 0 or total[k] < total[best]):
            best = k
    return best, total
