"""Compiled twin of :func:`ecs_loco.core.trigger.step_trigger` (same operations and order, same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel


@kernel
def _distance(a, b, i):
    d0 = a[i, 0] - b[i, 0]
    d1 = a[i, 1] - b[i, 1]
    d2 = a[i, 2] - b[i, 2]
    return math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)


@kernel
def step_trigger(tip, target, hips, reach, min_reach, step_size, fold, stretch_limit):
    n = tip.shape[0]
    dist = np.empty(n)
    stretch = np.empty(n)
    trigger = np.empty(n, dtype=np.bool_)
    for i in range(n):
        d = _distance(tip, target, i)
        hip_dist = _distance(hips, tip, i)
        s = hip_dist / reach[i]
        folded = hip_dist < min_reach[i] + fold * (reach[i] - min_reach[i])
        gone = _distance(hips, target, i) > reach[i]
        dist[i] = d
        stretch[i] = s
        trigger[i] = (d > step_size[i]) or (s > stretch_limit) or folded or gone
    return dist, stretch, trigger
