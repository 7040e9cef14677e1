"""Numba kernels of the maps (private)."""

from __future__ import annotations

from navlearn._jit import kernel


@kernel
def stamp_max(layer, rows, cols, stamp):
    """Raise layer (H, W) to at least the stamp (2m + 1, 2m + 1), centred on each cell (rows[k],
    cols[k]), within the layer's bounds: layer[r - m + i, c - m + j] = max(itself, stamp[i, j])."""
    half = stamp.shape[0] // 2
    n_r, n_c = layer.shape
    for k in range(rows.shape[0]):
        r0, c0 = rows[k] - half, cols[k] - half
        for i in range(max(0, -r0), min(stamp.shape[0], n_r - r0)):
            for j in range(max(0, -c0), min(stamp.shape[1], n_c - c0)):
                layer[r0 + i, c0 + j] = max(layer[r0 + i, c0 + j], stamp[i, j])
