"""Compiled twins of :mod:`ecs_loco.core.clearance` (same operations and order, same bits).

The segment distance below repeats :func:`ecs_loco.core.clearance.segment_distance`
step for step on one pair of segments, so each measured pair gives the
reference's bits; :func:`excess_overlap` prunes more finely than its reference
(per moment against the worst overlap found so far, then per bone pair), which
skips only pairs that could not change the result.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.clearance import _DEGENERATE, BOUND_SLACK
from ecs_loco.core.compiled._numba import batched, kernel, maximum, minimum, prange
from ecs_loco.core.compiled.vec import F64, frozen


@kernel
def _clamp01(x):
    return minimum(maximum(x, 0.0), 1.0)


@kernel
def _segment_distance(p, i, q, j):
    """Distance between segment ``p[i]→p[i+1]`` and ``q[j]→q[j+1]`` (joint arrays ``(J, 3)``)."""
    p00, p01, p02 = p[i, 0], p[i, 1], p[i, 2]
    q00, q01, q02 = q[j, 0], q[j, 1], q[j, 2]
    u0, u1, u2 = p[i + 1, 0] - p00, p[i + 1, 1] - p01, p[i + 1, 2] - p02
    v0, v1, v2 = q[j + 1, 0] - q00, q[j + 1, 1] - q01, q[j + 1, 2] - q02
    r0, r1, r2 = p00 - q00, p01 - q01, p02 - q02
    a = (u0 * u0 + u1 * u1) + u2 * u2
    e = (v0 * v0 + v1 * v1) + v2 * v2
    b = (u0 * v0 + u1 * v1) + u2 * v2
    c = (u0 * r0 + u1 * r1) + u2 * r2
    f = (v0 * r0 + v1 * r1) + v2 * r2
    a_pt = a <= _DEGENERATE
    e_pt = e <= _DEGENERATE
    a_safe = 1.0 if a_pt else a
    e_safe = 1.0 if e_pt else e
    denom = a * e - b * b
    if denom > _DEGENERATE * maximum(a * e, 1.0):
        s = (b * f - c * e) / (denom if denom > 0.0 else 1.0)
    else:
        s = 0.0
    s = _clamp01(s)
    t = (b * s + f) / e_safe
    t_lo = t < 0.0
    t_hi = t > 1.0
    t = _clamp01(t)
    if t_lo:
        s = _clamp01(-c / a_safe)
    elif t_hi:
        s = _clamp01((b - c) / a_safe)
    if a_pt:
        s = 0.0
    elif e_pt:
        s = _clamp01(-c / a_safe)
    if e_pt:
        t = 0.0
    elif a_pt:
        t = _clamp01(f / e_safe)
    g0 = (r0 + u0 * s) - v0 * t
    g1 = (r1 + u1 * s) - v1 * t
    g2 = (r2 + u2 * s) - v2 * t
    return math.sqrt((g0 * g0 + g1 * g1) + g2 * g2)


@batched(rows=0, weight=16)  # 4 x 4 bone pairs a row
def _chain_depth_rows(a, ra, b, rb):
    """``(N,)`` chain depths of ``(N, Ja, 3)`` and ``(N, Jb, 3)`` joint rows with ``(N, Ja-1)``, ``(N, Jb-1)`` radii."""
    n = a.shape[0]
    out = np.empty(n)
    for r in prange(n):
        worst = -np.inf
        for i in range(a.shape[1] - 1):
            for j in range(b.shape[1] - 1):
                d = (ra[r, i] + rb[r, j]) - _segment_distance(a[r], i, b[r], j)
                if d > worst or d != d:
                    worst = d
        out[r] = worst
    return out


def chain_depth(a, ra, b, rb):
    """``chain_depth`` of broadcast batches: the rows are laid out flat, then measured in one loop."""
    a, ra, b, rb = (np.asarray(x, np.float64) for x in (a, ra, b, rb))
    batch = np.broadcast_shapes(a.shape[:-2], ra.shape[:-1], b.shape[:-2], rb.shape[:-1])
    fa, fra, fb, frb = (np.ascontiguousarray(np.broadcast_to(x, batch + x.shape[tail:]).reshape((-1,) + x.shape[tail:]))
                        for x, tail in ((a, -2), (ra, -1), (b, -2), (rb, -1)))
    # The joints frozen, as excess_overlap's are: the segment distance both measure compiles once.
    return _chain_depth_rows(frozen(fa), fra, frozen(fb), frb).reshape(batch)


def chain_depth_applies(a, ra, b, rb) -> bool:
    """Float64 arrays whose bones and radii fit (else the reference, which raises or broadcasts as numpy does)."""
    if not all(type(x) is np.ndarray and x.dtype == F64 for x in (a, ra, b, rb)):
        return False
    if a.ndim < 3 or b.ndim < 3 or a.shape[-1] != 3 or b.shape[-1] != 3 or ra.ndim < 1 or rb.ndim < 1:
        return False
    if ra.shape[-1] != a.shape[-2] - 1 or rb.shape[-1] != b.shape[-2] - 1 or a.shape[-2] < 2 or b.shape[-2] < 2:
        return False
    try:
        np.broadcast_shapes(a.shape[:-2], ra.shape[:-1], b.shape[:-2], rb.shape[:-1])
    except ValueError:
        return False
    return True

#: Entries one thread measures in turn with one set of scratch arrays (fewer allocations); the entries are
#: independent, so any grouping gives the same results.
CHUNK = 16


@kernel
def _box(p, start, stop):
    """``(lo0, lo1, lo2, hi0, hi1, hi2)``: the bounding box of joints ``p[start:stop]`` of ``p`` ``(J, 3)``."""
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    for x in range(start, stop):
        lo0, hi0 = min(lo0, p[x, 0]), max(hi0, p[x, 0])
        lo1, hi1 = min(lo1, p[x, 1]), max(hi1, p[x, 1])
        lo2, hi2 = min(lo2, p[x, 2]), max(hi2, p[x, 2])
    return lo0, lo1, lo2, hi0, hi1, hi2


@kernel
def _boxes_into(p, out):
    """The boxes of a leg's joints ``p`` ``(J, 3)`` into ``out`` ``(J, 6)`` (``lo`` then ``hi``, same frame):
    row 0 the whole leg's, row ``1 + x`` bone ``x``'s (joints ``x`` and ``x + 1``)."""
    J = p.shape[0]
    out[0, 0], out[0, 1], out[0, 2], out[0, 3], out[0, 4], out[0, 5] = _box(p, 0, J)
    for x in range(J - 1):
        out[1 + x, 0], out[1 + x, 1], out[1 + x, 2], out[1 + x, 3], out[1 + x, 4], out[1 + x, 5] = _box(p, x, x + 2)


@kernel
def _gap(a, i, b, j):
    """The distance between boxes ``a[i]`` and ``b[j]`` (rows of 6 as :func:`_boxes_into` writes)."""
    g0 = max(max(b[j, 0] - a[i, 3], a[i, 0] - b[j, 3]), 0.0)
    g1 = max(max(b[j, 1] - a[i, 4], a[i, 1] - b[j, 4]), 0.0)
    g2 = max(max(b[j, 2] - a[i, 5], a[i, 2] - b[j, 5]), 0.0)
    return math.sqrt((g0 * g0 + g1 * g1) + g2 * g2)


@kernel
def _other_boxes(b, rb, row, moments):
    """``(boxes, rb_max)`` of the other legs ``b`` ``(n, K, S_b, Jb, 3)`` at moments ``moments`` ``(S,)``, for
    the rows named in ``row`` ``(m,)`` (the rest left unwritten): ``boxes`` ``(n, K, S, Jb, 6)`` as
    :func:`_boxes_into` writes them, ``rb_max`` ``(n, K)`` each other leg's largest radius of ``rb``
    ``(n, K, Jb-1)``. Computed once for a whole batch: every entry of a row meets the same other legs."""
    n, K, Jb, S = b.shape[0], b.shape[1], b.shape[3], moments.shape[0]
    boxes = np.empty((n, K, S, Jb, 6))
    rb_max = np.empty((n, K))
    used = np.zeros(n, np.bool_)
    for i in range(row.shape[0]):
        used[row[i]] = True
    for r in range(n):
        if not used[r]:
            continue
        for k in range(K):
            top = -np.inf
            for y in range(Jb - 1):
                top = maximum(top, rb[r, k, y])
            rb_max[r, k] = top
            for s in range(S):
                _boxes_into(b[r, k, moments[s]], boxes[r, k, s])
    return boxes, rb_max


@kernel
def _pair_depth(ai, abox, ra, r, bs, bbox, bk, al, floor, slack, stop):
    """``(depth, hit)``: the deepest overlap of leg ``ai`` ``(Ja, 3)`` (boxes ``abox`` ``(Ja, 6)``, radii
    ``ra[r]``) with leg ``bs`` ``(Jb, 3)`` (boxes ``bbox``, radii ``bk``) over the bone pairs that could come
    deeper than ``floor`` past ``al``, and whether one came past ``al`` where ``stop`` (the measure then stops)."""
    depth = -np.inf
    for x in range(ai.shape[0] - 1):
        for y in range(bs.shape[0] - 1):
            # The bones' own boxes first: most pairs of two legs' bones are far apart.
            if ((ra[r, x] + bk[y]) - al) - _gap(abox, 1 + x, bbox, 1 + y) + slack < floor:
                continue
            d = (ra[r, x] + bk[y]) - _segment_distance(ai, x, bs, y)
            if d > depth:
                depth = d
            if stop and d - al > 0.0:
                return depth, True
    return depth, False


@kernel
def _moment_excess(ai, abox, ra, ra_max, r, b, moment, boxes, s, rb, rb_max, allowed, worst, slack, stop):
    """One moment of a leg ``ai`` ``(Ja, 3)`` (boxes ``abox`` ``(Ja, 6)``, radii ``ra[r]``, the largest
    ``ra_max``) against the ``K`` other legs ``b[r, k, moment]`` ``(Jb, 3)`` (boxes ``boxes[r, k, s]``, radii
    ``rb[r, k]``, the largest ``rb_max[r, k]``, :func:`_other_boxes`): ``(worst, hit)``, the worst excess
    over ``allowed[r, k]`` found so far (``worst`` coming in) and whether a pair came too close where ``stop``."""
    for k in range(b.shape[1]):
        al = allowed[r, k]
        floor = worst if worst > 0.0 else 0.0
        if ((ra_max + rb_max[r, k]) - al) - _gap(abox, 0, boxes[r, k, s], 0) + slack < floor:
            continue  # nothing of this pair could come deeper than what is already found
        depth, hit = _pair_depth(ai, abox, ra, r, b[r, k, moment], boxes[r, k, s], rb[r, k], al, floor, slack, stop)
        if hit:
            return worst, True
        v = depth - al
        if v > worst:
            worst = v
    return worst, False


@kernel
def _all_moments_excess(poses, aboxes, ra, ra_max, r, b, moments, boxes, rb, rb_max, allowed, slack, bound):
    """The worst excess (``-inf``: no pair measured) of a leg posed at every moment, ``poses`` ``(S, Ja, 3)``
    with boxes ``aboxes`` ``(S, Ja, 6)``, against the other legs as :func:`_moment_excess` measures it
    (``bound`` ``(S, K)`` scratch).

    Each (moment, other leg) pair's bound (the largest radii less the allowed overlap less its boxes'
    gap, plus the slack) is at least any excess it can measure. The pair of the largest bound is measured
    first, then the others in order against the worst found so far: a pair skipped has a bound below a
    measured excess, so it cannot hold the maximum, and the maximum of the measured excesses does not
    depend on the order they are measured in (``max`` rounds nothing, and ``depth - al`` rounds the same
    whichever pair's depth is largest). The result is that of measuring every pair, in fewer pairs: the
    worst pair found first raises the floor the others must pass.
    """
    S, K = poses.shape[0], b.shape[1]
    top, s0, k0 = -np.inf, -1, -1
    for s in range(S):
        for k in range(K):
            v = ((ra_max + rb_max[r, k]) - allowed[r, k]) - _gap(aboxes[s], 0, boxes[r, k, s], 0) + slack
            bound[s, k] = v
            if v > top:
                top, s0, k0 = v, s, k
    worst = -np.inf
    if top < 0.0:
        return worst  # no pair could come past what is allowed
    for t in range(-1, S * K):
        if t < 0:
            s, k = s0, k0
        else:
            s, k = t // K, t % K
            if s == s0 and k == k0:
                continue
        floor = worst if worst > 0.0 else 0.0
        if bound[s, k] < floor:
            continue
        al = allowed[r, k]
        depth, _ = _pair_depth(poses[s], aboxes[s], ra, r, b[r, k, moments[s]], boxes[r, k, s], rb[r, k], al, floor,
                               slack, False)
        v = depth - al
        if v > worst:
            worst = v
    return worst


@batched(rows=0, weight=64)  # a leg against the other legs' bones at up to tens of moments
def _excess_overlap(a, ra, b, rb, allowed, row, exact, moments, slack):
    m, S, Ja = a.shape[0], a.shape[1], a.shape[2]
    boxes, rb_max = _other_boxes(b, rb, row, moments)
    out = np.empty(m)
    for chunk in prange((m + CHUNK - 1) // CHUNK):
        aboxes, bound = np.empty((S, Ja, 6)), np.empty((S, b.shape[1]))
        for i in range(chunk * CHUNK, min(m, (chunk + 1) * CHUNK)):
            r = row[i]
            ra_max = -np.inf
            for x in range(Ja - 1):
                ra_max = maximum(ra_max, ra[r, x])
            hit = False
            if exact[i]:
                for s in range(S):
                    _boxes_into(a[i, s], aboxes[s])
                worst = _all_moments_excess(a[i], aboxes, ra, ra_max, r, b, moments, boxes, rb, rb_max, allowed, slack,
                                            bound)
            else:
                # An entry not measured exactly stops at its first pair of bones found too close.
                worst = -np.inf
                for s in range(S):
                    _boxes_into(a[i, s], aboxes[s])
                    worst, hit = _moment_excess(a[i, s], aboxes[s], ra, ra_max, r, b, moments[s], boxes, s, rb,
                                                rb_max, allowed, worst, slack, True)
                    if hit:
                        break
            if hit:
                out[i] = np.inf
            else:
                out[i] = worst if worst > 0.0 else 0.0
    return out


def excess_overlap(a, ra, b, rb, allowed, row, exact=None, moments=None):
    """``excess_overlap`` of float64 arrays of the documented shapes and in-range int64 rows."""
    if exact is None:
        exact = np.ones(len(row), np.bool_)
    if moments is None:
        moments = np.arange(a.shape[1])
    return _excess_overlap(frozen(a), ra, frozen(b), rb, allowed, row, exact, moments, BOUND_SLACK)


def excess_overlap_applies(a, ra, b, rb, allowed, row, exact=None, moments=None) -> bool:
    """Float64 arrays of the documented shapes, int64 rows in range, ``exact`` None or ``(m,)`` bool, ``moments``
    None or ``(S,)`` int64 in range (anything else goes to the reference)."""
    if not all(type(x) is np.ndarray and x.dtype == F64 for x in (a, ra, b, rb, allowed)):
        return False
    if type(row) is not np.ndarray or row.dtype != np.int64 or row.shape != a.shape[:1]:
        return False
    if exact is not None and (type(exact) is not np.ndarray or exact.dtype != np.bool_ or exact.shape != row.shape):
        return False
    if a.ndim != 4 or b.ndim != 5:
        return False
    if moments is not None:
        if type(moments) is not np.ndarray or moments.dtype != np.int64 or moments.shape != a.shape[1:2]:
            return False
        if moments.size and (moments.min() < 0 or moments.max() >= b.shape[2]):
            return False
        b_moments = a.shape[1]
    else:
        b_moments = b.shape[2]
    if not (a.ndim == 4 and b.ndim == 5 and a.shape[-1] == 3 and b.shape[-1] == 3 and b_moments == a.shape[1]
            and ra.shape == (b.shape[0], a.shape[2] - 1) and rb.shape == b.shape[:2] + (b.shape[3] - 1,)
            and allowed.shape == b.shape[:2] and a.shape[2] > 1 and b.shape[3] > 1):
        return False
    return row.size == 0 or (row.min() >= 0 and row.max() < b.shape[0])
