"""Compiled queries that fold a mesh ground's numpy glue and its several kernel calls into one call.

Each kernel here makes, per query, exactly the arithmetic and the kernel
calls of the route it stands for (:meth:`ecs_loco.core.mesh.ground.TriangleGround.segment_blocked`'s
any-hit cast then parity count; :func:`ecs_loco.core.mesh.queries.buried`'s
bounds test), so its answers are the same bits; what it saves is the numpy
temporaries and the Python between the calls, which on a level of many small
meshes cost more than the casts. ``TriangleGround.set_fused(False)`` takes the
unfused route again: the reference the tests compare with.

:func:`down_memo` is the plan-grid down cast answering a query it has
answered before for the same placement (the same bits of ``x``, ``z`` and
start) from a memo kept with the placement
(:meth:`ecs_loco.core.mesh.scene.Packed.fact`): a step's candidate routes,
lifts and leans ask the ground under the same path samples many times in a tick.

Shapes: points and segment ends ``(n, 3)`` world frame (m); the mesh set's
arrays as :class:`ecs_loco.core.mesh.scene.Packed` gives them.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel
from ecs_loco.core.mesh.broad import point_candidates
from ecs_loco.core.mesh.cast import cast_batch, crossings_batch
from ecs_loco.core.mesh.plan_grid import down_batch

__all__ = ["MEMO_SLOTS", "blocked_batch", "down_memo", "memo_table", "within_solid_batch"]


@_kernel
def blocked_batch(pa: np.ndarray, pb: np.ndarray, length: np.ndarray, parity: np.ndarray, include: int,
                  flags: np.ndarray, rot: np.ndarray, trans: np.ndarray, wlo: np.ndarray, whi: np.ndarray, node0: np.ndarray,
                  tri0: np.ndarray, bx0: float, bz0: float, bcell: float, bnx: int, bnz: int, bstarts: np.ndarray,
                  bitems: np.ndarray, bloose: np.ndarray, lo: np.ndarray, hi: np.ndarray, left: np.ndarray,
                  start: np.ndarray, count: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray,
                  normal: np.ndarray, out: np.ndarray) -> None:
    """``out[i]`` ``(n,)`` bool: whether segment ``pa[i] -> pb[i]`` ``(n, 3)`` touches a face of the meshes of
    ``include`` (either side, grazing counts) or starts inside one (odd crossings along unit ``parity`` ``(3,)``).

    ``length`` ``(n,)``: each segment's length as numpy's ``einsum`` gives it
    (which may fuse its multiply-adds, so it is taken, not recomputed). The
    unit direction is the numpy route's (``(0, 1, 0)`` for a segment of no
    length, or of NaN length), an any-hit cast of that reach, then the parity
    count from the start of the segments nothing hit.
    """
    n = pa.shape[0]
    o = np.empty((n, 3))
    unit = np.empty((n, 3))
    for i in range(n):
        d0, d1, d2 = pb[i, 0] - pa[i, 0], pb[i, 1] - pa[i, 1], pb[i, 2] - pa[i, 2]
        o[i, 0], o[i, 1], o[i, 2] = pa[i, 0], pa[i, 1], pa[i, 2]
        g = length[i]
        if g > 0.0:
            unit[i, 0], unit[i, 1], unit[i, 2] = d0 / g, d1 / g, d2 / g
        else:
            unit[i, 0], unit[i, 1], unit[i, 2] = 0.0, 1.0, 0.0
    t = np.empty(n)
    inst = np.empty(n, np.int64)
    tri = np.empty(n, np.int64)
    point = o.copy()
    nrm = np.zeros((n, 3))
    cast_batch(o, unit, length, 0.0, include, False, True, flags, rot, trans, wlo, whi, node0, tri0, bx0, bz0, bcell,
               bnx, bnz, bstarts, bitems, bloose, lo, hi, left, start, count, v0, e1, e2, normal, t, inst, tri, point,
               nrm)
    m = 0
    for i in range(n):
        out[i] = inst[i] >= 0
        if not out[i]:
            m += 1
    if m == 0:
        return
    rest = np.empty((m, 3))
    rows = np.empty(m, np.int64)
    m = 0
    for i in range(n):
        if not out[i]:
            rest[m, 0], rest[m, 1], rest[m, 2] = o[i, 0], o[i, 1], o[i, 2]
            rows[m] = i
            m += 1
    crossed = np.zeros(m, np.int64)
    crossings_batch(rest, parity, include, flags, rot, trans, wlo, whi, node0, tri0, bx0, bz0, bcell, bnx, bnz,
                    bstarts, bitems, bloose, lo, hi, left, start, count, v0, e1, e2, crossed)
    for q in range(m):
        out[rows[q]] = (crossed[q] & 1) == 1


@_kernel
def within_solid_batch(points: np.ndarray, solid: np.ndarray, wlo: np.ndarray, whi: np.ndarray, bx0: float,
                       bz0: float, bcell: float, bnx: int, bnz: int, bstarts: np.ndarray, bitems: np.ndarray,
                       bloose: np.ndarray, out: np.ndarray) -> None:
    """``out[i]``: whether point ``points[i]`` ``(n, 3)`` lies in the world bounds ``wlo[k] <= p < whi[k]``
    ``(I, 3)`` of any instance ``k`` with ``solid[k]`` ``(I,)`` bool; NaN coordinates lie in none. ``out`` ``(n,)``
    bool, written where True. The instances are those the plan-view grid ``b*`` lists for the point: every
    instance whose bounds hold it is among them, so the answers are those of testing every solid."""
    total = solid.shape[0]
    near = np.empty(total, np.int64)
    for i in range(points.shape[0]):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        m = point_candidates(x, z, total, bx0, bz0, bcell, bnx, bnz, bstarts, bitems, bloose, near)
        for ck in range(m):
            k = near[ck]
            if solid[k] and wlo[k, 0] <= x < whi[k, 0] and wlo[k, 1] <= y < whi[k, 1] and wlo[k, 2] <= z < whi[k, 2]:
                out[i] = True
                break


#: Slots of a down-cast memo (a power of two): small enough to stay in a core's cache, which outweighs the misses
#: of a hundred creatures' queries taking each other's slots.
MEMO_SLOTS = 1 << 13


@_kernel
def _slot(a: int, b: int, c: int, mask: int) -> int:
    """The memo slot of the key ``(a, b, c)`` (the bit patterns of a query's floats)."""
    h = a * -7046029254386353131 ^ b * -4417276706812531889 ^ c * 1609587929392839161
    h ^= (h >> 31) & 0x1FFFFFFFF
    return h & mask


@_kernel
def down_memo(x: np.ndarray, z: np.ndarray, start: np.ndarray, bits: np.ndarray, include: int,
              flags: np.ndarray, rot: np.ndarray, trans: np.ndarray, wlo: np.ndarray, whi: np.ndarray,
              tri0: np.ndarray, bx0: float, bz0: float, bcell: float, bnx: int, bnz: int, bstarts: np.ndarray,
              bitems: np.ndarray, bloose: np.ndarray, gx0: np.ndarray, gz0: np.ndarray, gcell: np.ndarray,
              gnx: np.ndarray, gnz: np.ndarray, gstart0: np.ndarray, gstarts: np.ndarray, gitems: np.ndarray,
              gdata: np.ndarray, keys: np.ndarray, state: np.ndarray, vy: np.ndarray, vinst: np.ndarray,
              out_y: np.ndarray, out_inst: np.ndarray, out_tri: np.ndarray) -> None:
    """:func:`ecs_loco.core.mesh.plan_grid.down_batch` of ``(x, start, z)`` ``(n,)`` through a memo of answers.

    ``bits`` ``(n, 3)`` int64: the bit patterns of each query's ``x``, ``z``,
    ``start``; a query whose bits equal a remembered one's takes its answer
    (the same bits: the cast is a function of them and of the placement the
    memo belongs to), the rest are cast once each and remembered. The memo:
    ``keys`` ``(T, 3)`` int64, ``vy`` ``(T,)`` and ``vinst`` ``(T, 2)`` int64
    (instance, packed triangle) per slot, ``state`` ``(T + 1,)`` int64 (per
    slot 0 empty, -1 answered, else the call that claimed it; the last entry
    counts calls). A slot holds one key: a newer key takes it over.
    """
    n = x.shape[0]
    mask = keys.shape[0] - 1
    state[-1] += 1
    call = state[-1]
    miss = np.empty(n, np.int64)  # per query: the miss it waits for, or -1
    rows = np.empty(n, np.int64)
    slots = np.empty(n, np.int64)
    m = 0
    for i in range(n):
        a, b, c = bits[i, 0], bits[i, 1], bits[i, 2]
        h = _slot(a, b, c, mask)
        same = state[h] != 0 and keys[h, 0] == a and keys[h, 1] == b and keys[h, 2] == c
        if same and state[h] == -1:
            out_y[i], out_inst[i], out_tri[i] = vy[h], vinst[h, 0], vinst[h, 1]
            miss[i] = -1
        elif same and state[h] == call:
            miss[i] = vinst[h, 0]  # a query of this call already casting it
        else:
            keys[h, 0], keys[h, 1], keys[h, 2] = a, b, c
            state[h] = call
            vinst[h, 0] = m
            miss[i] = m
            rows[m] = i
            slots[m] = h
            m += 1
    if m == 0:
        return
    mx, mz, ms = np.empty(m), np.empty(m), np.empty(m)
    for q in range(m):
        mx[q], mz[q], ms[q] = x[rows[q]], z[rows[q]], start[rows[q]]
    y = np.empty(m)
    inst = np.empty(m, np.int64)
    tri = np.empty(m, np.int64)
    down_batch(mx, mz, ms, include, flags, rot, trans, wlo, whi, tri0, bx0, bz0, bcell, bnx, bnz, bstarts, bitems,
               bloose, gx0, gz0, gcell, gnx, gnz, gstart0, gstarts, gitems, gdata, y, inst, tri)
    for i in range(n):
        q = miss[i]
        if q >= 0:
            out_y[i], out_inst[i], out_tri[i] = y[q], inst[q], tri[q]
    for q in range(m):
        h = slots[q]
        if state[h] == call and vinst[h, 0] == q:  # still this miss's claim: remember the answer
            state[h] = -1
            vy[h], vinst[h, 0], vinst[h, 1] = y[q], inst[q], tri[q]


def memo_table(slots: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """An empty memo of ``slots`` (a power of two) for :func:`down_memo`: ``(keys, state, vy, vinst)``."""
    if slots < 1 or slots & (slots - 1):
        raise ValueError(f"memo slots must be a power of two, got {slots!r}")
    return (np.zeros((slots, 3), np.int64), np.zeros(slots + 1, np.int64), np.zeros(slots),
            np.zeros((slots, 2), np.int64))
