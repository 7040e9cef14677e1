"""The classical DWA selection step: per-cycle min-max normalisation over the valid candidates,
weighted sum, argmin over valid candidates. The learned selector replaces only this step."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def normalise(raw: NDArray[np.float64], valid: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Min-max normalise each critic column of raw (K, C) over the valid rows (over all rows when
    none is valid), clipped to [0, 1]; a column with no spread is 0."""
    ref = raw[valid] if valid.any() else raw
    lo = ref.min(axis=0)
    span = ref.max(axis=0) - lo
    out = np.where(span > 1e-12, (raw - lo) / np.where(span > 1e-12, span, 1.0), 0.0)
    return np.clip(out, 0.0, 1.0)


def weighted_argmin(
    normalised: NDArray[np.float64], weights: NDArray[np.float64], valid: NDArray[np.bool_]
) -> tuple[int, NDArray[np.float64]]:
    """(index of the valid candidate with the least weighted cost or -1 if none, totals (K,))."""
    total = normalised @ weights
    if not valid.any():
        return -1, total
    return int(np.argmin(np.where(valid, total, np.inf))), total
