"""Compiled twins of :mod:`ecs_loco.core.short_move`: a shortened move's hips, one loop over the legs (same bits).

A hip is placed as ``transform_rows_into`` places it (``((p + R[:, 0] v0) + R[:, 1] v1) + R[:, 2] v2``)
and tested as ``leaves_reach_rows`` tests it; a leg's body indexes as numpy's integer indexing does
(negative from the end). Each ``applies`` checks only the types; the kernels check the shapes.
"""

from __future__ import annotations

import math

from ecs_loco.core.compiled._numba import checked_row, kernel
from ecs_loco.core.compiled.full_move import _typed


def hips_moved_applies(R, pos, limb_body, rest_root, moved, hips, out) -> bool:
    """float64 rotations ``(B, 3, 3)`` and rows, int ``limb_body``, bool ``moved``."""
    return (_typed("i", 1, limb_body) and _typed("b", 1, moved) and _typed("f", 3, R)
            and _typed("f", 2, pos, rest_root, hips, out))


def turn_kept_applies(R, pos, limb_body, rest_root, retry, hips0, anchors, reach, min_reach, fold_margin,
                      stretch_limit, hips1, hips_out, kept_out) -> bool:
    """float64 rotations, rows and radii, a float ``fold_margin``, int ``limb_body``, bool flags."""
    return (isinstance(fold_margin, float) and _typed("i", 1, limb_body) and _typed("b", 1, retry, kept_out)
            and _typed("f", 3, R) and _typed("f", 2, pos, rest_root, hips0, anchors, hips1, hips_out)
            and _typed("f", 1, reach, min_reach, stretch_limit))


@kernel
def _pose_shapes(R, pos, limb_body, rest_root, flags, hips, out):
    B, L = pos.shape[0], limb_body.shape[0]
    if R.shape[0] != B or R.shape[1] != 3 or R.shape[2] != 3 or pos.shape[1] != 3:
        raise ValueError("the rotations and positions must have shape (B, 3, 3) and (B, 3)")
    if rest_root.shape[0] != L or hips.shape[0] != L or out.shape[0] != L:
        raise ValueError("every limb column must have the rows of limb_body")
    if rest_root.shape[1] != 3 or hips.shape[1] != 3 or out.shape[1] != 3:
        raise ValueError("the limb rows must have 3 columns")
    return B


@kernel
def _body(limb_body, i, B):
    b = checked_row(limb_body[i], B, True)
    if b < 0:
        raise IndexError("a leg's body is out of range")
    return b


@kernel
def _hip(R, pos, rest_root, b, i):
    v0, v1, v2 = rest_root[i, 0], rest_root[i, 1], rest_root[i, 2]
    return (((pos[b, 0] + R[b, 0, 0] * v0) + R[b, 0, 1] * v1) + R[b, 0, 2] * v2,
            ((pos[b, 1] + R[b, 1, 0] * v0) + R[b, 1, 1] * v1) + R[b, 1, 2] * v2,
            ((pos[b, 2] + R[b, 2, 0] * v0) + R[b, 2, 1] * v1) + R[b, 2, 2] * v2)


@kernel
def hips_moved(R, pos, limb_body, rest_root, moved, hips, out):
    """``short_move.hips_moved``: per leg its hip placed again where its body moved, else copied."""
    B = _pose_shapes(R, pos, limb_body, rest_root, moved, hips, out)
    if moved.shape[0] != B:
        raise ValueError("hips_moved: moved must have shape (B,)")
    for i in range(limb_body.shape[0]):
        b = _body(limb_body, i, B)
        if moved[b]:
            out[i, 0], out[i, 1], out[i, 2] = _hip(R, pos, rest_root, b, i)
        else:
            out[i, 0], out[i, 1], out[i, 2] = hips[i, 0], hips[i, 1], hips[i, 2]
    return out


@kernel
def turn_kept(R, pos, limb_body, rest_root, retry, hips0, anchors, reach, min_reach, fold_margin, stretch_limit,
              hips1, hips_out, kept_out):
    """``short_move.turn_kept``: per leg of a retried body the tried hip and its band test, then the kept ones'."""
    B = _pose_shapes(R, pos, limb_body, rest_root, retry, hips1, hips_out)
    L = limb_body.shape[0]
    if (hips0.shape[0] != L or anchors.shape[0] != L or reach.shape[0] != L or min_reach.shape[0] != L
            or hips0.shape[1] != 3 or anchors.shape[1] != 3):
        raise ValueError("turn_kept: hips0, anchors, reach and min_reach must have the rows of limb_body")
    if retry.shape[0] != B or kept_out.shape[0] != B or stretch_limit.shape[0] != B:
        raise ValueError("turn_kept: retry, kept_out and stretch_limit must have shape (B,)")
    for b in range(B):
        kept_out[b] = retry[b]
    for i in range(L):
        b = _body(limb_body, i, B)
        if not retry[b]:
            hips_out[i, 0], hips_out[i, 1], hips_out[i, 2] = hips1[i, 0], hips1[i, 1], hips1[i, 2]
            continue
        h0, h1, h2 = _hip(R, pos, rest_root, b, i)
        hips_out[i, 0], hips_out[i, 1], hips_out[i, 2] = h0, h1, h2
        lo, hi = min_reach[i], reach[i]
        r_min = lo + fold_margin * (hi - lo)
        sl = stretch_limit[b]
        r_max = (sl if sl < 1.0 or sl != sl else 1.0) * hi  # np.minimum(sl, 1.0), NaN kept
        p0, p1, p2 = anchors[i, 0], anchors[i, 1], anchors[i, 2]
        e0, e1, e2 = hips0[i, 0] - p0, hips0[i, 1] - p1, hips0[i, 2] - p2
        g0, g1, g2 = h0 - p0, h1 - p1, h2 - p2
        d0 = math.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
        d1 = math.sqrt((g0 * g0 + g1 * g1) + g2 * g2)
        if (d1 > r_max and d1 > d0) or (d1 < r_min and d1 < d0):
            kept_out[b] = False
    any_kept = False
    for i in range(L):
        b = _body(limb_body, i, B)
        if retry[b] and not kept_out[b]:
            hips_out[i, 0], hips_out[i, 1], hips_out[i, 2] = hips1[i, 0], hips1[i, 1], hips1[i, 2]
    for b in range(B):
        if kept_out[b]:
            any_kept = True
    return any_kept
