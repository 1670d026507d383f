"""Compiled twins of :mod:`ecs_loco.core.frames` (same operations, same order, same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.jit._numba import kernel


@kernel
def body_rotation(yaw, pitch, roll):
    """``(B, 3, 3)`` for contiguous ``(B,)`` float64 angles; see :func:`ecs_loco.core.frames.body_rotation`."""
    n = yaw.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        cy, sy = math.cos(yaw[i]), math.sin(yaw[i])
        cp, sp = math.cos(pitch[i]), -math.sin(pitch[i])
        cr, sr = math.cos(roll[i]), math.sin(roll[i])
        zero = 0.0  # np.zeros_like: +0.0
        m00, m01, m02 = cr, -sr, zero
        m10, m11, m12 = cp * sr, cp * cr, -sp
        m20, m21, m22 = sp * sr, sp * cr, cp
        out[i, 0, 0] = cy * m00 + sy * m20
        out[i, 0, 1] = cy * m01 + sy * m21
        out[i, 0, 2] = cy * m02 + sy * m22
        out[i, 1, 0] = m10
        out[i, 1, 1] = m11
        out[i, 1, 2] = m12
        out[i, 2, 0] = -sy * m00 + cy * m20
        out[i, 2, 1] = -sy * m01 + cy * m21
        out[i, 2, 2] = -sy * m02 + cy * m22
    return out


@kernel
def transform_rows_into(R, p, index, v, out):
    """``out[i] = p[index[i]] + R[index[i]] @ v[i]``, summed as ``((p + c0 v0) + c1 v1) + c2 v2``."""
    nb = p.shape[0]
    for i in range(index.shape[0]):
        b = index[i]
        if b < 0 or b >= nb:
            raise IndexError("index out of range for the bodies")
        v0, v1, v2 = v[i, 0], v[i, 1], v[i, 2]
        for k in range(3):
            out[i, k] = ((p[b, k] + R[b, k, 0] * v0) + R[b, k, 1] * v1) + R[b, k, 2] * v2
