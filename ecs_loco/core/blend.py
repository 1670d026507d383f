"""Poses between two ticks: blends that move by rotations, so rigid parts keep their shape.

A renderer that draws more (or fewer) frames than the simulation ticks shows
the state a fraction ``t`` of the way from the last tick but one (``t = 0``)
to the last tick (``t = 1``). Blending positions linearly would shorten bones
that turn; these kernels instead turn each segment of a joint chain toward
its new direction (orientations are slerped by
:func:`ecs_loco.core.rotations.slerp_rotations`), so a bone's length at
``t`` is the blend of its lengths at the two ticks (exactly its length when
it kept it).

Batch contract: leading batch dimensions broadcast; points are ``(..., 3)``,
joint chains ``(..., J, 3)`` (joint 0 the root). ``t`` is a float or an array
broadcasting against the batch dimensions, within [0, 1]. World frame as in :mod:`ecs_loco.core.frames`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core.rotations import check_fraction
from ecs_loco.core.vec import dot, norm

__all__ = ["blend_chains", "lerp", "turn_toward"]

#: Below this angle (rad) a segment turns by a normalised lerp (the two agree to ~1e-13 there).
SMALL_ANGLE = 1e-6
#: Segments shorter than this (m) have no direction of their own (padding joints repeat the tip).
TINY_LENGTH = 1e-12


def _same_shape(name: str, a: np.ndarray, b: np.ndarray, tail: tuple[int, ...]) -> None:
    if a.shape != b.shape or a.shape[a.ndim - len(tail):] != tail:
        raise ValueError(f"{name}: the two poses must have one shape ending in {tail}, got {a.shape} and {b.shape}")


def lerp(a: npt.ArrayLike, b: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """``a + t (b - a)`` for points ``(..., k)``; ``t`` broadcasts against the batch dimensions ``(...)``."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    _same_shape("lerp", a, b, a.shape[-1:])
    t = check_fraction(t)
    return a + t[..., None] * (b - a)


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
    t = check_fraction(t)[..., None]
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
    t = check_fraction(t)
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
