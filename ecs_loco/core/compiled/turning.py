"""Compiled twins of :mod:`ecs_loco.core.turning` (same operations and order, same bits).

The turn lead comes in two halves around numpy's ``hypot`` (numpy's and libm's differ in the last bit
for some inputs)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import batched, checked_row, kernel, prange
from ecs_loco.core.turning import SPEED_FLOOR


def turn_lead(base, position, limb_body, lead, angle, step, cap):
    """``turning.turn_lead``: the turn's sines from numpy, the rest compiled."""
    c, s = np.cos(angle), np.sin(angle)
    tx, tz = turn_lead_parts(base, position, limb_body, lead, c, s)
    return capped_lead(tx, tz, np.hypot(tx, tz), step, limb_body, float(cap))


@batched(rows=0)
def turn_lead_parts(base, position, limb_body, lead, c, s):
    """The lead's ground-plane components ``tx, tz`` ``(n,)`` with the turn about each body's origin added."""
    n = base.shape[0]
    tx = np.empty(n)
    tz = np.empty(n)
    for i in prange(n):
        b = limb_body[i]
        dx = base[i, 0] - position[b, 0]
        dz = base[i, 2] - position[b, 2]
        tx[i] = (lead[i, 0] + (c[i] - 1.0) * dx) + s[i] * dz
        tz[i] = (lead[i, 2] + (c[i] - 1.0) * dz) - s[i] * dx
    return tx, tz


@batched(rows=0)
def capped_lead(tx, tz, length, step, limb_body, cap):
    """``(n, 3)`` leads ``(tx, 0, tz)`` shortened to at most ``cap`` times the body's step (``length = hypot(tx, tz)``)."""
    n = tx.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        d = length[i] if length[i] > SPEED_FLOOR else SPEED_FLOOR
        k = (cap * step[limb_body[i]]) / d
        k = 1.0 if 1.0 < k else k
        out[i, 0] = tx[i] * k
        out[i, 2] = tz[i] * k
    return out


@kernel
def stagger_fade(yaw_rate, ahead, speed, touched, limb_body, radius, full_ahead):
    n = limb_body.shape[0]
    out = np.empty(n)
    any_fade = False
    for i in range(n):
        b = limb_body[i]
        if not touched[b]:
            out[i] = 0.0
            continue
        tangential = abs(yaw_rate[b]) * radius[i]
        d = speed[b] + tangential
        d = d if d > SPEED_FLOOR else SPEED_FLOOR
        keep = abs(ahead[b]) / d
        f = (full_ahead - keep) / full_ahead
        f = f if f > 0.0 else 0.0
        f = f if f < 1.0 else 1.0
        out[i] = f
        any_fade = any_fade or f > 0.0
    return out, any_fade


@kernel
def turn_lead_angle(omega, ground_speed, limb_body, radius, duration, max_lead):
    """``turning.turn_lead_angle`` limb by limb (a body row out of range raises ``IndexError``)."""
    L = limb_body.shape[0]
    B = omega.shape[0]
    out = np.empty(L)
    for i in range(L):
        b = checked_row(limb_body[i], B, True)
        if b < 0:
            raise IndexError("turn_lead_angle: a limb's body is out of range")
        om = omega[b]
        a = abs(om)
        tangential = a * radius[i]
        den = tangential + ground_speed[b]
        den = SPEED_FLOOR if den < SPEED_FLOOR else den  # np.maximum(den, SPEED_FLOOR), NaN kept
        share = tangential / den
        # np.sign: +0.0 for either zero, NaN kept.
        sign = 1.0 if om > 0.0 else (-1.0 if om < 0.0 else (0.0 if om == 0.0 else om))
        lead = 0.5 * a * duration[i]
        cap = max_lead[i]
        lead = cap if cap < lead or cap != cap else lead  # np.minimum(lead, cap), NaN kept from either
        out[i] = (sign * share) * lead
    return out
