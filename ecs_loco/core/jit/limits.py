"""Compiled twins of :mod:`ecs_loco.core.limits`' per-tick tests (same operations and order, same answers)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.jit._numba import kernel


@kernel
def outside_band(d, lo, hi):
    n = d.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = d[i] < lo[i] or d[i] > hi[i]
    return out


@kernel
def outside_cone(root, mid, rest_mid, cos_min):
    n = root.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        a0, a1, a2 = mid[i, 0] - root[i, 0], mid[i, 1] - root[i, 1], mid[i, 2] - root[i, 2]
        b0, b1, b2 = rest_mid[i, 0] - root[i, 0], rest_mid[i, 1] - root[i, 1], rest_mid[i, 2] - root[i, 2]
        out[i] = (a0 * b0 + a1 * b1) + a2 * b2 < cos_min[i]
    return out
