"""Compiled twins of :mod:`ecs_loco.core.footing`'s target placement (same operations and order, same bits)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.reach import within_fraction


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
        # max_fraction_within(base, base + lead, hips, radius): the move is (base + lead) - base.
        k = within_fraction(
            base[i, 0] - hips[i, 0], base[i, 1] - hips[i, 1], base[i, 2] - hips[i, 2],
            (base[i, 0] + lead[i, 0]) - base[i, 0], (base[i, 1] + lead[i, 1]) - base[i, 1],
            (base[i, 2] + lead[i, 2]) - base[i, 2], radius[i] * radius[i],
        )
        x[i] = base[i, 0] + k * lead[i, 0]
        z[i] = base[i, 2] + k * lead[i, 2]
    return x, z
