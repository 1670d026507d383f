"""Compiled twins of :mod:`ecs_loco.core.arc` (same operations and order, same bits)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.arc import UP
from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.vec import F64, rows3


def arc_point(lift_off, destination, s, h, up=UP):
    """``arc_point`` of ``(n, 3)`` ends, ``(n,)`` progress and heights, ``up`` ``(3,)`` or one per row ``(n, 3)``."""
    if up.ndim == 1:
        up = np.ascontiguousarray(np.broadcast_to(up, lift_off.shape))
    return _arc_point(lift_off, destination, s, h, up)


def arc_point_applies(lift_off, destination, s, h, up=UP) -> bool:
    return (rows3(lift_off, destination) and type(s) is np.ndarray and s.dtype == F64
            and s.shape == lift_off.shape[:1] and type(h) is np.ndarray and h.dtype == F64 and h.shape == s.shape
            and type(up) is np.ndarray and up.dtype == F64 and up.shape in ((3,), lift_off.shape))


@kernel
def _arc_point(lift_off, destination, s, h, up):
    """``arc_point`` of ``(n, 3)`` ends, ``(n,)`` progress and heights, ``up`` ``(n, 3)``."""
    n = s.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        if s[i] >= 1.0:
            for k in range(3):
                out[i, k] = destination[i, k]
            continue
        sc = s[i] if s[i] > 0.0 else 0.0
        sc = sc if sc < 1.0 else 1.0
        if s[i] != s[i]:
            sc = s[i]  # numpy's clamp keeps NaN
        lift = ((4.0 * h[i]) * sc) * (1.0 - sc)
        for k in range(3):
            out[i, k] = (lift_off[i, k] + (destination[i, k] - lift_off[i, k]) * sc) + up[i, k] * lift
    return out


def path_samples(lift_off, destination, s):
    """``(n, S)`` x, y, z of the straight paths ``lift_off + (destination - lift_off)·s`` at progress ``s`` ``(S,)``."""
    return _path_samples(np.asarray(lift_off, np.float64), np.asarray(destination, np.float64), np.asarray(s, np.float64))


@kernel
def _path_samples(lift_off, destination, s):
    n, S = lift_off.shape[0], s.shape[0]
    out = np.empty((3, n, S))
    for i in range(n):
        for j in range(S):
            for k in range(3):
                out[k, i, j] = lift_off[i, k] + (destination[i, k] - lift_off[i, k]) * s[j]
    return out[0], out[1], out[2]
