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


@kernel
def _box(p):
    """``(lo0, lo1, lo2, hi0, hi1, hi2)``: the bounding box of a leg's joints ``p`` ``(J, 3)`` (their frame)."""
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    for x in range(p.shape[0]):
        lo0, hi0 = min(lo0, p[x, 0]), max(hi0, p[x, 0])
        lo1, hi1 = min(lo1, p[x, 1]), max(hi1, p[x, 1])
        lo2, hi2 = min(lo2, p[x, 2]), max(hi2, p[x, 2])
    return lo0, lo1, lo2, hi0, hi1, hi2


@kernel
def _moment_excess(ai, ra, ra_max, r, bs_all, rb, allowed, moment, worst, slack, stop):
    """One moment of a leg ``ai`` ``(Ja, 3)`` (radii ``ra[r]``, the largest ``ra_max``) against the ``K`` other
    legs ``bs_all[r, k, moment]`` ``(Jb, 3)`` (radii ``rb[r, k]``): ``(worst, hit)``, the worst excess over
    ``allowed[r, k]`` found so far (``worst`` coming in) and whether a pair came too close where ``stop``."""
    Ja, K, Jb = ai.shape[0], bs_all.shape[1], bs_all.shape[3]
    hit = False
    alo0, alo1, alo2, ahi0, ahi1, ahi2 = _box(ai)
    for k in range(K):
        al = allowed[r, k]
        floor = worst if worst > 0.0 else 0.0
        rb_max = -np.inf
        for y in range(Jb - 1):
            rb_max = maximum(rb_max, rb[r, k, y])
        bs, bk = bs_all[r, k, moment], rb[r, k]
        blo0, blo1, blo2, bhi0, bhi1, bhi2 = _box(bs)
        g0 = max(max(blo0 - ahi0, alo0 - bhi0), 0.0)
        g1 = max(max(blo1 - ahi1, alo1 - bhi1), 0.0)
        g2 = max(max(blo2 - ahi2, alo2 - bhi2), 0.0)
        if ((ra_max + rb_max) - al) - math.sqrt((g0 * g0 + g1 * g1) + g2 * g2) + slack < floor:
            continue  # nothing of this pair could come deeper than what is already found
        depth = -np.inf
        for x in range(Ja - 1):
            for y in range(Jb - 1):
                # The bones' own boxes first: most pairs of two legs' bones are far apart.
                h0 = max(max(min(bs[y, 0], bs[y + 1, 0]) - max(ai[x, 0], ai[x + 1, 0]),
                             min(ai[x, 0], ai[x + 1, 0]) - max(bs[y, 0], bs[y + 1, 0])), 0.0)
                h1 = max(max(min(bs[y, 1], bs[y + 1, 1]) - max(ai[x, 1], ai[x + 1, 1]),
                             min(ai[x, 1], ai[x + 1, 1]) - max(bs[y, 1], bs[y + 1, 1])), 0.0)
                h2 = max(max(min(bs[y, 2], bs[y + 1, 2]) - max(ai[x, 2], ai[x + 1, 2]),
                             min(ai[x, 2], ai[x + 1, 2]) - max(bs[y, 2], bs[y + 1, 2])), 0.0)
                if ((ra[r, x] + bk[y]) - al) - math.sqrt((h0 * h0 + h1 * h1) + h2 * h2) + slack < floor:
                    continue
                d = (ra[r, x] + bk[y]) - _segment_distance(ai, x, bs, y)
                if d > depth:
                    depth = d
                if stop and d - al > 0.0:
                    hit = True
                    break
            if hit:
                break
        if hit:
            return worst, True
        v = depth - al
        if v > worst:
            worst = v
    return worst, False


@batched(rows=0, weight=64)  # a leg against the other legs' bones at up to tens of moments
def _excess_overlap(a, ra, b, rb, allowed, row, exact, moments, slack):
    m, S, Ja = a.shape[0], a.shape[1], a.shape[2]
    out = np.empty(m)
    for i in prange(m):
        r = row[i]
        # An entry not measured exactly stops at its first pair of bones found too close.
        stop = not exact[i]
        hit = False
        ra_max = -np.inf
        for x in range(Ja - 1):
            ra_max = maximum(ra_max, ra[r, x])
        worst = -np.inf
        for s in range(S):
            ai = a[i, s]
            worst, hit = _moment_excess(ai, ra, ra_max, r, b, rb, allowed, moments[s], worst, slack, stop)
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
