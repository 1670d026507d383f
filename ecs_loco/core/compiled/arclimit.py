"""Compiled twins of :mod:`ecs_loco.core.arclimit`'s slide off a blocked arc: one loop over the bodies each (same bits).

:func:`slide_walls` tests each body's direction against its blocked samples and slides the hit ones
along the nearest wall; :func:`slide_kept` tests the slide's direction and picks the motion. The
arctangents between them stay numpy's. ``wrap_angle`` is ``(a + pi) % (2 pi) - pi`` with ``+pi``
sent to ``-pi``: Python's float remainder is numpy's (``fmod`` moved to the divisor's sign, +0.0 for
an exact multiple).

Each ``applies`` checks only the types; the kernels check the shapes and raise ``ValueError`` as their
references do.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.full_move import _typed

_PI = np.pi
_TWO_PI = 2.0 * np.pi


def slide_walls_applies(blocked, samples, sin_s, cos_s, angle, half, moving, local, hit_out, slid_out) -> bool:
    """bool ``(B, K)`` blocked samples and ``(B,)`` flags, float64 samples, columns and ``(B, 3)`` rows."""
    return (_typed("b", 2, blocked) and _typed("b", 1, moving, hit_out)
            and _typed("f", 1, samples, sin_s, cos_s, angle, half) and _typed("f", 2, local, slid_out))


def slide_kept_applies(blocked, samples, slid_angle, half, hit, slid, local, out) -> bool:
    """bool ``(B, K)`` blocked samples and ``(B,)`` hits, float64 samples, columns and ``(B, 3)`` rows."""
    return (_typed("b", 2, blocked) and _typed("b", 1, hit) and _typed("f", 1, samples, slid_angle, half)
            and _typed("f", 2, slid, local, out))


@kernel
def _offset(a, s):
    """``|wrap_angle(a - s)|`` as numpy takes it."""
    w = (a - s + _PI) % _TWO_PI - _PI
    if w >= _PI:
        w = -_PI
    return abs(w)


@kernel
def _in_arc(blocked, samples, b, angle, half):
    """Body ``b``'s direction ``angle`` lies within ``half`` of one of its blocked samples."""
    for k in range(samples.shape[0]):
        if blocked[b, k] and _offset(angle, samples[k]) <= half:
            return True
    return False


@kernel
def _shapes(blocked, samples, sin_s, cos_s, angle, half, flags, local, flags_out, rows_out):
    B, K = local.shape[0], blocked.shape[1]
    if blocked.shape[0] != B:
        raise ValueError("slide: blocked must have shape (B, K)")
    if samples.shape[0] != K or sin_s.shape[0] != K or cos_s.shape[0] != K:
        raise ValueError("slide: samples, sin_s and cos_s must have shape (K,)")
    if angle.shape[0] != B or half.shape[0] != B or flags.shape[0] != B or flags_out.shape[0] != B:
        raise ValueError("slide: angle, half and the flags must have shape (B,)")
    if local.shape[1] != 3 or rows_out.shape[0] != B or rows_out.shape[1] != 3:
        raise ValueError("slide: local and slid must have shape (B, 3)")


@kernel
def slide_walls(blocked, samples, sin_s, cos_s, angle, half, moving, local, hit_out, slid_out):
    """``arclimit.slide_walls``: per body the arc test, then the nearest blocked sample and the slide."""
    _shapes(blocked, samples, sin_s, cos_s, angle, half, moving, local, hit_out, slid_out)
    any_hit = False
    for b in range(local.shape[0]):
        slid_out[b, 0] = 0.0
        slid_out[b, 1] = 0.0
        slid_out[b, 2] = 0.0
        hit = moving[b] and _in_arc(blocked, samples, b, angle[b], half[b])
        hit_out[b] = hit
        if not hit:
            continue
        any_hit = True
        # np.argmin over the blocked samples' offsets (the others inf): the first of the least
        best, idx = np.inf, 0
        for k in range(samples.shape[0]):
            if blocked[b, k]:
                d = _offset(angle[b], samples[k])
                if d < best:
                    best, idx = d, k
        n0, n2 = sin_s[idx], cos_s[idx]
        l0, l1, l2 = local[b, 0], local[b, 1], local[b, 2]
        into = (l0 * n0 + l1 * 0.0) + l2 * n2
        into = into if (into > 0.0 or into != into) else 0.0  # np.maximum(into, 0.0): NaN kept, 0.0 on a tie
        slid_out[b, 0] = l0 - into * n0
        slid_out[b, 1] = l1 - into * 0.0
        slid_out[b, 2] = l2 - into * n2
    return any_hit


@kernel
def slide_kept(blocked, samples, slid_angle, half, hit, slid, local, out):
    """``arclimit.slide_kept``: per body the motion kept, the slide or nothing."""
    _shapes(blocked, samples, samples, samples, slid_angle, half, hit, local, hit, slid)
    B = local.shape[0]
    if out.shape[0] != B or out.shape[1] != 3:
        raise ValueError("slide_kept: out must have shape (B, 3)")
    for b in range(B):
        if not hit[b]:
            out[b, 0], out[b, 1], out[b, 2] = local[b, 0], local[b, 1], local[b, 2]
            continue
        s0, s1, s2 = slid[b, 0], slid[b, 1], slid[b, 2]
        ok = math.sqrt((s0 * s0 + s1 * s1) + s2 * s2) > 1e-6 and not _in_arc(blocked, samples, b, slid_angle[b],
                                                                              half[b])
        if ok:
            out[b, 0], out[b, 1], out[b, 2] = s0, s1, s2
        else:
            out[b, 0], out[b, 1], out[b, 2] = 0.0, 0.0, 0.0
    return out
