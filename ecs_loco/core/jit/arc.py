"""Compiled twins of :mod:`ecs_loco.core.arc` (same operations and order, same bits)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.arc import UP
from ecs_loco.core.jit._numba import kernel
from ecs_loco.core.jit.vec import F64, rows3


def arc_point(lift_off, destination, s, h, up=UP):
    """``arc_point`` of ``(n, 3)`` ends, ``(n,)`` progress and heights, ``up`` ``(3,)``."""
    return _arc_point(lift_off, destination, s, h, up)


def arc_point_applies(lift_off, destination, s, h, up=UP) -> bool:
    return (rows3(lift_off, destination) and type(s) is np.ndarray and s.dtype == F64
            and s.shape == lift_off.shape[:1] and type(h) is np.ndarray and h.dtype == F64 and h.shape == s.shape
            and type(up) is np.ndarray and up.dtype == F64 and up.shape == (3,))


@kernel
def _arc_point(lift_off, destination, s, h, up):
    """``arc_point`` of ``(n, 3)`` ends, ``(n,)`` progress and heights, ``up`` ``(3,)``."""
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
            out[i, k] = (lift_off[i, k] + (destination[i, k] - lift_off[i, k]) * sc) + up[k] * lift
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


@kernel
def clearing_lift(g, hit, path_y, s, reach, adapt, step_height, top, arc_clearance, swing_clearance, swing_floor,
                  swing_taper):
    """``ecs_loco.core.arc.clearing_lift`` row by row."""
    n, S = g.shape[0], g.shape[1]
    out = np.empty(n)
    for i in range(n):
        clearance = arc_clearance * reach[i]
        need = -np.inf
        for j in range(1, S - 1):
            a = g[i, j - 1] if hit[i, j - 1] else -np.inf
            b = g[i, j] if hit[i, j] else -np.inf
            c = g[i, j + 1] if hit[i, j + 1] else -np.inf
            ab = a if a > b else b
            ground = ab if ab > c else c
            si = s[j]
            excess = ground - path_y[i, j]
            near_end = si if si < 1.0 - si else 1.0 - si
            taper = near_end / swing_taper
            taper = 1.0 if 1.0 < taper else taper
            lift = (swing_clearance * reach[i]) * taper if adapt[i] else clearance
            floor = swing_floor * clearance if adapt[i] else clearance
            v = (excess + lift) / ((4.0 * si) * (1.0 - si)) if excess > floor else 0.0
            need = v if v > need else need
        lim = need if need < top[i] else top[i]
        out[i] = step_height[i] if step_height[i] > lim else lim
    return out
