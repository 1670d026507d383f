"""Surface frames: a body's orientation carried over surfaces at any angle, and steps between them.

A climbing body keeps its whole orientation as a frame ``R`` ``(..., 3, 3)``
(body-to-world, columns its left, up and forward axes, as
:class:`components.Transform.rotation`) rather than as yaw, pitch and roll: on a
wall or a ceiling those angles are degenerate or flip. The frame is turned by
the shortest rotation that carries its up onto the surface's normal, so
"forward" is carried along with it (over a floor-to-wall corner, forward turns
from horizontal to straight up the wall), and it turns about its own up for a
heading change.

Batch contract: every function takes vectors ``(..., 3)`` and frames
``(..., 3, 3)`` whose leading dimensions broadcast, and returns arrays of the
broadcast shape. World frame, metres, radians. No esper, no state.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "corner_lift",
    "frame_angles",
    "swing_point",
    "turn_frame",
    "unit",
    "yaw_frame",
]

#: Below this length (m or unitless) a vector has no direction.
_TINY = 1e-12


def unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """``v`` ``(..., 3)`` scaled to unit length; ``fallback`` ``(..., 3)`` (broadcast) where ``v`` is (nearly) zero."""
    v = np.asarray(v, np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    fb = np.broadcast_to(np.asarray(fallback, np.float64), v.shape)
    return np.where(n > _TINY, v / np.maximum(n, _TINY), fb)


def _rotate(R: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """``M @ R`` for the rotations ``M`` by ``angle`` ``(...)`` about unit ``axis`` ``(..., 3)`` (Rodrigues)."""
    k = axis
    c, s = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    K = np.zeros(k.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -k[..., 2], k[..., 1]
    K[..., 1, 0], K[..., 1, 2] = k[..., 2], -k[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -k[..., 1], k[..., 0]
    M = np.eye(3) * c + s * K + (1.0 - c) * (k[..., :, None] * k[..., None, :])
    return M @ R


def turn_frame(R: np.ndarray, new_up: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Frames ``R`` turned ``fraction`` (0-1, ``(...)``) of the shortest way from their up onto ``new_up`` ``(..., 3)``.

    ``new_up`` need not be unit length. Turning onto the exact opposite of up
    (no shortest way) goes about the frame's left axis, nose first.
    """
    up = R[..., :, 1]
    n = unit(new_up, up)
    axis = np.cross(up, n)
    s = np.linalg.norm(axis, axis=-1)
    c = np.einsum("...i,...i->...", up, n)
    angle = np.arctan2(s, c) * np.asarray(fraction, np.float64)
    axis = unit(axis, R[..., :, 0])
    return _rotate(R, axis, angle)


def yaw_frame(R: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Frames ``R`` turned by ``angle`` ``(...)`` rad about their own up (positive toward their left, as yaw)."""
    return _rotate(R, R[..., :, 1], np.asarray(angle, np.float64))


def frame_angles(R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(yaw, pitch, roll)`` ``(...)`` with ``body_rotation(yaw, pitch, roll)`` equal to ``R`` where it is one.

    (:func:`ecs_loco.core.frames.body_rotation`.) Exact for pitch inside
    ±90°; at ±90° (facing straight up or down a wall) yaw and roll are not
    determined and roll is reported 0.
    """
    pitch = np.arcsin(np.clip(R[..., 1, 2], -1.0, 1.0))
    yaw = np.arctan2(R[..., 0, 2], R[..., 2, 2])
    roll = np.arctan2(R[..., 1, 0], R[..., 1, 1])
    return yaw, pitch, roll


def swing_point(lift: np.ndarray, dest: np.ndarray, n0: np.ndarray, n1: np.ndarray, height: np.ndarray,
                t: np.ndarray) -> np.ndarray:
    """``(..., 3)`` point of a step ``t`` (0-1, ``(...)``) of the way from ``lift`` to ``dest``.

    The foot travels the straight line between the ends, lifted off it by the
    thesis's parabola of peak ``height`` (m, ``(...)``, at mid-step) along the
    surface normal: ``n0`` at lift-off blending into ``n1`` at the destination
    (``(..., 3)`` unit), so a step from a floor onto a wall rises off the
    floor and comes down onto the wall.
    """
    t = np.asarray(t, np.float64)[..., None]
    n = unit((1.0 - t) * n0 + t * n1, n1)
    return lift + (dest - lift) * t + n * (4.0 * np.asarray(height, np.float64)[..., None] * t * (1.0 - t))


def corner_lift(lift: np.ndarray, dest: np.ndarray, n0: np.ndarray, n1: np.ndarray) -> np.ndarray:
    """``(...)`` m of extra peak height a step needs to clear a convex edge between its ends.

    Over a convex edge (from a wall onto its top) the straight line between
    the ends runs inside the solid: the destination lies behind the surface
    left (``(dest - lift) . n0 < 0``) or the lift-off behind the one reached.
    The lift along the blended normal at mid-step must exceed half the
    deeper of the two by a factor of sqrt 2 (a right-angled edge). 0 on a
    flat step or at a concave corner.
    """
    d = dest - lift
    behind = np.maximum(-np.einsum("...i,...i->...", d, n0), np.einsum("...i,...i->...", d, n1))
    return np.maximum(behind, 0.0) / np.sqrt(2.0)
