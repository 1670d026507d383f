"""Compiled twin of :func:`ecs_loco.core.chain.place_joints_uniform` (same operations, same order, same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core import chain, jit
from ecs_loco.core.chain import LENGTH_FLOOR, STRAIGHT
from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.vec import rows3


def place_joints_uniform(root, mid, tip, mid_slot, joint_slots, inner_slots, inner_segment, inner_local,
                         fallback_normal):
    """``chain.place_joints_uniform`` of ``(L, 3)`` rows; straight legs go to the reference (their normal is
    the body's)."""
    out = np.empty((len(root), joint_slots, 3))
    straight = np.empty(len(root), dtype=bool)
    _place_joints_uniform_into(
        root, mid, tip, mid_slot, np.asarray(inner_slots, np.intp), np.asarray(inner_segment, np.intp),
        np.asarray(inner_local, np.float64), out, straight,
    )
    if straight.any():
        rows = np.flatnonzero(straight)
        fb = fallback_normal(rows) if callable(fallback_normal) else np.asarray(fallback_normal)[rows]
        out[rows] = jit.reference_of(chain.place_joints_uniform)(
            root[rows], mid[rows], tip[rows], mid_slot, joint_slots, inner_slots, inner_segment,
            np.asarray(inner_local)[rows], fb,
        )
    return out


def place_joints_uniform_applies(root, mid, tip, *layout) -> bool:
    return rows3(root, mid, tip)


@kernel
def _place_joints_uniform_into(root, mid, tip, mid_slot, inner_slots, inner_segment, inner_local, out, straight):
    """Fill ``out`` ``(L, J, 3)``; flag in ``straight`` ``(L,)`` the legs whose bend normal needs the fallback.

    Flagged rows are left for the caller (their normal comes from the bodies).
    """
    L, J = out.shape[0], out.shape[1]
    Q = inner_slots.shape[0]
    for i in range(L):
        r0, r1, r2 = root[i, 0], root[i, 1], root[i, 2]
        m0, m1, m2 = mid[i, 0], mid[i, 1], mid[i, 2]
        t0, t1, t2 = tip[i, 0], tip[i, 1], tip[i, 2]
        for j in range(J):
            out[i, j, 0], out[i, j, 1], out[i, j, 2] = t0, t1, t2
        out[i, 0, 0], out[i, 0, 1], out[i, 0, 2] = r0, r1, r2
        out[i, mid_slot, 0], out[i, mid_slot, 1], out[i, mid_slot, 2] = m0, m1, m2
        if Q == 0:
            straight[i] = False
            continue
        u0, u1, u2 = m0 - r0, m1 - r1, m2 - r2
        w0, w1, w2 = t0 - m0, t1 - m1, t2 - m2
        n0 = u1 * w2 - u2 * w1
        n1 = u2 * w0 - u0 * w2
        n2 = u0 * w1 - u1 * w0
        n_len = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        straight[i] = n_len <= STRAIGHT
        if straight[i]:
            continue
        s = max(n_len, LENGTH_FLOOR)
        n0, n1, n2 = n0 / s, n1 / s, n2 / s
        for q in range(Q):
            if inner_segment[q] == 0:
                a0, a1, a2 = r0, r1, r2
                e0, e1, e2 = u0, u1, u2
            else:
                a0, a1, a2 = m0, m1, m2
                e0, e1, e2 = w0, w1, w2
            s = max(math.sqrt(e0 * e0 + e1 * e1 + e2 * e2), LENGTH_FLOOR)
            e0, e1, e2 = e0 / s, e1 / s, e2 / s
            v0 = n1 * e2 - n2 * e1
            v1 = n2 * e0 - n0 * e2
            v2 = n0 * e1 - n1 * e0
            a, b, c = inner_local[i, q, 0], inner_local[i, q, 1], inner_local[i, q, 2]
            slot = inner_slots[q]
            out[i, slot, 0] = ((a * e0 + a0) + b * v0) + c * n0
            out[i, slot, 1] = ((a * e1 + a1) + b * v1) + c * n1
            out[i, slot, 2] = ((a * e2 + a2) + b * v2) + c * n2
