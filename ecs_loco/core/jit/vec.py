"""Compiled twin of :func:`ecs_loco.core.vec.distance` (same operations and order, same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.jit._numba import kernel


@kernel
def distance(a, b):
    """``(n,)`` lengths of ``a - b`` for ``(n, 3)`` rows, summed ``(x² + y²) + z²`` as ``vec.dot`` does."""
    n = a.shape[0]
    out = np.empty(n)
    for i in range(n):
        d0 = a[i, 0] - b[i, 0]
        d1 = a[i, 1] - b[i, 1]
        d2 = a[i, 2] - b[i, 2]
        out[i] = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
    return out


@kernel
def equal(a, b):
    """Whether two flat float64 arrays of one length hold equal values (``==``: NaN differs, -0.0 equals 0.0)."""
    for i in range(a.shape[0]):
        if not a[i] == b[i]:
            return False
    return True


@kernel
def where_rows(mask, a, b):
    """``(n, 3)``: row ``i`` of ``a`` where ``mask[i]``, else of ``b``."""
    n = mask.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        src = a if mask[i] else b
        out[i, 0] = src[i, 0]
        out[i, 1] = src[i, 1]
        out[i, 2] = src[i, 2]
    return out
