"""The face of a set of meshes nearest each point, and whether the point lies behind it (inside the mesh).

A penetration depth measured by a ray cast depends on where the ray starts:
cast from over a thin slab, it meets the near face and measures through to a
point by the far one. The nearest face does not: a point inside a closed mesh
is as deep as its distance to the nearest face, along that face's normal.

One compiled call answers a batch: per point, per mesh whose flags the query
includes and whose world bounds lie within the point's reach, the point is
carried into the mesh's frame and its tree walked nearer child first,
pruning every node further than the nearest face so far. Float64, a fixed
order of operations: the same batch gives the same bits on one machine.

Shapes: ``points`` ``(n, 3)`` world, ``reach`` ``(n,)`` metres; the mesh set
is :class:`ecs_loco.core.mesh.scene.Packed`'s arrays; results ``(n,)`` /
``(n, 3)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel
from ecs_loco.core.mesh.cast import _closest_on_tri
from ecs_loco.core.mesh.scene import Packed

__all__ = ["NearestFaces", "TIE", "nearest", "nearest_batch"]

#: Faces whose nearest points lie within this share of the distance of each other are tied (a point nearest an
#: edge or a vertex they share); the point is behind the surface only if it is behind every tied face.
TIE = 1e-9

#: Depth of the traversal stack (as the casts').
_STACK = 64


@_kernel
def _box_distance2(p, lo, hi, j):
    """Squared distance from ``p`` (3,) to box ``j`` of ``lo``/``hi`` (0 inside it)."""
    s = 0.0
    for a in range(3):
        if p[a] < lo[j, a]:
            g = lo[j, a] - p[a]
            s += g * g
        elif p[a] > hi[j, a]:
            g = p[a] - hi[j, a]
            s += g * g
    return s


@_kernel
def nearest_batch(points: np.ndarray, reach: np.ndarray, include: int, flags: np.ndarray, rot: np.ndarray,
                  trans: np.ndarray, wlo: np.ndarray, whi: np.ndarray, node0: np.ndarray, tri0: np.ndarray,
                  lo: np.ndarray, hi: np.ndarray, left: np.ndarray, start: np.ndarray, count: np.ndarray,
                  v0: np.ndarray, e1: np.ndarray, e2: np.ndarray, normal: np.ndarray, out_d: np.ndarray,
                  out_inst: np.ndarray, out_tri: np.ndarray, out_point: np.ndarray, out_behind: np.ndarray) -> None:
    """The nearest face of every point within its reach, either side counting.

    ``include``: bit mask; instance ``k`` counts where ``flags[k] & include``.
    Writes ``out_d`` (m, inf where no face lies within reach), ``out_inst``
    and ``out_tri`` (the instance and packed triangle, -1 for none),
    ``out_point`` (the world point of the face nearest; the point itself for
    none) and ``out_behind`` (the point lies behind that face, against its
    normal; behind every face tied with it, see :data:`TIE`).
    """
    n = points.shape[0]
    stack = np.empty(_STACK, np.int64)
    p = np.empty(3)
    q = np.empty(3)
    best_q = np.empty(3)
    for i in range(n):
        best = reach[i]
        best2 = best * best
        out_d[i] = np.inf
        out_inst[i] = -1
        out_tri[i] = -1
        out_behind[i] = False
        for a in range(3):
            out_point[i, a] = points[i, a]
        for k in range(flags.shape[0]):
            if (flags[k] & include) == 0:
                continue
            s = 0.0
            for a in range(3):
                g = max(wlo[k, a] - points[i, a], points[i, a] - whi[k, a], 0.0)
                s += g * g
            if s > best2:
                continue
            for a in range(3):  # the point in the mesh's frame: R^T (p - t)
                p[a] = ((points[i, 0] - trans[k, 0]) * rot[k, 0, a] + (points[i, 1] - trans[k, 1]) * rot[k, 1, a]
                        + (points[i, 2] - trans[k, 2]) * rot[k, 2, a])
            stack[0] = node0[k]
            sp = 1
            while sp > 0:
                sp -= 1
                nd = stack[sp]
                if _box_distance2(p, lo, hi, nd) > best2:
                    continue
                if left[nd] < 0:
                    for j in range(start[nd], start[nd] + count[nd]):
                        tj = tri0[k] + j
                        _closest_on_tri(p, v0[tj], e1[tj], e2[tj], q)
                        g0, g1, g2 = p[0] - q[0], p[1] - q[1], p[2] - q[2]
                        d = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
                        behind = g0 * normal[tj, 0] + g1 * normal[tj, 1] + g2 * normal[tj, 2] < 0.0
                        if out_inst[i] >= 0 and abs(d - out_d[i]) <= TIE * max(d, 1e-9):
                            out_behind[i] = out_behind[i] and behind
                        elif d <= best:
                            best = d
                            best2 = d * d
                            out_d[i] = d
                            out_inst[i] = k
                            out_tri[i] = tj
                            out_behind[i] = behind
                            for a in range(3):
                                best_q[a] = q[a]
                    continue
                a0 = node0[k] + left[nd]
                da = _box_distance2(p, lo, hi, a0)
                db = _box_distance2(p, lo, hi, a0 + 1)
                # The nearer child is walked first (pushed last).
                if da <= db:
                    stack[sp] = a0 + 1
                    stack[sp + 1] = a0
                else:
                    stack[sp] = a0
                    stack[sp + 1] = a0 + 1
                sp += 2
            if out_inst[i] == k:
                for a in range(3):
                    out_point[i, a] = (rot[k, a, 0] * best_q[0] + rot[k, a, 1] * best_q[1] + rot[k, a, 2] * best_q[2]
                                       + trans[k, a])


@dataclass(frozen=True, eq=False)
class NearestFaces:
    """The answers of :func:`nearest`, each of the batch shape ``S``.

    ``distance`` ``S`` m to the nearest face (inf where none lies within
    reach); ``behind`` ``S`` bool, the point lies behind that face (inside
    a closed mesh; under a single sheet); ``point`` ``S + (3,)`` the nearest
    point of the face (the point itself for none); ``mesh`` ``S`` int mesh id
    (-1 for none).
    """

    distance: np.ndarray
    behind: np.ndarray
    point: np.ndarray
    mesh: np.ndarray


def nearest(packed: Packed, points: np.ndarray, reach: np.ndarray, include: int) -> NearestFaces:
    """The nearest face of ``include`` to each of ``points`` ``(n, 3)`` within ``reach`` ``(n,)`` m."""
    n = points.shape[0]
    d = np.full(n, np.inf)
    inst = np.full(n, -1, np.int64)
    tri = np.full(n, -1, np.int64)
    point = np.array(points, np.float64)
    behind = np.zeros(n, bool)
    if n and packed.any(include):
        nearest_batch(np.ascontiguousarray(points, np.float64), np.ascontiguousarray(reach, np.float64), include,
                      *packed.instances(), *packed.nodes(), packed.v0, packed.e1, packed.e2, packed.normal, d, inst,
                      tri, point, behind)
    mesh = np.where(inst >= 0, packed.ids[np.maximum(inst, 0)] if packed.ids.size else -1, -1)
    return NearestFaces(d, behind, point, mesh)
