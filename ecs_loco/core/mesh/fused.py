"""Compiled queries that fold a mesh ground's numpy glue and its several kernel calls into one call.

Each kernel here makes, per query, exactly the arithmetic and the kernel
calls of the route it stands for (:meth:`ecs_loco.core.mesh.ground.TriangleGround.segment_blocked`'s
any-hit cast then parity count; :func:`ecs_loco.core.mesh.queries.buried`'s
bounds test), so its answers are the same bits; what it saves is the numpy
temporaries and the Python between the calls, which on a level of many small
meshes cost more than the casts. ``TriangleGround.set_fused(False)`` takes the
unfused route again: the reference the tests compare with.

Shapes: points and segment ends ``(n, 3)`` world frame (m); the mesh set's
arrays as :class:`ecs_loco.core.mesh.scene.Packed` gives them.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel
from ecs_loco.core.mesh.broad import point_candidates
from ecs_loco.core.mesh.cast import cast_batch, crossings_batch

__all__ = ["blocked_batch", "within_solid_batch"]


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
