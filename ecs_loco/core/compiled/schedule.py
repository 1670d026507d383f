"""Compiled twin of :mod:`ecs_loco.core.schedule`'s gate strength (same operations and order, same bits)."""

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


