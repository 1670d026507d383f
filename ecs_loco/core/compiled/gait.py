"""Compiled twins of :func:`ecs_loco.core.gait.tilt_by_body`, ``centre_of_mass`` and ``fit_plane`` (same operations
and order, same bits).

In two halves around numpy's ``arctan2``: numpy's vectorised arctan2 and
libm's (which compiled code calls) differ in the last bit for some inputs,
so the angles themselves are left to numpy.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import checked_row, kernel
from ecs_loco.core.compiled._numba import minimum as _min
from ecs_loco.core.compiled.vec import F64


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


def fit_plane(points, weight, group, centre, min_spread):
    """``ecs_loco.core.gait.fit_plane``: the groups' moments summed in one loop over the points."""
    spread = np.ascontiguousarray(np.broadcast_to(np.asarray(min_spread, np.float64), (len(centre),)))
    return fit_plane_rows(points, weight, group, centre, spread)


def fit_plane_applies(points, weight, group, centre, min_spread) -> bool:
    """float64 points ``(N, 3)``, weights ``(N,)``, an int ``group`` ``(N,)``, centres ``(G, 3)``, a float or ``(G,)``."""
    return (
        type(points) is np.ndarray and points.dtype == np.float64 and points.ndim == 2 and points.shape[1] == 3
        and type(weight) is np.ndarray and weight.dtype == np.float64 and weight.shape == (len(points),)
        and type(group) is np.ndarray and group.dtype.kind == "i" and group.shape == (len(points),)
        and type(centre) is np.ndarray and centre.dtype == np.float64 and centre.ndim == 2 and centre.shape[1] == 3
        and np.ndim(min_spread) in (0, 1) and np.size(min_spread) in (1, len(centre))
    )


@kernel
def fit_plane_rows(points, weight, group, centre, min_spread):
    """Per group, as ``np.bincount`` sums (in point order from 0): the weight and its first and second moments."""
    G = centre.shape[0]
    acc = np.zeros((8, G))  # sw, dx, dz, y, dx dx, dz dz, dx dz, dx y; dz y below
    szy_sum = np.zeros(G)
    for i in range(points.shape[0]):
        g = checked_row(group[i], G, False)
        if g < 0:
            raise IndexError("group out of range")
        w = weight[i]
        dx = points[i, 0] - centre[g, 0]
        dz = points[i, 2] - centre[g, 2]
        y = points[i, 1]
        acc[0, g] += w * 1.0
        acc[1, g] += w * dx
        acc[2, g] += w * dz
        acc[3, g] += w * y
        acc[4, g] += w * (dx * dx)
        acc[5, g] += w * (dz * dz)
        acc[6, g] += w * (dx * dz)
        acc[7, g] += w * (dx * y)
        szy_sum[g] += w * (dz * y)
    coef = np.empty((G, 3))
    ok = np.empty(G, dtype=np.bool_)
    for g in range(G):
        sw = acc[0, g]
        safe = sw if sw > 0 else 1.0
        mx, mz, my = acc[1, g] / safe, acc[2, g] / safe, acc[3, g] / safe
        sxx = acc[4, g] / safe - mx * mx
        szz = acc[5, g] / safe - mz * mz
        sxz = acc[6, g] / safe - mx * mz
        sxy = acc[7, g] / safe - mx * my
        szy = szy_sum[g] / safe - mz * my
        det = sxx * szz - sxz * sxz
        half = 0.5 * (sxx + szz)
        q = half * half - det
        narrow = half - math.sqrt(q if (q > 0.0 or q != q) else 0.0)  # np.maximum keeps NaN
        good = (sw > 0) and (narrow >= min_spread[g] * min_spread[g]) and (det > 0)
        ok[g] = good
        if good:
            a = (sxy * szz - szy * sxz) / det
            b = (szy * sxx - sxy * sxz) / det
            coef[g, 0], coef[g, 1], coef[g, 2] = a, b, (my - a * mx) - b * mz
        else:
            coef[g, 0], coef[g, 1], coef[g, 2] = 0.0, 0.0, 0.0
    return coef, ok


def feet_plane(planted, position, lift_off, destination, progress, weight, member_limb, member_group, centre,
               min_spread):
    """``ecs_loco.core.gait.feet_plane``: the contact points of the listed feet and their plane in one call."""
    spread = np.ascontiguousarray(np.broadcast_to(np.asarray(min_spread, np.float64), (len(centre),)))
    coef = np.empty((len(centre), 3))
    ok = np.empty(len(centre), dtype=np.bool_)
    feet_plane_rows(planted, position, lift_off, destination, progress, weight, member_limb, member_group, centre,
                    spread, coef, ok)
    return coef, ok


def feet_plane_applies(planted, position, lift_off, destination, progress, weight, member_limb, member_group,
                       centre, min_spread) -> bool:
    """Feet as float64 ``(L, 3)`` rows and ``(L,)`` columns, int members, the rest as :func:`fit_plane_applies`.

    (Checked one argument at a time, without building the points :func:`fit_plane_applies` would check:
    this runs at every call, a few times a tick.)
    """
    L = len(planted)
    if type(planted) is not np.ndarray or planted.dtype != np.bool_ or planted.shape != (L,):
        return False
    for v in (position, lift_off, destination):
        if type(v) is not np.ndarray or v.dtype != F64 or v.shape != (L, 3):
            return False
    for v in (progress, weight):
        if type(v) is not np.ndarray or v.dtype != F64 or v.shape != (L,):
            return False
    if type(member_limb) is not np.ndarray or member_limb.dtype.kind != "i" or member_limb.ndim != 1:
        return False
    M = len(member_limb)
    return (
        type(member_group) is np.ndarray and member_group.dtype.kind == "i" and member_group.shape == (M,)
        and type(centre) is np.ndarray and centre.dtype == F64 and centre.ndim == 2 and centre.shape[1] == 3
        and np.ndim(min_spread) in (0, 1) and np.size(min_spread) in (1, len(centre))
    )


@kernel
def feet_plane_rows(planted, position, lift_off, destination, progress, weight, member_limb, member_group, centre,
                    min_spread, coef, ok):
    """``gait.contact_point`` of each listed foot (progress clipped as ``np.clip`` clips), then the planes, into
    ``coef`` ``(G, 3)`` and ``ok`` ``(G,)`` (handed in: an array the loop returns costs more to hand back)."""
    M = member_limb.shape[0]
    L = planted.shape[0]
    points = np.empty((M, 3))
    w = np.empty(M)
    for m in range(M):
        i = checked_row(member_limb[m], L, False)
        if i < 0:
            raise IndexError("member out of range for the feet")
        w[m] = weight[i]
        if planted[i]:
            points[m, 0], points[m, 1], points[m, 2] = position[i, 0], position[i, 1], position[i, 2]
        else:
            s = progress[i]
            if s == s:  # np.clip keeps NaN
                s = s if s > 0.0 else 0.0
                s = s if s < 1.0 else 1.0
            for k in range(3):
                points[m, k] = lift_off[i, k] + (destination[i, k] - lift_off[i, k]) * s
    c, o = fit_plane_rows(points, w, member_group, centre, min_spread)
    coef[:] = c
    ok[:] = o


def shortened_change(fraction, limb_body, pitch0, pitch1, roll0, roll1, y0, y1):
    """``ecs_loco.core.gait.shortened_change`` in one loop over the limbs and one over the bodies."""
    B = len(pitch0)
    # Outputs made here, not returned by the loop: a compiled call hands back a given array more cheaply.
    cols = np.empty((4, B))
    scale, pitch, roll, y = cols
    whole = np.empty(B, dtype=np.bool_)
    c = np.ascontiguousarray
    shortened_change_rows(fraction, limb_body, c(pitch0), c(pitch1), c(roll0), c(roll1), c(y0), c(y1), scale, whole,
                          pitch, roll, y)
    return scale, whole, pitch, roll, y


def shortened_change_applies(fraction, limb_body, pitch0, pitch1, roll0, roll1, y0, y1) -> bool:
    """float64 ``(L,)`` fractions and ``(B,)`` columns, an int ``limb_body`` ``(L,)``."""
    if type(fraction) is not np.ndarray or fraction.dtype != F64 or fraction.ndim != 1:
        return False
    if type(limb_body) is not np.ndarray or limb_body.dtype.kind != "i" or limb_body.shape != fraction.shape:
        return False
    shape = (len(pitch0),)
    for v in (pitch0, pitch1, roll0, roll1, y0, y1):  # (a loop, not a generator: this runs every tick)
        if type(v) is not np.ndarray or v.dtype != F64 or v.shape != shape:
            return False
    return True


@kernel
def shortened_change_rows(fraction, limb_body, pitch0, pitch1, roll0, roll1, y0, y1, scale, whole, pitch, roll, y):
    """The least share per body, taken in limb order as ``np.minimum.at`` takes it (NaN kept), then the change,
    into ``scale``, ``whole``, ``pitch``, ``roll`` and ``y`` ``(B,)``."""
    B = pitch0.shape[0]
    scale[:] = 1.0
    for i in range(fraction.shape[0]):
        b = checked_row(limb_body[i], B, False)
        if b < 0:
            raise IndexError("limb_body out of range for the bodies")
        s, t = scale[b], fraction[i]
        if s == s:
            scale[b] = t if t != t else _min(s, t)
    for b in range(B):
        s = scale[b]
        whole[b] = s >= 1.0
        if whole[b]:
            pitch[b], roll[b], y[b] = pitch1[b], roll1[b], y1[b]
        else:
            pitch[b] = pitch0[b] + (pitch1[b] - pitch0[b]) * s
            roll[b] = roll0[b] + (roll1[b] - roll0[b]) * s
            y[b] = y0[b] + (y1[b] - y0[b]) * s


def settled_tilt_applies(planted, limb_body, rides, alpha, pitch, pitch_target, roll, roll_target) -> bool:
    """Bool ``(L,)`` feet on int ``(L,)`` bodies, a bool ``(B,)`` and float64 ``(B,)`` columns."""
    if type(planted) is not np.ndarray or planted.dtype != np.bool_ or planted.ndim != 1:
        return False
    if type(limb_body) is not np.ndarray or limb_body.dtype.kind != "i" or limb_body.shape != planted.shape:
        return False
    B = len(pitch)
    if type(rides) is not np.ndarray or rides.dtype != np.bool_ or rides.shape != (B,):
        return False
    for v in (alpha, pitch, pitch_target, roll, roll_target):
        if type(v) is not np.ndarray or v.dtype != F64 or v.shape != (B,):
            return False
    return True


def settled_tilt(planted, limb_body, rides, alpha, pitch, pitch_target, roll, roll_target):
    """``gait.settled_tilt``: which bodies have a foot in the air, then the eased angles (outputs made here)."""
    out = np.empty((2, len(pitch)))
    settled_tilt_into(planted, limb_body, rides, alpha, pitch, pitch_target, roll, roll_target, out[0], out[1])
    return out[0], out[1]


@kernel
def settled_tilt_into(planted, limb_body, rides, alpha, pitch, pitch_target, roll, roll_target, out_pitch, out_roll):
    """Which bodies have a foot in the air, then the eased angles, in two loops, into ``out_pitch``, ``out_roll``."""
    B = pitch.shape[0]
    down = np.ones(B, np.bool_)
    for i in range(planted.shape[0]):
        b = checked_row(limb_body[i], B, False)
        if b < 0:
            raise ValueError("settled_tilt: a limb's body is out of range")
        if not planted[i]:
            down[b] = False
    for b in range(B):
        s = alpha[b] if down[b] or rides[b] else 0.0
        out_pitch[b] = pitch[b] + (pitch_target[b] - pitch[b]) * s
        out_roll[b] = roll[b] + (roll_target[b] - roll[b]) * s
