"""Compiled twins of :mod:`ecs_loco.core.schedule`'s gate strength and move screen (same operations and order,
same bits)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import checked_row, kernel
from ecs_loco.core.compiled.vec import F64


def asked_gate_strength_applies(rows, intent_length, sprint, movement_speed, sprint_multiplier, weight,
                                follows_speed) -> bool:
    """Integer ``rows`` into float64 and bool ``(B,)`` columns of one length (else numpy's path runs)."""
    if type(rows) is not np.ndarray or rows.ndim != 1 or rows.dtype.kind != "i":
        return False
    for a in (intent_length, movement_speed, sprint_multiplier, weight):
        if type(a) is not np.ndarray or a.ndim != 1 or a.dtype != F64:
            return False
    for a in (sprint, follows_speed):
        if type(a) is not np.ndarray or a.ndim != 1 or a.dtype != np.bool_:
            return False
    n = intent_length.shape[0]
    return all(a.shape[0] == n for a in (sprint, movement_speed, sprint_multiplier, weight, follows_speed))


@kernel
def asked_gate_strength(rows, intent_length, sprint, movement_speed, sprint_multiplier, weight, follows_speed):
    """``(n,)`` gate strengths of bodies ``rows``, row by row (a row out of range raises ``IndexError``)."""
    n = rows.shape[0]
    B = intent_length.shape[0]
    out = np.empty(n)
    for k in range(n):
        i = checked_row(rows[k], B, True)
        if i < 0:
            raise IndexError("asked_gate_strength: a row is out of range of the columns")
        walk = movement_speed[i] / weight[i]
        length = intent_length[i]
        length = 1.0 if length > 1.0 else length  # np.minimum(length, 1.0), NaN kept
        speed = walk * (sprint_multiplier[i] if sprint[i] else 1.0) * length
        span = walk * (sprint_multiplier[i] - 1.0)
        over = (speed - walk) / span if span > 0.0 else 0.0
        over = 0.0 if over < 0.0 else over  # clamp(over, 0, 1), NaN kept
        over = 1.0 if over > 1.0 else over
        out[k] = 1.0 - over if follows_speed[i] else 1.0
    return out




def move_screen_applies(limb_group, planted, held, margin, strength, margin_fraction, footprint, step, stable_lift,
                        static) -> bool:
    """Int ``(L,)`` groups with bool ``(L,)`` feet, float64 and bool ``(G,)`` columns (else numpy's path runs)."""
    if type(limb_group) is not np.ndarray or limb_group.ndim != 1 or limb_group.dtype.kind != "i":
        return False
    shape = limb_group.shape
    for a in (planted, held):
        if type(a) is not np.ndarray or a.dtype != np.bool_ or a.shape != shape:
            return False
    G = (len(margin),)
    for a in (margin, strength, margin_fraction, footprint, step):
        if type(a) is not np.ndarray or a.dtype != F64 or a.shape != G:
            return False
    for a in (stable_lift, static):
        if type(a) is not np.ndarray or a.dtype != np.bool_ or a.shape != G:
            return False
    return True


def move_screen(limb_group, planted, held, margin, strength, margin_fraction, footprint, step, stable_lift, static):
    """``schedule.move_screen`` in one loop over the limbs and one over the groups."""
    G = len(margin)
    flags = np.empty((2, G), dtype=np.bool_)
    check, waits = flags
    cols = np.empty((2, G))
    bound, need = cols
    move_screen_into(limb_group, planted, held, margin, strength, margin_fraction, footprint, step, stable_lift,
                     static, check, waits, bound, need)
    return check, waits, bound, need


@kernel
def move_screen_into(limb_group, planted, held, margin, strength, margin_fraction, footprint, step, stable_lift,
                     static, check, waits, bound, need):
    """Into ``check``, ``waits``, ``bound`` and ``need`` ``(G,)``; a group out of range raises ``IndexError``."""
    G = margin.shape[0]
    in_air = np.zeros(G, np.bool_)
    waits[:] = False
    for i in range(limb_group.shape[0]):
        g = limb_group[i]
        if g < 0 or g >= G:
            raise IndexError("move_screen: limb_group must index the groups")
        if not planted[i]:
            in_air[g] = True
        if held[i]:
            waits[g] = True
    for g in range(G):
        m = -np.inf if waits[g] else margin[g]
        bound[g] = m
        need[g] = 0.5 * (margin_fraction[g] * footprint[g] * (2.0 * strength[g] - 1.0))
        check[g] = (stable_lift[g] and static[g] and strength[g] > 0.0 and in_air[g] and step[g] > 0.0
                    and not (m - step[g] >= need[g]))
