"""Compiled twins of :mod:`ecs_loco.core.frames` (same operations, same order, same bits)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import batched, checked_row, kernel, prange
from ecs_loco.core.compiled.vec import F64


def rotation_from_trig_applies(cy, sy, cp, sp, cr, sr) -> bool:
    """Six float64 ``(B,)`` arrays of one shape."""
    if type(cy) is not np.ndarray or cy.ndim != 1:
        return False
    shape = cy.shape
    for a in (cy, sy, cp, sp, cr, sr):
        if type(a) is not np.ndarray or a.dtype != F64 or a.shape != shape:
            return False
    return True


@kernel
def _rotation_into(cy, sy, cp, sp, cr, sr, out, i):
    """``out[i]`` ``(3, 3)``: the rotation of one body from the cosines and sines of its yaw, -pitch and roll."""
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


@kernel
def rotation_from_trig(cy, sy, cp, sp, cr, sr):
    """``(B, 3, 3)`` from the cosines and sines of ``(B,)`` yaw, -pitch and roll.

    The sines and cosines come from numpy: its vectorised transcendental
    functions may differ from libm's (which compiled code calls) in the last bit.
    """
    n = cy.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        _rotation_into(cy[i], sy[i], cp[i], sp[i], cr[i], sr[i], out, i)
    return out


def _rows_fit(R, p, index, v) -> bool:
    """The arrays the compiled transform takes (else numpy's path runs, and raises on bad input)."""
    return (
        type(R) is np.ndarray and type(p) is np.ndarray and type(index) is np.ndarray and type(v) is np.ndarray
        and R.dtype == F64 and p.dtype == F64 and v.dtype == F64 and index.dtype.kind == "i"
        and R.ndim == 3 and R.shape[1:] == (3, 3) and p.shape == (R.shape[0], 3)
        and index.ndim == 1 and v.shape == (index.shape[0], 3)
    )


def transform_rows(R, p, index, v):
    """``frames.transform_rows``: ``p[index] + R[index] @ v`` row by row."""
    out = np.empty((index.shape[0], 3))
    transform_rows_into(R, p, index, v, out)
    return out


transform_rows_applies = _rows_fit


def transform_rows_many(R, p, index, vs):
    """``frames.transform_rows_many``: :func:`transform_rows` of each point set in ``vs``."""
    outs = []
    for v in vs:
        out = np.empty((index.shape[0], 3))
        transform_rows_into(R, p, index, v, out)
        outs.append(out)
    return outs


def transform_rows_many_applies(R, p, index, vs) -> bool:
    for v in vs:
        if not _rows_fit(R, p, index, v):
            return False
    return True


@batched(rows=2)
def transform_rows_into(R, p, index, v, out):
    """``out[i] = p[index[i]] + R[index[i]] @ v[i]``, summed as ``((p + c0 v0) + c1 v1) + c2 v2``."""
    nb = p.shape[0]
    for i in range(index.shape[0]):
        if checked_row(index[i], nb, False) < 0:
            raise IndexError("index out of range for the bodies")
    for i in prange(index.shape[0]):
        b = index[i]
        v0, v1, v2 = v[i, 0], v[i, 1], v[i, 2]
        for k in range(3):
            out[i, k] = ((p[b, k] + R[b, k, 0] * v0) + R[b, k, 1] * v1) + R[b, k, 2] * v2
