"""Compiled twins of :mod:`ecs_loco.core.footing`'s target placement (same operations and order, same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.jit._numba import kernel


@kernel
def rest_targets(position, cos_yaw, sin_yaw, limb_body, rest_offset, displacement, height):
    n = limb_body.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        b = limb_body[i]
        c, s = cos_yaw[b], sin_yaw[b]
        o0 = rest_offset[i, 0] + displacement[i, 0]
        o2 = rest_offset[i, 2] + displacement[i, 2]
        out[i, 0] = (position[b, 0] + c * o0) + s * o2
        out[i, 1] = height[i]
        out[i, 2] = (position[b, 2] - s * o0) + c * o2
    return out


@kernel
def led_targets(base, lead, hips, radius):
    n = base.shape[0]
    x = np.empty(n)
    z = np.empty(n)
    for i in range(n):
        # max_fraction_within(base, base + lead, hips, radius), as ecs_loco.core.jit.reach.within_into
        e0, e1, e2 = base[i, 0] - hips[i, 0], base[i, 1] - hips[i, 1], base[i, 2] - hips[i, 2]
        f0 = (base[i, 0] + lead[i, 0]) - base[i, 0]
        f1 = (base[i, 1] + lead[i, 1]) - base[i, 1]
        f2 = (base[i, 2] + lead[i, 2]) - base[i, 2]
        r2 = radius[i] * radius[i]
        g0, g1, g2 = e0 + f0, e1 + f1, e2 + f2
        ee = (e0 * e0 + e1 * e1) + e2 * e2
        gg = (g0 * g0 + g1 * g1) + g2 * g2
        if ee - r2 <= 0.0 and gg - r2 <= 0.0:
            k = 1.0
        else:
            a = (f0 * f0 + f1 * f1) + f2 * f2
            b = 2.0 * ((e0 * f0 + e1 * f1) + e2 * f2)
            c = ee - r2
            disc = b * b - (4.0 * a) * c
            disc = disc if disc > 0.0 else 0.0
            t_exit = (-b + math.sqrt(disc)) / (2.0 * a)
            if a > 1e-18:
                t = t_exit if t_exit > 0.0 else 0.0
                t_inside = t if t < 1.0 else 1.0
            else:
                t_inside = 1.0
            if gg - r2 <= 0.0:
                t_inside = 1.0
            if c <= 0.0:
                k = t_inside
            else:
                k = 1.0 if b < 0.0 else 0.0
        x[i] = base[i, 0] + k * lead[i, 0]
        z[i] = base[i, 2] + k * lead[i, 2]
    return x, z
