"""Secondary motion kernels: damped springs, easing, lagging bones and the rotations that turn them.

What dresses an imported skeleton beyond its legs (tails and antennae that
trail and settle, a head that eases toward where it looks, clips blended over
the procedural pose) is built from these. Every function is batched: leading
dimensions ``...`` broadcast, vectors are ``(..., 3)``, rotations
``(..., 3, 3)`` acting on column vectors (blends between rotations are
:mod:`ecs_loco.core.rotations`'). Frames are the caller's (world or body, the same for
every argument); lengths in metres, times in seconds, angles in radians.

The integrators are implicit, so a step of any length ``dt >= 0`` stays
bounded: a spring never overshoots its target by more than it would in
continuous time and never blows up, and finite inputs give finite outputs.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = [
    "align_rotations",
    "axis_rotations",
    "ease",
    "lag_tip",
    "spring_step",
]

#: Below this length a vector has no direction; kernels fall back to a safe value.
_TINY = 1e-12


def spring_step(x: npt.ArrayLike, v: npt.ArrayLike, target: npt.ArrayLike, frequency: npt.ArrayLike,
                damping_ratio: npt.ArrayLike, dt: float,
                target_velocity: npt.ArrayLike = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """One implicit-Euler step of a damped spring pulling ``x`` toward a moving ``target``: ``(x, v)`` after ``dt``.

    ``x``, ``v``, ``target``, ``target_velocity`` ``(..., D)`` (position,
    velocity per second, the goal at the end of the step and its velocity);
    ``frequency`` (Hz, >= 0) and ``damping_ratio`` (>= 0; 1 is critical)
    broadcast over ``...``. The spring is ``a = -k (x - target) - c (v - target_velocity)``
    with ``k = (2 pi f)^2``, ``c = 2 zeta 2 pi f``: damping acts on the
    velocity relative to the goal, so a goal moving steadily is followed
    without lag and only its accelerations swing ``x``. The step solves for
    the velocity at its end, which is stable for every ``dt >= 0``.
    """
    x = np.asarray(x, np.float64)
    v = np.asarray(v, np.float64)
    target = np.asarray(target, np.float64)
    w = 2.0 * np.pi * np.asarray(frequency, np.float64)[..., None]
    k = w * w
    c = 2.0 * np.asarray(damping_ratio, np.float64)[..., None] * w
    v1 = (v - dt * k * (x - target) + dt * c * np.asarray(target_velocity, np.float64)) / (1.0 + dt * c + dt * dt * k)
    return x + dt * v1, v1


def ease(value: npt.ArrayLike, target: npt.ArrayLike, time_constant: npt.ArrayLike, dt: float) -> np.ndarray:
    """``value`` moved toward ``target`` by the exact first-order lag over ``dt`` (same shapes, broadcast).

    ``time_constant`` (s, >= 0): after one time constant 63 % of the gap is
    closed; 0 jumps to the target. Never overshoots, for any ``dt >= 0``.
    """
    value = np.asarray(value, np.float64)
    tau = np.asarray(time_constant, np.float64)
    keep = np.where(tau > 0.0, np.exp(-dt / np.maximum(tau, _TINY)), 0.0)
    return np.asarray(target, np.float64) + (value - target) * keep


def lag_tip(anchor: npt.ArrayLike, tip: npt.ArrayLike, velocity: npt.ArrayLike, target: npt.ArrayLike,
            frequency: npt.ArrayLike, damping_ratio: npt.ArrayLike, max_angle: npt.ArrayLike,
            dt: float, target_velocity: npt.ArrayLike = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A bone's end point trailing its target on a spring: ``(tip, velocity)`` ``(..., 3)`` after ``dt``.

    The bone runs from ``anchor`` (where it is attached this tick) to
    ``target`` (where its end would be, held rigidly), which moves at
    ``target_velocity``; ``tip`` and ``velocity`` are the lagging end
    point's state from the last tick. The end is pulled by
    :func:`spring_step`, then put back at the bone's length
    from the anchor (so bones never stretch) and within ``max_angle``
    (radians) of the target direction; the velocity loses its component
    along the bone. A tip on its anchor or a non-finite state snaps to the
    target with zero velocity.
    """
    anchor = np.asarray(anchor, np.float64)
    target = np.asarray(target, np.float64)
    x, v = spring_step(tip, velocity, target, frequency, damping_ratio, dt, target_velocity)
    t = target - anchor
    length = np.linalg.norm(t, axis=-1, keepdims=True)
    t_dir = t / np.maximum(length, _TINY)
    d = x - anchor
    dn = np.linalg.norm(d, axis=-1, keepdims=True)
    bad = ~(np.isfinite(dn) & np.all(np.isfinite(v), axis=-1, keepdims=True)) | (dn < 1e-9 * np.maximum(length, _TINY))
    d_dir = np.where(bad, t_dir, d / np.maximum(np.where(np.isfinite(dn), dn, 1.0), _TINY))
    # Keep the angle to the target direction within max_angle: turn d back toward t in their plane.
    cos_a = np.clip((d_dir * t_dir).sum(-1, keepdims=True), -1.0, 1.0)
    angle = np.arccos(cos_a)
    limit = np.broadcast_to(np.asarray(max_angle, np.float64)[..., None], angle.shape)
    perp = d_dir - cos_a * t_dir
    pn = np.linalg.norm(perp, axis=-1, keepdims=True)
    flat = pn <= 1e-9
    perp = perp / np.maximum(pn, _TINY)
    if np.any(flat):
        # Exactly opposite (no plane to turn in): pick any perpendicular of t.
        fallback = np.cross(t_dir, np.eye(3)[np.argmin(np.abs(t_dir), axis=-1)])
        fallback /= np.maximum(np.linalg.norm(fallback, axis=-1, keepdims=True), _TINY)
        perp = np.where(flat, fallback, perp)
    clamped = np.minimum(angle, limit)
    d_dir = np.where(angle > limit, np.cos(clamped) * t_dir + np.sin(clamped) * perp, d_dir)
    v = np.where(bad, 0.0, v)
    v = v - (v * d_dir).sum(-1, keepdims=True) * d_dir
    return anchor + d_dir * length, v


def align_rotations(a: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
    """Shortest-arc rotations ``(..., 3, 3)`` turning directions ``a`` onto ``b`` ``(..., 3)``.

    Opposite directions turn half a turn about an axis perpendicular to ``a``.
    """
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    a = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), _TINY)
    b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), _TINY)
    v = np.cross(a, b)
    c = (a * b).sum(-1)
    # Rodrigues with the axis unnormalised: R = I + [v]x + [v]x^2 / (1 + c).
    K = np.zeros(np.broadcast_shapes(a.shape, b.shape)[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    eye = np.broadcast_to(np.eye(3), K.shape)
    R = eye + K + (K @ K) / np.maximum(1.0 + c, 1e-9)[..., None, None]
    flip = c < -1.0 + 1e-9
    if np.any(flip):
        # Any axis perpendicular to a: cross with the least-aligned basis vector.
        af = np.broadcast_to(a, v.shape)[flip]
        basis = np.eye(3)[np.argmin(np.abs(af), axis=-1)]
        ax = np.cross(af, basis)
        ax /= np.linalg.norm(ax, axis=-1, keepdims=True)
        R[flip] = 2.0 * ax[..., :, None] * ax[..., None, :] - np.eye(3)
    return R


def axis_rotations(axis: npt.ArrayLike, angle: npt.ArrayLike) -> np.ndarray:
    """Rotations ``(..., 3, 3)`` by ``angle`` ``(...)`` radians about unit ``axis`` ``(..., 3)`` (right hand)."""
    axis = np.asarray(axis, np.float64)
    angle = np.asarray(angle, np.float64)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    return np.stack(
        [
            np.stack([c + x * x * C, x * y * C - z * s, x * z * C + y * s], -1),
            np.stack([y * x * C + z * s, c + y * y * C, y * z * C - x * s], -1),
            np.stack([z * x * C - y * s, z * y * C + x * s, c + z * z * C], -1),
        ],
        -2,
    )
