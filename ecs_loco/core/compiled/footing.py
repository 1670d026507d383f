"""Compiled twins of :mod:`ecs_loco.core.footing`'s target placement (same operations and order, same bits)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import batched, prange
from ecs_loco.core.compiled.reach import within_fraction
from ecs_loco.core.footing import LEAD_SPEED_FLOOR


@batched(rows=3)
def rest_targets(position, cos_yaw, sin_yaw, limb_body, rest_offset, displacement, height):
    n = limb_body.shape[0]
    out = np.empty((n, 3))
    for i in prange(n):
        b = limb_body[i]
        c, s = cos_yaw[b], sin_yaw[b]
        o0 = rest_offset[i, 0] + displacement[i, 0]
        o2 = rest_offset[i, 2] + displacement[i, 2]
        out[i, 0] = (position[b, 0] + c * o0) + s * o2
        out[i, 1] = height[i]
        out[i, 2] = (position[b, 2] - s * o0) + c * o2
    return out


@batched(rows=0)
def led_targets(base, lead, hips, radius):
    n = base.shape[0]
    x = np.empty(n)
    z = np.empty(n)
    for i in prange(n):
        # max_fraction_within(base, base + lead, hips, radius): the move is (base + lead) - base.
        k = within_fraction(
            base[i, 0] - hips[i, 0], base[i, 1] - hips[i, 1], base[i, 2] - hips[i, 2],
            (base[i, 0] + lead[i, 0]) - base[i, 0], (base[i, 1] + lead[i, 1]) - base[i, 1],
            (base[i, 2] + lead[i, 2]) - base[i, 2], radius[i] * radius[i],
        )
        x[i] = base[i, 0] + k * lead[i, 0]
        z[i] = base[i, 2] + k * lead[i, 2]
    return x, z


@batched(rows=7)
def walk_leads(velocity, speed_scale, movement_speed, weight, sprint, sprint_multiplier, step_size, limb_body):
    n = limb_body.shape[0]
    out = np.empty((n, 3))
    for i in prange(n):
        b = limb_body[i]
        full = movement_speed[b] / weight[b] * (sprint_multiplier[b] if sprint[b] else 1.0)
        if not full > LEAD_SPEED_FLOOR:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            out[i, 2] = 0.0
            continue
        half = 0.5 * step_size[b]
        for c in range(3):
            out[i, c] = (velocity[b, c] * speed_scale[b]) / full * half
    return out


@batched(rows=4)
def fade_stagger(base, fade, cos_yaw, sin_yaw, limb_body, displacement):
    for i in prange(limb_body.shape[0]):
        b = limb_body[i]
        c, s = cos_yaw[b], sin_yaw[b]
        d0, d2 = displacement[i, 0], displacement[i, 2]
        base[i, 0] -= fade[i] * (c * d0 + s * d2)
        base[i, 2] -= fade[i] * (-s * d0 + c * d2)
    return base
