"""Compiled twin of :func:`ecs_loco.core.sway.support_goal` (same operations and order, same bits).

A sum over a body's foot slots is summed as numpy sums the last axis of a
contiguous array: from zero, plus its pairwise sum (:func:`_numpy_sum`); a sum
over the slots of points ``(n, N, 2)`` (not the last axis) one slot after
another, from zero.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.clip import _clip
from ecs_loco.core.compiled.vec import F64

#: numpy's pairwise sum splits runs longer than this in halves; the twin takes runs up to it only.
PAIRWISE_BLOCK = 128


@kernel
def _numpy_sum(a, n):
    """``np.add.reduce`` of ``a[:n]`` (``n`` <= :data:`PAIRWISE_BLOCK`): zero plus numpy's pairwise sum."""
    if n < 8:
        res = -0.0
        for i in range(n):
            res += a[i]
    else:
        r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
        i = 8
        while i < n - n % 8:
            r0 += a[i]
            r1 += a[i + 1]
            r2 += a[i + 2]
            r3 += a[i + 3]
            r4 += a[i + 4]
            r5 += a[i + 5]
            r6 += a[i + 6]
            r7 += a[i + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[i]
            i += 1
    return 0.0 + res


@kernel
def _clip_between(x, lo, hi):
    """``np.clip`` of a float between bounds given as arrays: numpy's maximum then minimum of the pair, NaN
    kept (between two zeros it gives the bound's zero, where the clip to float bounds keeps ``x``'s)."""
    t = x if (math.isnan(x) or x > lo) else lo
    return t if (math.isnan(t) or t < hi) else hi


@kernel
def _smoothstep(x):
    t = _clip(x, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


@kernel
def support_goal(slots, planted, progress, position, lift_off, destination, until_lift, due, limb_weight, com,
                 across, lead, air, land, share, max_lean):
    """``support_goal``: each foot's weight and contact point, then the lean, one body at a time."""
    n, N = slots.shape
    out = np.empty((n, 2))
    m, wm = np.empty(N), np.empty(N)
    px, pz = np.empty(N), np.empty(N)
    for r in range(n):
        for j in range(N):
            slot = slots[r, j]
            k = max(slot, 0)
            m[j] = 1.0 if slot >= 0 else 0.0
            until = until_lift[k]
            near = 1.0 - until / lead if math.isfinite(until) else 0.0
            drop = 1.0 if due[k] else _smoothstep(near)
            if planted[k]:
                weight = 1.0 - (1.0 - air) * drop
                px[j], pz[j] = position[k, 0], position[k, 2]
            else:
                weight = air + (1.0 - air) * _smoothstep((progress[k] - (1.0 - land)) / land)
                s = _clip(progress[k], 0.0, 1.0)
                px[j] = lift_off[k, 0] + (destination[k, 0] - lift_off[k, 0]) * s
                pz[j] = lift_off[k, 2] + (destination[k, 2] - lift_off[k, 2]) * s
            wm[j] = weight * limb_weight[k] * m[j]
        count = _numpy_sum(m, N)
        carried_w = _numpy_sum(wm, N)
        mx, mz, cx, cz = 0.0, 0.0, 0.0, 0.0
        for j in range(N):
            mx += px[j] * m[j]
            mz += pz[j] * m[j]
        for j in range(N):
            cx += px[j] * wm[j]
            cz += pz[j] * wm[j]
        mx, mz = mx / max(count, 1.0), mz / max(count, 1.0)
        cw = max(carried_w, 1e-12)
        cx, cz = cx / cw, cz / cw
        ax, az = across[r, 0], across[r, 1]
        lean = share * (0.0 + (((-0.0 + (cx - mx) * ax) + (cz - mz) * az)))
        for j in range(N):
            wm[j] = abs(0.0 + ((-0.0 + (px[j] - mx) * ax) + (pz[j] - mz) * az)) * m[j]
        half = _numpy_sum(wm, N) / max(count, 1.0)
        cap = max_lean
        lean = _clip_between(lean, -cap * half, cap * half)
        off = (0.0 + ((-0.0 + (mx - com[r, 0]) * ax) + (mz - com[r, 1]) * az)) + lean
        if count > 0 and carried_w > 0:
            out[r, 0] = com[r, 0] + off * ax
            out[r, 1] = com[r, 1] + off * az
        else:
            out[r, 0] = com[r, 0]
            out[r, 1] = com[r, 1]
    return out


def support_goal_applies(slots, planted, progress, position, lift_off, destination, until_lift, due, limb_weight,
                         com, across, lead, air, land, share, max_lean) -> bool:
    """Plain arrays of the documented shapes and dtypes, slots within the limbs, and valid weights (else the
    reference runs, and raises where it does)."""
    if not (type(slots) is np.ndarray and slots.dtype == np.int64 and slots.ndim == 2):
        return False
    n, N = slots.shape
    L = len(planted) if type(planted) is np.ndarray else -1
    if not (0 < N <= PAIRWISE_BLOCK and L > 0 and n > 0 and slots.max() < L):
        return False
    for a, dtype, shape in ((planted, np.bool_, (L,)), (due, np.bool_, (L,)), (progress, F64, (L,)),
                            (until_lift, F64, (L,)), (limb_weight, F64, (L,)), (position, F64, (L, 3)),
                            (lift_off, F64, (L, 3)), (destination, F64, (L, 3)), (com, F64, (n, 2)),
                            (across, F64, (n, 2))):
        if type(a) is not np.ndarray or a.dtype != dtype or a.shape != shape:
            return False
    if not all(type(x) in (float, np.float64) for x in (lead, air, land, share, max_lean)):
        return False
    return lead > 0.0 and 0.0 <= air <= 1.0 and 0.0 < land <= 1.0 and max_lean >= 0.0
