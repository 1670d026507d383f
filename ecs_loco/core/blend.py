"""Poses between two ticks: blends that move by rotations, so rigid parts keep their shape.

A renderer that draws more (or fewer) frames than the simulation ticks shows
the state a fraction ``t`` of the way from the last tick but one (``t = 0``)
to the last tick (``t = 1``). Blending positions linearly would shorten bones
that turn; these kernels instead slerp orientations and turn each segment of
a joint chain toward its new direction, so a bone's length at ``t`` is the
blend of its lengths at the two ticks (exactly its length when it kept it).

Batch contract: leading batch dimensions broadcast; points are ``(..., 3)``,
rotations ``(..., 3, 3)`` (body to world, acting on column vectors),
quaternions ``(..., 4)`` as ``(w, x, y, z)``, joint chains ``(..., J, 3)``
(joint 0 the root). ``t`` is a float or an array broadcasting against the
batch dimensions, within [0, 1]. World frame as in :mod:`ecs_loco.core.frames`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core.vec import dot, norm

__all__ = ["blend_chains", "lerp", "matrix_quaternion", "quaternion_matrix", "slerp_quaternions", "slerp_rotations",
           "turn_toward"]

#: Below this angle (rad) a slerp is done as a normalised lerp (the two agree to ~1e-13 there).
SMALL_ANGLE = 1e-6
#: Segments shorter than this (m) have no direction of their own (padding joints repeat the tip).
TINY_LENGTH = 1e-12


def _fraction(t: npt.ArrayLike) -> np.ndarray:
    t = np.asarray(t, np.float64)
    if t.size and not (np.all(t >= 0.0) and np.all(t <= 1.0)):
        raise ValueError(f"t must lie within [0, 1], got {t if t.ndim == 0 else (t.min(), t.max())}")
    return t


def _same_shape(name: str, a: np.ndarray, b: np.ndarray, tail: tuple[int, ...]) -> None:
    if a.shape != b.shape or a.shape[a.ndim - len(tail):] != tail:
        raise ValueError(f"{name}: the two poses must have one shape ending in {tail}, got {a.shape} and {b.shape}")


def lerp(a: npt.ArrayLike, b: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """``a + t (b - a)`` for points ``(..., k)``; ``t`` broadcasts against the batch dimensions ``(...)``."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    _same_shape("lerp", a, b, a.shape[-1:])
    t = _fraction(t)
    return a + t[..., None] * (b - a)


def matrix_quaternion(R: npt.ArrayLike) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` (w, x, y, z, ``w >= 0``) of rotation matrices ``(..., 3, 3)``.

    Each row takes whichever of the four standard extractions divides by the
    largest component, so it is accurate for every angle up to a half turn.
    """
    R = np.asarray(R, np.float64)
    if R.shape[-2:] != (3, 3):
        raise ValueError(f"R must be (..., 3, 3), got {R.shape}")
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    trace = m00 + m11 + m22
    # Four times the square of each component; the largest picks the extraction.
    big = np.stack([1.0 + trace, 1.0 + m00 - m11 - m22, 1.0 - m00 + m11 - m22, 1.0 - m00 - m11 + m22], axis=-1)
    k = np.argmax(big, axis=-1)
    s = 2.0 * np.sqrt(np.maximum(np.take_along_axis(big, k[..., None], -1)[..., 0], 1e-300))
    a = (R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1])
    b = (R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1])
    quarter = 0.25 * s
    cands = np.stack([
        np.stack([quarter, a[0] / s, a[1] / s, a[2] / s], axis=-1),
        np.stack([a[0] / s, quarter, b[0] / s, b[1] / s], axis=-1),
        np.stack([a[1] / s, b[0] / s, quarter, b[2] / s], axis=-1),
        np.stack([a[2] / s, b[1] / s, b[2] / s, quarter], axis=-1),
    ], axis=-2)  # (..., extraction, component)
    q = np.take_along_axis(cands, k[..., None, None], -2)[..., 0, :]
    q *= np.where(q[..., :1] < 0.0, -1.0, 1.0)
    return q / np.sqrt(np.sum(q * q, axis=-1, keepdims=True))


def quaternion_matrix(q: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of quaternions ``(..., 4)`` (w, x, y, z; normalised first)."""
    q = np.asarray(q, np.float64)
    if q.shape[-1:] != (4,):
        raise ValueError(f"q must be (..., 4), got {q.shape}")
    q = q / np.sqrt(np.sum(q * q, axis=-1, keepdims=True))
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[..., 0, 1] = 2.0 * (x * y - w * z)
    out[..., 0, 2] = 2.0 * (x * z + w * y)
    out[..., 1, 0] = 2.0 * (x * y + w * z)
    out[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[..., 1, 2] = 2.0 * (y * z - w * x)
    out[..., 2, 0] = 2.0 * (x * z - w * y)
    out[..., 2, 1] = 2.0 * (y * z + w * x)
    out[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def slerp_quaternions(q0: npt.ArrayLike, q1: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` a fraction ``t`` along the shorter arc from ``q0`` to ``q1``."""
    q0, q1 = np.asarray(q0, np.float64), np.asarray(q1, np.float64)
    _same_shape("slerp_quaternions", q0, q1, (4,))
    t = _fraction(t)[..., None]
    d = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(d < 0.0, -q1, q1)  # q and -q are one rotation: take the short way round
    d = np.abs(d)
    theta = np.arccos(np.minimum(d, 1.0))
    small = theta < SMALL_ANGLE
    sin_theta = np.where(small, 1.0, np.sin(theta))
    w0 = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / sin_theta)
    w1 = np.where(small, t, np.sin(t * theta) / sin_theta)
    q = w0 * q0 + w1 * q1
    return q / np.sqrt(np.sum(q * q, axis=-1, keepdims=True))


def slerp_rotations(R0: npt.ArrayLike, R1: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """Rotations ``(..., 3, 3)`` a fraction ``t`` of the way from ``R0`` to ``R1`` at a constant angular rate.

    The result is orthonormal whatever ``t``; the shorter way round is taken.
    """
    R0, R1 = np.asarray(R0, np.float64), np.asarray(R1, np.float64)
    _same_shape("slerp_rotations", R0, R1, (3, 3))
    return quaternion_matrix(slerp_quaternions(matrix_quaternion(R0), matrix_quaternion(R1), t))


def _perpendicular(u: np.ndarray) -> np.ndarray:
    helper = np.where(np.abs(u[..., 1:2]) < 0.9, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    p = np.cross(u, helper)
    return p / norm(p)[..., None]


def turn_toward(u0: npt.ArrayLike, u1: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """Unit vectors ``(..., 3)``: unit ``u0`` turned a fraction ``t`` of the angle toward unit ``u1``, in their plane.

    Opposite vectors turn about an arbitrary axis perpendicular to ``u0``.
    """
    u0, u1 = np.asarray(u0, np.float64), np.asarray(u1, np.float64)
    _same_shape("turn_toward", u0, u1, (3,))
    t = _fraction(t)[..., None]
    c = dot(u0, u1)[..., None]
    side = u1 - c * u0  # u1's part perpendicular to u0
    s = norm(side)[..., None]
    theta = np.arctan2(s, c)
    small = theta < SMALL_ANGLE
    w = side / np.where(s > 0.0, s, 1.0)
    flat = (s < SMALL_ANGLE) & ~small  # (nearly) opposite: the plane is not defined by the two
    if flat.any():
        w = np.where(flat, _perpendicular(u0), w)
    turned = np.cos(t * theta) * u0 + np.sin(t * theta) * w
    if small.any():
        turned = np.where(small, u0 + t * (u1 - u0), turned)
    return turned / norm(turned)[..., None]


def blend_chains(j0: npt.ArrayLike, j1: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """Joint chains ``(..., J, 3)`` between two poses: the root lerped, each segment turned and its length lerped.

    Segment ``k`` (joint ``k`` to ``k + 1``) at ``t`` has the length
    ``(1 - t) l0 + t l1`` and the direction :func:`turn_toward` gives, and the
    chain is rebuilt from the root outward. A segment of (near) zero length at
    one pose takes its direction from the other; zero at both stays zero (a
    padded chain keeps its padding on its tip). Ends: ``t = 0`` gives ``j0``,
    ``t = 1`` gives ``j1`` (to rounding).
    """
    j0, j1 = np.asarray(j0, np.float64), np.asarray(j1, np.float64)
    if j0.ndim < 2:
        raise ValueError(f"j0 must be (..., J, 3), got {j0.shape}")
    _same_shape("blend_chains", j0, j1, (j0.shape[-2], 3))
    t = _fraction(t)
    d0, d1 = np.diff(j0, axis=-2), np.diff(j1, axis=-2)
    l0, l1 = norm(d0)[..., None], norm(d1)[..., None]
    ok0, ok1 = l0 > TINY_LENGTH, l1 > TINY_LENGTH
    u0 = d0 / np.where(ok0, l0, 1.0)
    u1 = d1 / np.where(ok1, l1, 1.0)
    if not (ok0.all() and ok1.all()):
        up = np.array([0.0, 1.0, 0.0])
        u0 = np.where(ok0, u0, np.where(ok1, u1, up))
        u1 = np.where(ok1, u1, u0)
    ts = t[..., None]  # one fraction for every segment of a chain
    seg = turn_toward(u0, u1, np.broadcast_to(ts, u0.shape[:-1])) * (l0 + ts[..., None] * (l1 - l0))
    root = j0[..., :1, :] + t[..., None, None] * (j1[..., :1, :] - j0[..., :1, :])
    return np.concatenate([root, root + np.cumsum(seg, axis=-2)], axis=-2)
