"""Compiled twins of :func:`ecs_loco.core.chain.place_joints` and ``place_joints_uniform`` (same operations, same order,
same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core import chain, jit
from ecs_loco.core.chain import LENGTH_FLOOR, STRAIGHT
from ecs_loco.core.compiled._numba import batched, kernel, prange
from ecs_loco.core.compiled.vec import frozen, rows3


def place_joints_uniform(root, mid, tip, mid_slot, joint_slots, inner_slots, inner_segment, inner_local,
                         fallback_normal):
    """``chain.place_joints_uniform`` of ``(L, 3)`` rows; straight legs go to the reference (their normal is
    the body's)."""
    out = np.empty((len(root), joint_slots, 3))
    straight = np.empty(len(root), dtype=bool)
    _place_joints_uniform_into(
        frozen(root), mid, tip, mid_slot, np.asarray(inner_slots, np.intp), np.asarray(inner_segment, np.intp),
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


@batched(rows=0)
def _place_joints_uniform_into(root, mid, tip, mid_slot, inner_slots, inner_segment, inner_local, out, straight):
    """Fill ``out`` ``(L, J, 3)``; flag in ``straight`` ``(L,)`` the legs whose bend normal needs the fallback.

    Flagged rows are left for the caller (their normal comes from the bodies).
    """
    L, J = out.shape[0], out.shape[1]
    Q = inner_slots.shape[0]
    for i in prange(L):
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


def place_joints(root, mid, tip, mid_row, joint_slots, inner_limb, inner_joint, inner_segment, inner_local,
                 fallback_normal):
    """``chain.place_joints`` of ``(L, 3)`` rows in one pass; the inner joints of straight legs are placed in a
    second pass on the fallback's normals (asked for those entries' limbs only, as the reference asks)."""
    out = np.empty((len(root), joint_slots, 3))
    inner_limb, inner_joint, inner_segment = (np.asarray(x, np.intp) for x in (inner_limb, inner_joint, inner_segment))
    inner_local = np.asarray(inner_local, np.float64)
    root = frozen(root)  # some callers pass their cached roots frozen, others fresh ones: one compile for both
    straight = np.zeros(len(inner_limb), np.bool_)
    _place_joints_into(root, mid, tip, np.asarray(mid_row, np.intp), inner_limb, inner_joint, inner_segment,
                       inner_local, out, straight)
    if straight.any():
        rows = np.flatnonzero(straight)
        limbs = inner_limb[rows]
        fb = fallback_normal(limbs) if callable(fallback_normal) else fallback_normal[limbs]
        normal = np.ascontiguousarray(np.broadcast_to(np.asarray(fb, np.float64), (len(rows), 3)))
        _place_inner_on(root, mid, tip, limbs, inner_joint[rows], inner_segment[rows], inner_local[rows], normal,
                        out)
    return out


def place_joints_applies(root, mid, tip, mid_row, joint_slots, inner_limb, inner_joint, inner_segment, inner_local,
                         fallback_normal) -> bool:
    if not rows3(root, mid, tip):
        return False
    L, K = len(root), len(inner_limb) if hasattr(inner_limb, "__len__") else -1
    arrays = (mid_row, inner_limb, inner_joint, inner_segment)
    if not all(type(x) is np.ndarray and x.dtype.kind in "iu" and x.ndim == 1 for x in arrays):
        return False
    if len(mid_row) != L or len(inner_joint) != K or len(inner_segment) != K:
        return False
    if type(inner_local) is not np.ndarray or inner_local.shape != (K, 3):
        return False
    J = int(joint_slots)
    return (L == 0 or (mid_row.min() >= 0 and mid_row.max() < J)) and (
        K == 0 or (inner_limb.min() >= 0 and inner_limb.max() < L and inner_joint.min() >= 0
                   and inner_joint.max() < J))


@kernel
def _place_inner(out, i, q, segment, la, lb, lc, root, mid, tip, n0, n1, n2):
    """Place inner joint ``q`` of limb ``i`` on its segment's frame about the unit bend normal ``n``."""
    if segment == 0:
        s0, s1, s2 = root[i, 0], root[i, 1], root[i, 2]
        e0, e1, e2 = mid[i, 0], mid[i, 1], mid[i, 2]
    else:
        s0, s1, s2 = mid[i, 0], mid[i, 1], mid[i, 2]
        e0, e1, e2 = tip[i, 0], tip[i, 1], tip[i, 2]
    u0, u1, u2 = e0 - s0, e1 - s1, e2 - s2
    u_len = math.sqrt((u0 * u0 + u1 * u1) + u2 * u2)
    d = u_len if u_len > LENGTH_FLOOR else LENGTH_FLOOR
    u0, u1, u2 = u0 / d, u1 / d, u2 / d
    v0 = n1 * u2 - n2 * u1
    v1 = n2 * u0 - n0 * u2
    v2 = n0 * u1 - n1 * u0
    out[i, q, 0] = ((s0 + la * u0) + lb * v0) + lc * n0
    out[i, q, 1] = ((s1 + la * u1) + lb * v1) + lc * n1
    out[i, q, 2] = ((s2 + la * u2) + lb * v2) + lc * n2


@batched(rows=0)
def _place_joints_into(root, mid, tip, mid_row, inner_limb, inner_joint, inner_segment, inner_local, out, straight):
    """Fill ``out`` as ``place_joints`` does; the inner entries of straight legs are flagged in ``straight``
    ``(K,)`` and left unplaced (their normal is the fallback's). Each inner entry names its own joint of its
    limb, so the second loop's iterations write apart."""
    L, J = out.shape[0], out.shape[1]
    for i in prange(L):
        for j in range(J):
            for c in range(3):
                out[i, j, c] = tip[i, c]
        for c in range(3):
            out[i, 0, c] = root[i, c]
        for c in range(3):
            out[i, mid_row[i], c] = mid[i, c]
    for k in prange(inner_limb.shape[0]):
        i = inner_limb[k]
        a0, a1, a2 = mid[i, 0] - root[i, 0], mid[i, 1] - root[i, 1], mid[i, 2] - root[i, 2]
        b0, b1, b2 = tip[i, 0] - mid[i, 0], tip[i, 1] - mid[i, 1], tip[i, 2] - mid[i, 2]
        n0 = a1 * b2 - a2 * b1
        n1 = a2 * b0 - a0 * b2
        n2 = a0 * b1 - a1 * b0
        n_len = math.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
        if n_len <= STRAIGHT:
            straight[k] = True
            continue
        d = n_len if n_len > LENGTH_FLOOR else LENGTH_FLOOR
        _place_inner(out, i, inner_joint[k], inner_segment[k], inner_local[k, 0], inner_local[k, 1],
                     inner_local[k, 2], root, mid, tip, n0 / d, n1 / d, n2 / d)


@kernel
def _place_inner_on(root, mid, tip, inner_limb, inner_joint, inner_segment, inner_local, normal, out):
    """Place the inner entries ``(k,)`` of ``out`` about the given bend normals ``normal`` ``(k, 3)``."""
    for k in range(inner_limb.shape[0]):
        _place_inner(out, inner_limb[k], inner_joint[k], inner_segment[k], inner_local[k, 0], inner_local[k, 1],
                     inner_local[k, 2], root, mid, tip, normal[k, 0], normal[k, 1], normal[k, 2])
