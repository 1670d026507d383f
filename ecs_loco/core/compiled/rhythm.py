"""Compiled twin of :func:`ecs_loco.core.rhythm.lift_plan` (same operations and order, same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel


@kernel
def _clip01(x):
    """``np.clip(x, 0.0, 1.0)``: NaN stays NaN, and a bound wins a tie (``-0.0`` becomes ``0.0``)."""
    if x != x:
        return x
    x = x if x > 0.0 else 0.0
    return x if x < 1.0 else 1.0


@kernel
def _lift_plan(speed, walk_speed, hip_height, per_side, quad, backward, period, swing, group, front, hind, right,
               retrograde_from, retrograde_fast_step, wave_fast_step, walk_froude, trot_froude, walk_phase,
               trot_phase, window, gravity):
    G = speed.shape[0]
    step = np.empty(G)
    from_front = np.empty(G, dtype=np.bool_)
    share = np.empty(G)
    for g in range(G):
        v = speed[g]
        many = per_side[g] >= retrograde_from
        if quad[g]:
            froude = v * v / (gravity * hip_height[g])
            f = _clip01((froude - walk_froude) / (trot_froude - walk_froude))
            step[g] = walk_phase + (trot_phase - walk_phase) * f
        else:
            ratio = v / walk_speed[g] if walk_speed[g] > 0.0 else 0.0
            fast = retrograde_fast_step if many else wave_fast_step
            n = per_side[g] if (per_side[g] > 1.0 or per_side[g] != per_side[g]) else 1.0  # np.maximum(., 1.0)
            slow = 1.0 / n
            step[g] = slow + (fast - slow) * _clip01(ratio)
        from_front[g] = many and not quad[g]
        p = period[g]
        s = swing[g] / p if math.isfinite(p) else 0.0
        share[g] = window if window < s else s  # np.minimum(window, s): s on a tie or where s is NaN
    L = group.shape[0]
    offset = np.empty(L)
    due_for = np.empty(L)
    for i in range(L):
        g = group[i]
        if backward[g]:
            place = hind[i] if from_front[g] else front[i]
        else:
            place = front[i] if from_front[g] else hind[i]
        # Python's float remainder, as np.mod's: fmod moved into [0, 1), +0.0 for an exact multiple.
        offset[i] = (0.5 * (1.0 if right[i] else 0.0) + step[g] * place) % 1.0
        due_for[i] = share[g]
    return offset, due_for


def lift_plan(speed, walk_speed, hip_height, per_side, quad, backward, period, swing, group, front, hind, right,
              knobs):
    return _lift_plan(speed, walk_speed, hip_height, per_side, quad, backward, period, swing, group, front, hind,
                      right, *knobs)


def lift_plan_applies(speed, walk_speed, hip_height, per_side, quad, backward, period, swing, group, front, hind,
                      right, knobs) -> bool:
    """A quadruped Froude band that is one (else the reference raises where it is used)."""
    return knobs.walk_froude < knobs.trot_froude
