"""Compiled twin of :func:`ecs_loco.core.gait.tilt_by_body` (same operations and order, same bits).

In two halves around numpy's ``arctan2``: numpy's vectorised arctan2 and
libm's (which compiled code calls) differ in the last bit for some inputs,
so the angles themselves are left to numpy.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import kernel


def tilt_by_body(anchors, pairs, cos_yaw, sin_yaw, axis, threshold, limb_weight, min_spread, pitch_cs=None):
    """``gait.tilt_by_body``: the pairs' rises and spreads compiled, their angles from numpy, the means compiled."""
    n_bodies = len(cos_yaw)
    a, b, body = pairs[:, 0], pairs[:, 1], pairs[:, 2]
    zeros = np.zeros(n_bodies)
    cp, sp = (zeros, zeros) if pitch_cs is None else pitch_cs
    rise, spread, dy_abs = pair_parts(
        np.asarray(anchors, np.float64), a, b, body, cos_yaw, sin_yaw, axis == "pitch", pitch_cs is not None, cp, sp
    )
    return weighted_tilt(np.arctan2(rise, spread), spread, dy_abs, a, b, body, threshold, limb_weight,
                         float(min_spread), n_bodies)


def tilt_by_body_applies(anchors, pairs, cos_yaw, sin_yaw, axis, *rest, **kwargs) -> bool:
    """A known axis (the reference raises on any other)."""
    return axis == "pitch" or axis == "roll"


@kernel
def pair_parts(anchors, a, b, body, cos_yaw, sin_yaw, is_pitch, use_pitch, cos_p, sin_p):
    """Per pair ``(P,)``: the signed rise, the spread along the axis, the rise's size (``pair_tilt_cs``)."""
    n = a.shape[0]
    rise = np.empty(n)
    spread = np.empty(n)
    dy_abs = np.empty(n)
    for i in range(n):
        g = body[i]
        x = anchors[a[i], 0] - anchors[b[i], 0]
        y = anchors[a[i], 1] - anchors[b[i], 1]
        z = anchors[a[i], 2] - anchors[b[i], 2]
        cy, sy = cos_yaw[g], sin_yaw[g]
        dx = cy * x - sy * z
        dy = y
        dz = sy * x + cy * z
        if use_pitch:
            c, s = cos_p[g], sin_p[g]
            dy, dz = c * dy - s * dz, s * dy + c * dz
        along = dz if is_pitch else dx
        spread[i] = abs(along)
        rise[i] = dy * (-1.0 if along < 0.0 else 1.0)
        dy_abs[i] = abs(dy)
    return rise, spread, dy_abs


@kernel
def weighted_tilt(angle, spread, dy_abs, a, b, body, threshold, limb_weight, min_spread, n_bodies):
    """Each body's weighted mean angle, summed in pair order as ``np.bincount`` does; 0 without weight."""
    num = np.zeros(n_bodies)
    den = np.zeros(n_bodies)
    for i in range(angle.shape[0]):
        g = body[i]
        t = angle[i]
        if dy_abs[i] < threshold[g] or spread[i] == 0.0:
            t = 0.0
        weight = (0.5 * (limb_weight[a[i]] + limb_weight[b[i]])) * (1.0 if spread[i] > min_spread else 0.0)
        num[g] += t * weight
        den[g] += weight
    out = np.empty(n_bodies)
    for g in range(n_bodies):
        out[g] = num[g] / den[g] if den[g] > 0 else 0.0
    return out


@kernel
def centre_of_mass(root, mid, tip, limb_weight, limb_body, body_weight, body_position):
    """``ecs_loco.core.gait.centre_of_mass``: sums in limb order, as ``np.bincount`` adds them."""
    n_bodies = body_weight.shape[0]
    sums = np.zeros((n_bodies, 3))
    total = np.zeros(n_bodies)
    for i in range(limb_body.shape[0]):
        g = limb_body[i]
        w = limb_weight[i]
        total[g] += w
        for k in range(3):
            sums[g, k] += w * (((root[i, k] + mid[i, k]) + tip[i, k]) / 3.0)
    out = np.empty((n_bodies, 3))
    for g in range(n_bodies):
        t = total[g] + body_weight[g]
        for k in range(3):
            s = sums[g, k] + body_weight[g] * body_position[g, k]
            out[g, k] = s / t if t > 0 else body_position[g, k]
    return out
