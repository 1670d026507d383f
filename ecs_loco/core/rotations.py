"""Rotations as unit quaternions: matrix to quaternion and back, and spherical interpolation.

The one place the package turns rotation matrices into quaternions and back,
and blends rotations at a constant angular rate; blends between ticks, clip
layers over a procedural pose and the glTF reader and writer all use it.

Convention: a quaternion is stored ``(x, y, z, w)`` (vector part first, scalar
last, as glTF stores node rotations), and the quaternions this module returns
have ``w >= 0``. Rotation matrices act on column vectors; the frames are the
caller's (the same for every argument).

Batch contract: leading batch dimensions ``...`` broadcast; rotations are
``(..., 3, 3)``, quaternions ``(..., 4)``, fractions ``t`` a float or an array
``(...)`` within [0, 1].
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = [
    "SMALL_ANGLE",
    "check_fraction",
    "matrix_quaternions",
    "quaternion_matrices",
    "slerp_quaternions",
    "slerp_rotations",
]

#: Two quaternions whose half-angle apart has a sine below this are blended linearly (slerp's
#: weights divide by that sine; the two blends agree to rounding there).
SMALL_ANGLE = 1e-6
#: A norm or squared component below this is treated as this, so no division is by zero.
_TINY = 1e-12


def check_fraction(t: npt.ArrayLike) -> np.ndarray:
    """The blend fraction ``t`` (a float or an array ``(...)``) as float64; ValueError when any of it leaves [0, 1]."""
    t = np.asarray(t, np.float64)
    if t.size and not (np.all(t >= 0.0) and np.all(t <= 1.0)):
        raise ValueError(f"t must lie within [0, 1], got {t if t.ndim == 0 else (t.min(), t.max())}")
    return t


def _check_tail(name: str, a: np.ndarray, tail: tuple[int, ...]) -> None:
    if a.ndim < len(tail) or a.shape[a.ndim - len(tail):] != tail:
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, tail))}), got shape {a.shape}")


def matrix_quaternions(R: npt.ArrayLike) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` (x, y, z, w, ``w >= 0``) of rotation matrices ``(..., 3, 3)``.

    Each is read off whichever of the four squared components (from the trace
    and the diagonal) is largest, so the division is by at least 1/2 and half
    turns about any axis, where the off-diagonal differences vanish, come out
    as exactly as any other rotation. Raises ValueError when the last two axes
    of ``R`` are not 3 x 3.
    """
    R = np.asarray(R, np.float64)
    _check_tail("R", R, (3, 3))
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    four = np.stack([1.0 + m00 - m11 - m22, 1.0 - m00 + m11 - m22, 1.0 - m00 - m11 + m22, 1.0 + m00 + m11 + m22], -1)
    big = np.argmax(four, axis=-1)
    s = np.sqrt(np.maximum(np.take_along_axis(four, big[..., None], -1)[..., 0], _TINY))
    zy, yz = R[..., 2, 1], R[..., 1, 2]
    xz, zx = R[..., 0, 2], R[..., 2, 0]
    yx, xy = R[..., 1, 0], R[..., 0, 1]
    cand = np.stack(
        [
            np.stack([s * s, xy + yx, xz + zx, zy - yz], -1),
            np.stack([xy + yx, s * s, yz + zy, xz - zx], -1),
            np.stack([xz + zx, yz + zy, s * s, yx - xy], -1),
            np.stack([zy - yz, xz - zx, yx - xy, s * s], -1),
        ],
        -2,
    )
    q = np.take_along_axis(cand, big[..., None, None], -2)[..., 0, :] / (2.0 * s[..., None])
    q = q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), _TINY)
    return np.where(q[..., 3:4] < 0.0, -q, q)


def quaternion_matrices(q: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of quaternions ``(..., 4)`` (x, y, z, w; normalised here).

    Raises ValueError when the last axis of ``q`` is not 4 long.
    """
    q = np.asarray(q, np.float64)
    _check_tail("q", q, (4,))
    q = q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), _TINY)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def _slerp_unnormalised(q0: np.ndarray, q1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Slerp's weighted sum of unit ``q0`` and ``q1`` along the shorter arc (unit up to rounding)."""
    d = (q0 * q1).sum(-1)
    q1 = np.where(d[..., None] < 0.0, -q1, q1)  # q and -q are one rotation: take the short way round
    theta = np.arccos(np.clip(np.abs(d), -1.0, 1.0))
    sin_theta = np.sin(theta)
    near = sin_theta < SMALL_ANGLE
    safe = np.where(near, 1.0, sin_theta)
    w0 = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    w1 = np.where(near, t, np.sin(t * theta) / safe)
    return w0[..., None] * q0 + w1[..., None] * q1


def slerp_quaternions(q0: npt.ArrayLike, q1: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` a fraction ``t`` ``(...)`` along the shorter arc from unit ``q0`` to ``q1``.

    Constant angular rate; quaternions less than :data:`SMALL_ANGLE` apart are
    blended linearly and renormalised. Raises ValueError when either last axis
    is not 4 long or ``t`` leaves [0, 1].
    """
    q0, q1 = np.asarray(q0, np.float64), np.asarray(q1, np.float64)
    _check_tail("q0", q0, (4,))
    _check_tail("q1", q1, (4,))
    q = _slerp_unnormalised(q0, q1, check_fraction(t))
    return q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), _TINY)


def slerp_rotations(R0: npt.ArrayLike, R1: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """Rotations ``(..., 3, 3)`` a fraction ``t`` ``(...)`` of the shortest way from ``R0`` to ``R1``.

    Constant angular rate, orthonormal for every ``t``; ``t = 0`` returns
    ``R0`` and ``t = 1`` returns ``R1`` exactly, as given. Raises ValueError
    when either argument is not ``(..., 3, 3)`` or ``t`` leaves [0, 1].
    """
    R0, R1 = np.asarray(R0, np.float64), np.asarray(R1, np.float64)
    _check_tail("R0", R0, (3, 3))
    _check_tail("R1", R1, (3, 3))
    t = check_fraction(t)
    out = quaternion_matrices(_slerp_unnormalised(matrix_quaternions(R0), matrix_quaternions(R1), t))
    t_full = np.broadcast_to(t, out.shape[:-2])[..., None, None]
    return np.where(t_full <= 0.0, np.broadcast_to(R0, out.shape),
                    np.where(t_full >= 1.0, np.broadcast_to(R1, out.shape), out))
