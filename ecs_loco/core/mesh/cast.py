"""Compiled ray and sphere casts over a set of meshes, each with its own tree and rigid world transform.

One call answers a whole batch (every foot of every creature in a tick): a
loop over rays, and per ray over the meshes whose flags the query includes
and whose world bounds the ray meets. Each mesh's ray is carried into the
mesh's own frame (its tree is never rebuilt when the mesh moves) and the tree
is walked nearest child first, pruning every node beyond the nearest hit so
far. Arithmetic is float64 and the order of operations fixed, so the same
batch gives the same bits on one machine.

Shapes: rays ``origin``, ``direction`` ``(n, 3)`` world (directions unit
length), ``reach`` ``(n,)`` metres; a mesh set is the packed arrays of
:class:`ecs_loco.core.mesh.scene.Packed` (instance arrays ``(I, ...)``, tree
arrays concatenated over instances). Results are written into ``(n,)`` /
``(n, 3)`` output arrays.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel
from ecs_loco.core.mesh.broad import candidates, point_candidates

__all__ = ["cast_batch", "crossings_batch", "rect_batch", "within_any_batch"]

#: Depth of the traversal stack (a median-split tree of 2**40 triangles is shallower).
_STACK = 64


@_kernel
def _axis(o, d, a, b, t0, t1):
    """The ray's parameter interval ``[t0, t1]`` clipped to the slab ``a <= p <= b`` of one axis."""
    if d == 0.0:
        if o < a or o > b:
            return 1.0, 0.0
        return t0, t1
    inv = 1.0 / d
    ta = (a - o) * inv
    tb = (b - o) * inv
    if ta > tb:
        ta, tb = tb, ta
    return (ta if ta > t0 else t0), (tb if tb < t1 else t1)


@_kernel
def _enter(o0, o1, o2, d0, d1, d2, lo, hi, j, r, t1):
    """Entry distance of the ray into box ``j`` of ``lo``/``hi``, grown by ``r``, within ``[0, t1]``, or inf."""
    t0, t1 = _axis(o0, d0, lo[j, 0] - r, hi[j, 0] + r, 0.0, t1)
    if t0 > t1:
        return np.inf
    t0, t1 = _axis(o1, d1, lo[j, 1] - r, hi[j, 1] + r, t0, t1)
    if t0 > t1:
        return np.inf
    t0, t1 = _axis(o2, d2, lo[j, 2] - r, hi[j, 2] + r, t0, t1)
    if t0 > t1:
        return np.inf
    return t0


@_kernel
def _reach_span(o, d, reach, r):
    """``(a, b)``: the span along one axis of a ray from ``o`` along ``d`` out to ``reach`` (inf allowed), grown by
    ``r``; NaN (every instance a candidate) where ``d`` is NaN."""
    if d == 0.0:
        return o - r, o + r
    if d > 0.0:
        return o - r, o + reach * d + r
    if d < 0.0:
        return o + reach * d - r, o + r
    return np.nan, np.nan


@_kernel
def _inside(q0, q1, q2, v0, e1, e2):
    """Whether point ``q``, in the triangle's plane, lies in the closed triangle."""
    w0, w1, w2 = q0 - v0[0], q1 - v0[1], q2 - v0[2]
    d00 = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]
    d01 = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2]
    d11 = e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]
    d20 = w0 * e1[0] + w1 * e1[1] + w2 * e1[2]
    d21 = w0 * e2[0] + w1 * e2[1] + w2 * e2[2]
    den = d00 * d11 - d01 * d01
    v = (d11 * d20 - d01 * d21) / den
    u = (d00 * d21 - d01 * d20) / den
    return v >= 0.0 and u >= 0.0 and u + v <= 1.0


@_kernel
def _ray_tri(o, d, v0, e1, e2, j):
    """Möller-Trumbore distance of the ray to the closed triangle ``j`` (either side), or inf."""
    a0, a1, a2 = e1[j, 0], e1[j, 1], e1[j, 2]
    b0, b1, b2 = e2[j, 0], e2[j, 1], e2[j, 2]
    p0 = d[1] * b2 - d[2] * b1
    p1 = d[2] * b0 - d[0] * b2
    p2 = d[0] * b1 - d[1] * b0
    det = a0 * p0 + a1 * p1 + a2 * p2
    if det == 0.0:
        return np.inf
    inv = 1.0 / det
    s0, s1, s2 = o[0] - v0[j, 0], o[1] - v0[j, 1], o[2] - v0[j, 2]
    u = (s0 * p0 + s1 * p1 + s2 * p2) * inv
    if u < 0.0 or u > 1.0:
        return np.inf
    q0 = s1 * a2 - s2 * a1
    q1 = s2 * a0 - s0 * a2
    q2 = s0 * a1 - s1 * a0
    v = (d[0] * q0 + d[1] * q1 + d[2] * q2) * inv
    if v < 0.0 or u + v > 1.0:
        return np.inf
    t = (b0 * q0 + b1 * q1 + b2 * q2) * inv
    return t if t >= 0.0 else np.inf


@_kernel
def _sphere_point(o, d, c, r):
    """First distance >= 0 at which a sphere of radius r moving from o along d touches point c, or inf."""
    oc0, oc1, oc2 = o[0] - c[0], o[1] - c[1], o[2] - c[2]
    cc = oc0 * oc0 + oc1 * oc1 + oc2 * oc2 - r * r
    if cc <= 0.0:
        return 0.0
    b = d[0] * oc0 + d[1] * oc1 + d[2] * oc2
    h = b * b - cc
    if h < 0.0 or b > 0.0:
        return np.inf
    return -b - math.sqrt(h)


@_kernel
def _sphere_edge(o, d, a, ba, r):
    """First distance >= 0 at which the moving sphere touches segment ``a -> a + ba``, or inf."""
    oa0, oa1, oa2 = o[0] - a[0], o[1] - a[1], o[2] - a[2]
    baba = ba[0] * ba[0] + ba[1] * ba[1] + ba[2] * ba[2]
    bard = ba[0] * d[0] + ba[1] * d[1] + ba[2] * d[2]
    baoa = ba[0] * oa0 + ba[1] * oa1 + ba[2] * oa2
    rdoa = d[0] * oa0 + d[1] * oa1 + d[2] * oa2
    oaoa = oa0 * oa0 + oa1 * oa1 + oa2 * oa2
    best = np.inf
    # Already touching: the start is within r of the segment.
    s = min(max(baoa / baba, 0.0), 1.0)
    w0, w1, w2 = oa0 - s * ba[0], oa1 - s * ba[1], oa2 - s * ba[2]
    if w0 * w0 + w1 * w1 + w2 * w2 <= r * r:
        return 0.0
    aa = baba - bard * bard
    if aa > 1e-12 * baba:
        bb = baba * rdoa - baoa * bard
        cc = baba * oaoa - baoa * baoa - r * r * baba
        h = bb * bb - aa * cc
        if h >= 0.0:
            t = (-bb - math.sqrt(h)) / aa
            y = baoa + t * bard
            if t >= 0.0 and 0.0 <= y <= baba:
                best = t
    end = np.empty(3)
    for k in range(3):
        end[k] = a[k] + ba[k]
    t = _sphere_point(o, d, a, r)
    if t < best:
        best = t
    t = _sphere_point(o, d, end, r)
    if t < best:
        best = t
    return best


@_kernel
def _sphere_tri(o, d, r, v0, e1, e2, n):
    """First distance >= 0 at which the moving sphere touches the closed triangle, or inf."""
    dist0 = (o[0] - v0[0]) * n[0] + (o[1] - v0[1]) * n[1] + (o[2] - v0[2]) * n[2]
    dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2]
    if abs(dist0) <= r:
        if _inside(o[0] - dist0 * n[0], o[1] - dist0 * n[1], o[2] - dist0 * n[2], v0, e1, e2):
            return 0.0
    elif dist0 * dn < 0.0:
        s = 1.0 if dist0 > 0.0 else -1.0
        t = (s * r - dist0) / dn
        if _inside(o[0] + t * d[0] - s * r * n[0], o[1] + t * d[1] - s * r * n[1], o[2] + t * d[2] - s * r * n[2],
                   v0, e1, e2):
            return t
    best = _sphere_edge(o, d, v0, e1, r)
    t = _sphere_edge(o, d, v0, e2, r)
    if t < best:
        best = t
    a = np.empty(3)
    ba = np.empty(3)
    for k in range(3):
        a[k] = v0[k] + e1[k]
        ba[k] = e2[k] - e1[k]
    t = _sphere_edge(o, d, a, ba, r)
    if t < best:
        best = t
    return best


@_kernel
def _closest_on_tri(c, v0, e1, e2, out):
    """The point of the closed triangle nearest ``c``, written into ``out`` (3,)."""
    ap0, ap1, ap2 = c[0] - v0[0], c[1] - v0[1], c[2] - v0[2]
    d1 = e1[0] * ap0 + e1[1] * ap1 + e1[2] * ap2
    d2 = e2[0] * ap0 + e2[1] * ap1 + e2[2] * ap2
    bp0, bp1, bp2 = ap0 - e1[0], ap1 - e1[1], ap2 - e1[2]
    d3 = e1[0] * bp0 + e1[1] * bp1 + e1[2] * bp2
    d4 = e2[0] * bp0 + e2[1] * bp1 + e2[2] * bp2
    cp0, cp1, cp2 = ap0 - e2[0], ap1 - e2[1], ap2 - e2[2]
    d5 = e1[0] * cp0 + e1[1] * cp1 + e1[2] * cp2
    d6 = e2[0] * cp0 + e2[1] * cp1 + e2[2] * cp2
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    if d1 <= 0.0 and d2 <= 0.0:
        u, v = 0.0, 0.0
    elif d3 >= 0.0 and d4 <= d3:
        u, v = 1.0, 0.0
    elif d6 >= 0.0 and d5 <= d6:
        u, v = 0.0, 1.0
    elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        u, v = d1 / (d1 - d3), 0.0
    elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        u, v = 0.0, d2 / (d2 - d6)
    elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        u, v = 1.0 - w, w
    else:
        den = 1.0 / (va + vb + vc)
        u, v = vb * den, vc * den
    for k in range(3):
        out[k] = v0[k] + u * e1[k] + v * e2[k]


@_kernel
def cast_batch(origin: np.ndarray, direction: np.ndarray, reach: np.ndarray, radius: float, include: int, cull: bool, any_hit: bool,
               flags: np.ndarray, rot: np.ndarray, trans: np.ndarray, wlo: np.ndarray, whi: np.ndarray, node0: np.ndarray, tri0: np.ndarray,
               bx0: float, bz0: float, bcell: float, bnx: int, bnz: int, bstarts: np.ndarray, bitems: np.ndarray, bloose: np.ndarray,
               lo: np.ndarray, hi: np.ndarray, left: np.ndarray, start: np.ndarray, count: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray, normal: np.ndarray,
               out_t: np.ndarray, out_inst: np.ndarray, out_tri: np.ndarray, out_point: np.ndarray, out_normal: np.ndarray) -> None:
    """Nearest hit of every ray (``radius`` 0) or moving sphere (``radius`` > 0) within its reach.

    ``include``: bit mask; instance ``k`` counts where ``flags[k] & include``.
    ``cull``: only faces whose normal opposes the ray count. ``any_hit``: stop
    at the first hit found (then ``out_t`` is a hit distance, not the
    nearest). Writes ``out_t`` (inf on a miss), ``out_inst`` and ``out_tri``
    (the instance and the packed triangle, -1 on a miss), and on a hit the
    world contact point and the unit normal there, facing the ray. ``b*``: the
    instances' plan-view grid (:class:`ecs_loco.core.mesh.broad.Broad`), which
    picks the instances each ray's reach may meet.
    """
    n = origin.shape[0]
    stack = np.empty(_STACK, np.int64)
    o = np.empty(3)
    d = np.empty(3)
    c = np.empty(3)
    q = np.empty(3)
    total = flags.shape[0]
    mark = np.zeros(total, np.int64)
    near = np.empty(total, np.int64)
    for i in range(n):
        best = reach[i]
        out_t[i] = np.inf
        out_inst[i] = -1
        out_tri[i] = -1
        xa, xb = _reach_span(origin[i, 0], direction[i, 0], best, radius)
        za, zb = _reach_span(origin[i, 2], direction[i, 2], best, radius)
        m = candidates(xa, xb, za, zb, total, bx0, bz0, bcell, bnx, bnz, bstarts, bitems, bloose, mark, i + 1, near)
        for ck in range(m):
            k = near[ck]
            if (flags[k] & include) == 0:
                continue
            if _enter(origin[i, 0], origin[i, 1], origin[i, 2], direction[i, 0], direction[i, 1], direction[i, 2],
                      wlo, whi, k, radius, best) == np.inf:
                continue
            for a in range(3):  # the ray in the mesh's frame: R^T (p - t), R^T d
                o[a] = ((origin[i, 0] - trans[k, 0]) * rot[k, 0, a] + (origin[i, 1] - trans[k, 1]) * rot[k, 1, a]
                        + (origin[i, 2] - trans[k, 2]) * rot[k, 2, a])
                d[a] = direction[i, 0] * rot[k, 0, a] + direction[i, 1] * rot[k, 1, a] + direction[i, 2] * rot[k, 2, a]
            sp = 0
            stack[0] = node0[k]
            sp = 1
            while sp > 0:
                sp -= 1
                nd = stack[sp]
                if _enter(o[0], o[1], o[2], d[0], d[1], d[2], lo, hi, nd, radius, best) == np.inf:
                    continue
                if left[nd] < 0:
                    for j in range(start[nd], start[nd] + count[nd]):
                        tj = tri0[k] + j
                        if cull and d[0] * normal[tj, 0] + d[1] * normal[tj, 1] + d[2] * normal[tj, 2] >= 0.0:
                            continue
                        if radius > 0.0:
                            t = _sphere_tri(o, d, radius, v0[tj], e1[tj], e2[tj], normal[tj])
                        else:
                            t = _ray_tri(o, d, v0, e1, e2, tj)
                        if t <= best and t < out_t[i]:
                            best = t
                            out_t[i] = t
                            out_inst[i] = k
                            out_tri[i] = tj
                    if any_hit and out_inst[i] >= 0:
                        break
                    continue
                a0 = node0[k] + left[nd]
                ta = _enter(o[0], o[1], o[2], d[0], d[1], d[2], lo, hi, a0, radius, best)
                tb = _enter(o[0], o[1], o[2], d[0], d[1], d[2], lo, hi, a0 + 1, radius, best)
                if ta <= tb:
                    if tb != np.inf:
                        stack[sp] = a0 + 1
                        sp += 1
                    if ta != np.inf:
                        stack[sp] = a0
                        sp += 1
                else:
                    if ta != np.inf:
                        stack[sp] = a0
                        sp += 1
                    stack[sp] = a0 + 1
                    sp += 1
            if any_hit and out_inst[i] >= 0:
                break
        k = out_inst[i]
        if k < 0:
            continue
        tj = out_tri[i]
        t = out_t[i]
        for a in range(3):  # the hit ray's local frame again (the last instance visited may be another)
            o[a] = ((origin[i, 0] - trans[k, 0]) * rot[k, 0, a] + (origin[i, 1] - trans[k, 1]) * rot[k, 1, a]
                    + (origin[i, 2] - trans[k, 2]) * rot[k, 2, a])
            d[a] = direction[i, 0] * rot[k, 0, a] + direction[i, 1] * rot[k, 1, a] + direction[i, 2] * rot[k, 2, a]
            c[a] = o[a] + t * d[a]
        nrm = normal[tj]
        if radius > 0.0:
            _closest_on_tri(c, v0[tj], e1[tj], e2[tj], q)
            g0, g1, g2 = c[0] - q[0], c[1] - q[1], c[2] - q[2]
            g = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
            if g > 1e-12 * radius:
                ln = (g0 / g, g1 / g, g2 / g)
            else:
                s = -1.0 if d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2] > 0.0 else 1.0
                ln = (s * nrm[0], s * nrm[1], s * nrm[2])
        else:
            for a in range(3):
                q[a] = c[a]
            s = -1.0 if d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2] > 0.0 else 1.0
            ln = (s * nrm[0], s * nrm[1], s * nrm[2])
        for a in range(3):
            out_point[i, a] = rot[k, a, 0] * q[0] + rot[k, a, 1] * q[1] + rot[k, a, 2] * q[2] + trans[k, a]
            out_normal[i, a] = rot[k, a, 0] * ln[0] + rot[k, a, 1] * ln[1] + rot[k, a, 2] * ln[2]


@_kernel
def crossings_batch(points: np.ndarray, direction: np.ndarray, include: int, flags: np.ndarray, rot: np.ndarray, trans: np.ndarray, wlo: np.ndarray, whi: np.ndarray,
                    node0: np.ndarray, tri0: np.ndarray,
                    bx0: float, bz0: float, bcell: float, bnx: int, bnz: int, bstarts: np.ndarray, bitems: np.ndarray, bloose: np.ndarray,
                    lo: np.ndarray, hi: np.ndarray, left: np.ndarray, start: np.ndarray, count: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray,
                    out: np.ndarray) -> None:
    """Per point ``(n, 3)``: the number of faces of the included meshes crossed by the ray
    from it along ``direction`` ``(3,)`` (unit), summed over meshes, into ``out`` ``(n,)`` int. ``b*``: the
    instances' plan-view grid (only the meshes whose bounds hold the point count)."""
    stack = np.empty(_STACK, np.int64)
    o = np.empty(3)
    d = np.empty(3)
    total = flags.shape[0]
    near = np.empty(total, np.int64)
    for i in range(points.shape[0]):
        out[i] = 0
        px, pz = points[i, 0], points[i, 2]
        m = point_candidates(px, pz, total, bx0, bz0, bcell, bnx, bnz, bstarts, bitems, bloose, near)
        for ck in range(m):
            k = near[ck]
            if (flags[k] & include) == 0:
                continue
            outside = False
            for a in range(3):  # a point outside a mesh's bounds is outside the mesh
                if not (wlo[k, a] <= points[i, a] <= whi[k, a]):
                    outside = True
            if outside:
                continue
            for a in range(3):
                o[a] = ((points[i, 0] - trans[k, 0]) * rot[k, 0, a] + (points[i, 1] - trans[k, 1]) * rot[k, 1, a]
                        + (points[i, 2] - trans[k, 2]) * rot[k, 2, a])
                d[a] = direction[0] * rot[k, 0, a] + direction[1] * rot[k, 1, a] + direction[2] * rot[k, 2, a]
            stack[0] = node0[k]
            sp = 1
            while sp > 0:
                sp -= 1
                nd = stack[sp]
                if _enter(o[0], o[1], o[2], d[0], d[1], d[2], lo, hi, nd, 0.0, np.inf) == np.inf:
                    continue
                if left[nd] < 0:
                    for j in range(start[nd], start[nd] + count[nd]):
                        tj = tri0[k] + j
                        if _ray_tri(o, d, v0, e1, e2, tj) != np.inf:
                            out[i] += 1
                    continue
                stack[sp] = node0[k] + left[nd]
                stack[sp + 1] = node0[k] + left[nd] + 1
                sp += 2


@_kernel
def rect_batch(xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray, include: int, flags: np.ndarray, rot: np.ndarray, trans: np.ndarray, wlo: np.ndarray, whi: np.ndarray,
               node0: np.ndarray, tri0: np.ndarray,
               bx0: float, bz0: float, bcell: float, bnx: int, bnz: int, bstarts: np.ndarray, bitems: np.ndarray, bloose: np.ndarray,
               lo: np.ndarray, hi: np.ndarray, left: np.ndarray, start: np.ndarray, count: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray,
               out_top: np.ndarray, out_any: np.ndarray) -> None:
    """Per plan-view rectangle ``(n,)``: the highest world y of the included meshes' triangles whose
    plan-view bounds meet it (``out_top``, -inf for none) and whether any does (``out_any``).

    Exact per triangle bounds for meshes turned only about +Y; a mesh tilted
    any other way counts with its whole world bounds (conservative). ``b*``: the instances' plan-view grid.
    """
    stack = np.empty(_STACK, np.int64)
    total = flags.shape[0]
    mark = np.zeros(total, np.int64)
    near = np.empty(total, np.int64)
    for i in range(xa.shape[0]):
        out_top[i] = -np.inf
        out_any[i] = False
        m = candidates(xa[i], xb[i], za[i], zb[i], total, bx0, bz0, bcell, bnx, bnz, bstarts, bitems, bloose, mark,
                       i + 1, near)
        for ck in range(m):
            k = near[ck]
            if (flags[k] & include) == 0:
                continue
            if xa[i] > whi[k, 0] or xb[i] < wlo[k, 0] or za[i] > whi[k, 2] or zb[i] < wlo[k, 2]:
                continue
            if abs(rot[k, 1, 1] - 1.0) > 1e-12:
                out_any[i] = True
                if whi[k, 1] > out_top[i]:
                    out_top[i] = whi[k, 1]
                continue
            # The rectangle's corners in the mesh's frame (a turn about +Y), and their bounds.
            lx0, lx1, lz0, lz1 = np.inf, -np.inf, np.inf, -np.inf
            for cx in (xa[i], xb[i]):
                for cz in (za[i], zb[i]):
                    px = (cx - trans[k, 0]) * rot[k, 0, 0] + (cz - trans[k, 2]) * rot[k, 2, 0]
                    pz = (cx - trans[k, 0]) * rot[k, 0, 2] + (cz - trans[k, 2]) * rot[k, 2, 2]
                    lx0, lx1 = min(lx0, px), max(lx1, px)
                    lz0, lz1 = min(lz0, pz), max(lz1, pz)
            stack[0] = node0[k]
            sp = 1
            while sp > 0:
                sp -= 1
                nd = stack[sp]
                if lx0 > hi[nd, 0] or lx1 < lo[nd, 0] or lz0 > hi[nd, 2] or lz1 < lo[nd, 2]:
                    continue
                if hi[nd, 1] + trans[k, 1] <= out_top[i]:
                    continue
                if left[nd] < 0:
                    for j in range(start[nd], start[nd] + count[nd]):
                        tj = tri0[k] + j
                        ax, az = v0[tj, 0], v0[tj, 2]
                        bx, bz = ax + e1[tj, 0], az + e1[tj, 2]
                        cx, cz = ax + e2[tj, 0], az + e2[tj, 2]
                        if lx0 > max(ax, bx, cx) or lx1 < min(ax, bx, cx) or lz0 > max(az, bz, cz) or lz1 < min(az, bz, cz):
                            continue
                        top = max(v0[tj, 1], v0[tj, 1] + e1[tj, 1], v0[tj, 1] + e2[tj, 1]) + trans[k, 1]
                        out_any[i] = True
                        if top > out_top[i]:
                            out_top[i] = top
                    continue
                stack[sp] = node0[k] + left[nd]
                stack[sp + 1] = node0[k] + left[nd] + 1
                sp += 2


@_kernel
def within_any_batch(points: np.ndarray, lo: np.ndarray, hi: np.ndarray, out: np.ndarray) -> None:
    """``out[i]``: whether point ``points[i]`` ``(n, 3)`` lies in any box ``lo[k] <= p < hi[k]`` (``(k, 3)`` each,
    world frame); a point with a NaN coordinate is in none. ``out`` ``(n,)`` bool, written where True."""
    for i in range(points.shape[0]):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        for k in range(lo.shape[0]):
            if lo[k, 0] <= x < hi[k, 0] and lo[k, 1] <= y < hi[k, 1] and lo[k, 2] <= z < hi[k, 2]:
                out[i] = True
                break
