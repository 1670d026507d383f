"""Compiled twin of :func:`ecs_loco.core.ik_solve.solve_rows`, the two-bone kernel, one row at a time.

Every line below mirrors one step of ``ecs_loco.core.ik_solve._solve`` (and of
``_collinear_frame`` for the rare collinear chains) with the same operations
in the same order, so the two agree bit for bit; read that module for the
geometry. ``_max``/``_min`` return their second argument on ties, as numpy's
``maximum``/``minimum`` do for signed zeros.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import dot3 as _dot
from ecs_loco.core.compiled._numba import batched, kernel, prange
from ecs_loco.core.compiled._numba import maximum as _max
from ecs_loco.core.compiled._numba import minimum as _min
from ecs_loco.core.ik_solve import _ANTIPARALLEL2, _FLOOR2, _FLOOR_L12, _HALF_TURN2, _HINT_MIN_ARM2, _SIN2_PARALLEL


def solve_rows(batch, root, mid, tip, target, hint, hint_weight, position_weight):
    """``ik_solve.solve_rows`` of ``(n, 3)`` rows."""
    hw_rows = np.ascontiguousarray(np.broadcast_to(hint_weight, batch))
    use_hint = hint is not None and bool(np.any(hw_rows > 0.0))
    apply_pw = not (position_weight.ndim == 0 and float(position_weight) == 1.0)
    pw_rows = np.ascontiguousarray(np.broadcast_to(position_weight, batch))
    out_mid = np.empty(batch + (3,))
    out_tip = np.empty(batch + (3,))
    solve_two_bone_into(
        root, mid, tip, target, hint if use_hint else root, hw_rows, pw_rows, apply_pw, use_hint, out_mid, out_tip
    )
    return out_mid, out_tip


def solve_rows_applies(batch, root, mid, tip, target, hint, hint_weight, position_weight) -> bool:
    """One batch dimension, every point argument of the full ``(n, 3)`` shape."""
    if len(batch) != 1:
        return False
    shape = batch + (3,)
    return (root.shape == shape and mid.shape == shape and tip.shape == shape and target.shape == shape
            and (hint is None or hint.shape == shape))


@kernel
def _collinear_frame(ab0, ab1, ab2, bc0, bc1, bc2, at0, at1, at2, ah0, ah1, ah2, hint_on):
    l1s = _dot(ab0, ab1, ab2, ab0, ab1, ab2)
    l2s = _dot(bc0, bc1, bc2, bc0, bc1, bc2)
    if l1s > _FLOOR2:
        e0, e1, e2 = ab0, ab1, ab2
    elif l2s > _FLOOR2:
        e0, e1, e2 = bc0, bc1, bc2
    else:
        e0, e1, e2 = 0.0, 1.0, 0.0
    s = math.sqrt(_dot(e0, e1, e2, e0, e1, e2))
    e0, e1, e2 = e0 / s, e1 / s, e2 / s
    if l2s > _FLOOR2:
        f0, f1, f2, ref_s = bc0, bc1, bc2, l2s
    else:
        f0, f1, f2, ref_s = e0, e1, e2, 1.0
    done = False
    x0 = x1 = x2 = 0.0
    for lever in range(2):
        if lever == 0:
            if not hint_on:
                continue
            v0, v1, v2 = ah0, ah1, ah2
        else:
            v0, v1, v2 = at0, at1, at2
        c0 = v1 * f2 - v2 * f1
        c1 = v2 * f0 - v0 * f2
        c2 = v0 * f1 - v1 * f0
        if _dot(c0, c1, c2, c0, c1, c2) > (_SIN2_PARALLEL * _dot(v0, v1, v2, v0, v1, v2)) * ref_s + _FLOOR2:
            x0, x1, x2 = c0, c1, c2
            done = True
            break
    if not done:
        s = math.sqrt(ref_s)
        r0, r1, r2 = f0 / s, f1 / s, f2 / s
        y0, y1, y2 = -r0 * r1, -r1 * r1 + 1.0, -r2 * r1
        if _dot(y0, y1, y2, y0, y1, y2) > _SIN2_PARALLEL:
            x0, x1, x2 = y0, y1, y2
        else:
            x0, x1, x2 = -r0 * r0 + 1.0, -r1 * r0, -r2 * r0
    p = _dot(x0, x1, x2, e0, e1, e2)
    x0, x1, x2 = x0 - e0 * p, x1 - e1 * p, x2 - e2 * p
    s = math.sqrt(_dot(x0, x1, x2, x0, x1, x2))
    return e0, e1, e2, x0 / s, x1 / s, x2 / s


@kernel
def _bend_frame(A, B, C, i):
    """The part of row ``i``'s two-bone solve that needs no target: ``(collinear, l1s, l1, reach, diff, e0, e1,
    e2, k0, k1, k2)`` from the rest root, mid and tip ``A``, ``B``, ``C`` ``(n, 3)`` (``e``, ``k`` the bend
    frame's unit vectors, replaced by :func:`_solve_in_frame` where ``collinear``). Legs posed at many targets
    from one rest pose work it out once."""
    a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
    c0, c1, c2 = C[i, 0], C[i, 1], C[i, 2]
    bc0, bc1, bc2 = c0 - B[i, 0], c1 - B[i, 1], c2 - B[i, 2]
    ab0, ab1, ab2 = B[i, 0] - a0, B[i, 1] - a1, B[i, 2] - a2
    l1s = _dot(ab0, ab1, ab2, ab0, ab1, ab2)
    l2s = _dot(bc0, bc1, bc2, bc0, bc1, bc2)
    l1 = math.sqrt(l1s)
    l2 = math.sqrt(l2s)
    reach = l1 + l2
    diff = l1 - l2
    k0 = ab1 * bc2 - ab2 * bc1
    k1 = ab2 * bc0 - ab0 * bc2
    k2 = ab0 * bc1 - ab1 * bc0
    n2 = _dot(k0, k1, k2, k0, k1, k2)
    collinear = n2 <= (l1s * l2s) * _SIN2_PARALLEL + _FLOOR2
    e0, e1, e2 = ab0 / l1, ab1 / l1, ab2 / l1
    n = math.sqrt(n2)
    return collinear, l1s, l1, reach, diff, e0, e1, e2, k0 / n, k1 / n, k2 / n


@kernel
def _solve_row(A, B, C, T, H, hint_weight, position_weight, apply_position_weight, use_hint, out_mid, out_tip, i):
    """Row ``i`` with every branch of the numpy kernel (the block pass leaves collinear chains to it)."""
    _solve_in_frame(A, B, C, T, H, hint_weight, position_weight, apply_position_weight, use_hint,
                    _bend_frame(A, B, C, i), out_mid, out_tip, i)


@kernel
def _solve_in_frame(A, B, C, T, H, hint_weight, position_weight, apply_position_weight, use_hint, frame, out_mid,
                    out_tip, i):
    """:func:`_solve_row` given row ``i``'s :func:`_bend_frame` ``frame`` (the same operations, the same bits)."""
    collinear, l1s, l1, reach, diff, e0, e1, e2, k0, k1, k2 = frame
    a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
    c0, c1, c2 = C[i, 0], C[i, 1], C[i, 2]
    t0, t1, t2 = T[i, 0], T[i, 1], T[i, 2]
    if apply_position_weight:
        pw = position_weight[i]
        t0, t1, t2 = (t0 - c0) * pw + c0, (t1 - c1) * pw + c1, (t2 - c2) * pw + c2
    at0, at1, at2 = t0 - a0, t1 - a1, t2 - a2
    hw = hint_weight[i]
    ah0 = ah1 = ah2 = 0.0
    if use_hint:
        ah0, ah1, ah2 = H[i, 0] - a0, H[i, 1] - a1, H[i, 2] - a2

    d2 = _dot(at0, at1, at2, at0, at1, at2)
    d = math.sqrt(d2)
    r = _min(_max(d, abs(diff)), reach)
    if collinear:
        bc0, bc1, bc2 = c0 - B[i, 0], c1 - B[i, 1], c2 - B[i, 2]
        ab0, ab1, ab2 = B[i, 0] - a0, B[i, 1] - a1, B[i, 2] - a2
        e0, e1, e2, k0, k1, k2 = _collinear_frame(
            ab0, ab1, ab2, bc0, bc1, bc2, at0, at1, at2, ah0, ah1, ah2, use_hint and hw > 0.0
        )
    f0 = k1 * e2 - k2 * e1
    f1 = k2 * e0 - k0 * e2
    f2 = k0 * e1 - k1 * e0

    den = (l1 * r) * 2.0
    cos_a = _min(_max((r * r + diff * reach) / den, -1.0), 1.0)
    sin_a = (((r - diff) * (r + diff)) * (reach - r)) * (r + reach)
    sin_a = math.sqrt(_max(sin_a, 0.0)) / den
    if not (den > _FLOOR_L12) or cos_a * cos_a + sin_a * sin_a < 0.5:
        cos_a = 1.0
        sin_a = 0.0

    h0, h1, h2 = e0 * cos_a + f0 * sin_a, e1 * cos_a + f1 * sin_a, e2 * cos_a + f2 * sin_a
    if d2 > _FLOOR2:
        u0, u1, u2 = at0 / d, at1 / d, at2 / d
    else:
        u0, u1, u2 = h0, h1, h2
    s0, s1, s2 = h0 + u0, h1 + u1, h2 + u2
    ss = _dot(s0, s1, s2, s0, s1, s2)
    if ss < _ANTIPARALLEL2:
        s0, s1, s2 = u0 - h0, u1 - h1, u2 - h2
        ss = _dot(s0, s1, s2, s0, s1, s2)
    coef = (_dot(u0, u1, u2, k0, k1, k2) * 2.0) / ss
    k0, k1, k2 = k0 - s0 * coef, k1 - s1 * coef, k2 - s2 * coef
    w0 = u1 * k2 - u2 * k1
    w1 = u2 * k0 - u0 * k2
    w2 = u0 * k1 - u1 * k0

    if use_hint:
        v0 = u1 * w2 - u2 * w1
        v1 = u2 * w0 - u0 * w2
        v2 = u0 * w1 - u1 * w0
        p = _dot(ah0, ah1, ah2, w0, w1, w2)
        q = _dot(ah0, ah1, ah2, v0, v1, v2)
        h2q = p * p + q * q
        on = (
            (sin_a * sin_a) * l1s > (reach * reach) * _HINT_MIN_ARM2
            and h2q > _dot(ah0, ah1, ah2, ah0, ah1, ah2) * _SIN2_PARALLEL + _FLOOR2
            and hw > 0.0
        )
        if on:
            inv_h = 1.0 / math.sqrt(h2q)
            ch = _max(p * inv_h + 1.0, 0.0)
            sh = (q * inv_h) * hw
            norm2 = ch * ch + sh * sh
            if norm2 < _HALF_TURN2:
                sh = 1.0
                norm2 = 1.0
            cos_w = (ch * ch - sh * sh) / norm2
            sin_w = ((ch * sh) * 2.0) / norm2
            w0, w1, w2 = w0 * cos_w + v0 * sin_w, w1 * cos_w + v1 * sin_w, w2 * cos_w + v2 * sin_w

    along = l1 * cos_a
    side = l1 * sin_a
    out_mid[i, 0] = (u0 * along + w0 * side) + a0
    out_mid[i, 1] = (u1 * along + w1 * side) + a1
    out_mid[i, 2] = (u2 * along + w2 * side) + a2
    out_tip[i, 0] = u0 * r + a0
    out_tip[i, 1] = u1 * r + a1
    out_tip[i, 2] = u2 * r + a2


#: Rows per block of the vectorised pass. Its scratch has a fixed shape so the
#: compiler can prove the rows it reads and writes apart and vectorise the
#: loop (with a run-time size it would need too many overlap checks and give up).
_BLOCK = 256


@batched(rows=0)
def solve_two_bone_into(A, B, C, T, H, hint_weight, position_weight, apply_position_weight, use_hint, out_mid, out_tip):
    """Rows ``(n, 3)``; weights ``(n,)``; ``H`` is read only with ``use_hint``. Writes ``out_mid``, ``out_tip``.

    Written for speed: blocks of rows are copied into a structure of arrays and
    solved by a branch-free loop the compiler vectorises (the numpy kernel's
    guards as selects, the same operations and order); chains that are
    collinear, whose bend frame needs the numpy kernel's fallback search, are
    then solved again one at a time by :func:`_solve_row`. The blocks are solved apart, each in scratch
    of its own.
    """
    n = A.shape[0]
    for block in prange((n + _BLOCK - 1) // _BLOCK):
        S = np.empty((24, _BLOCK))
        start = block * _BLOCK
        m = min(_BLOCK, n - start)
        for j in range(m):
            i = start + j
            for k in range(3):
                S[k, j] = A[i, k]
                S[3 + k, j] = B[i, k]
                S[6 + k, j] = C[i, k]
                S[9 + k, j] = T[i, k]
                S[12 + k, j] = H[i, k] if use_hint else 0.0
            S[15, j] = hint_weight[i]
            S[16, j] = position_weight[i]
        for j in range(m, _BLOCK):  # the tail of the last block: defined values, results unused
            for k in range(17):
                S[k, j] = 1.0
        for i in range(_BLOCK):
            a0, a1, a2 = S[0, i], S[1, i], S[2, i]
            b0, b1, b2 = S[3, i], S[4, i], S[5, i]
            c0, c1, c2 = S[6, i], S[7, i], S[8, i]
            t0, t1, t2 = S[9, i], S[10, i], S[11, i]
            hw = S[15, i]
            pw = S[16, i]
            p0 = (t0 - c0) * pw + c0
            p1 = (t1 - c1) * pw + c1
            p2 = (t2 - c2) * pw + c2
            t0 = p0 if apply_position_weight else t0
            t1 = p1 if apply_position_weight else t1
            t2 = p2 if apply_position_weight else t2
            bc0, bc1, bc2 = c0 - b0, c1 - b1, c2 - b2
            ab0, ab1, ab2 = b0 - a0, b1 - a1, b2 - a2
            at0, at1, at2 = t0 - a0, t1 - a1, t2 - a2
            ah0, ah1, ah2 = S[12, i] - a0, S[13, i] - a1, S[14, i] - a2

            l1s = (ab0 * ab0 + ab1 * ab1) + ab2 * ab2
            l2s = (bc0 * bc0 + bc1 * bc1) + bc2 * bc2
            d2 = (at0 * at0 + at1 * at1) + at2 * at2
            l1 = math.sqrt(l1s)
            l2 = math.sqrt(l2s)
            d = math.sqrt(d2)
            reach = l1 + l2
            diff = l1 - l2
            shortest = abs(diff)
            r = d if d > shortest else shortest
            r = r if r < reach else reach

            k0 = ab1 * bc2 - ab2 * bc1
            k1 = ab2 * bc0 - ab0 * bc2
            k2 = ab0 * bc1 - ab1 * bc0
            n2 = (k0 * k0 + k1 * k1) + k2 * k2
            S[23, i] = 1.0 if n2 <= (l1s * l2s) * _SIN2_PARALLEL + _FLOOR2 else 0.0
            e0, e1, e2 = ab0 / l1, ab1 / l1, ab2 / l1
            nk = math.sqrt(n2)
            k0, k1, k2 = k0 / nk, k1 / nk, k2 / nk
            f0 = k1 * e2 - k2 * e1
            f1 = k2 * e0 - k0 * e2
            f2 = k0 * e1 - k1 * e0

            den = (l1 * r) * 2.0
            cos_a = (r * r + diff * reach) / den
            cos_a = cos_a if cos_a > -1.0 else -1.0
            cos_a = cos_a if cos_a < 1.0 else 1.0
            sin_a = (((r - diff) * (r + diff)) * (reach - r)) * (r + reach)
            sin_a = sin_a if sin_a > 0.0 else 0.0
            sin_a = math.sqrt(sin_a) / den
            lost = (not (den > _FLOOR_L12)) | (cos_a * cos_a + sin_a * sin_a < 0.5)
            cos_a = 1.0 if lost else cos_a
            sin_a = 0.0 if lost else sin_a

            h0, h1, h2 = e0 * cos_a + f0 * sin_a, e1 * cos_a + f1 * sin_a, e2 * cos_a + f2 * sin_a
            aim = d2 > _FLOOR2
            u0 = at0 / d if aim else h0
            u1 = at1 / d if aim else h1
            u2 = at2 / d if aim else h2
            s0, s1, s2 = h0 + u0, h1 + u1, h2 + u2
            ss = (s0 * s0 + s1 * s1) + s2 * s2
            anti = ss < _ANTIPARALLEL2
            s0 = u0 - h0 if anti else s0
            s1 = u1 - h1 if anti else s1
            s2 = u2 - h2 if anti else s2
            ss_anti = (s0 * s0 + s1 * s1) + s2 * s2
            ss = ss_anti if anti else ss
            coef = (((u0 * k0 + u1 * k1) + u2 * k2) * 2.0) / ss
            k0, k1, k2 = k0 - s0 * coef, k1 - s1 * coef, k2 - s2 * coef
            w0 = u1 * k2 - u2 * k1
            w1 = u2 * k0 - u0 * k2
            w2 = u0 * k1 - u1 * k0

            v0 = u1 * w2 - u2 * w1
            v1 = u2 * w0 - u0 * w2
            v2 = u0 * w1 - u1 * w0
            p = (ah0 * w0 + ah1 * w1) + ah2 * w2
            q = (ah0 * v0 + ah1 * v1) + ah2 * v2
            h2q = p * p + q * q
            on = (
                use_hint
                & ((sin_a * sin_a) * l1s > (reach * reach) * _HINT_MIN_ARM2)
                & (h2q > ((ah0 * ah0 + ah1 * ah1) + ah2 * ah2) * _SIN2_PARALLEL + _FLOOR2)
                & (hw > 0.0)
            )
            inv_h = 1.0 / math.sqrt(h2q)
            ch = p * inv_h + 1.0
            ch = ch if ch > 0.0 else 0.0
            sh = (q * inv_h) * hw
            norm2 = ch * ch + sh * sh
            half_turn = norm2 < _HALF_TURN2
            sh = 1.0 if half_turn else sh
            norm2 = 1.0 if half_turn else norm2
            cos_w = (ch * ch - sh * sh) / norm2
            sin_w = ((ch * sh) * 2.0) / norm2
            w0 = w0 * cos_w + v0 * sin_w if on else w0
            w1 = w1 * cos_w + v1 * sin_w if on else w1
            w2 = w2 * cos_w + v2 * sin_w if on else w2

            along = l1 * cos_a
            side = l1 * sin_a
            S[17, i] = (u0 * along + w0 * side) + a0
            S[18, i] = (u1 * along + w1 * side) + a1
            S[19, i] = (u2 * along + w2 * side) + a2
            S[20, i] = u0 * r + a0
            S[21, i] = u1 * r + a1
            S[22, i] = u2 * r + a2
        for j in range(m):
            i = start + j
            for k in range(3):
                out_mid[i, k] = S[17 + k, j]
                out_tip[i, k] = S[20 + k, j]
            if S[23, j] != 0.0:
                _solve_row(A, B, C, T, H, hint_weight, position_weight, apply_position_weight, use_hint, out_mid,
                           out_tip, i)
