"""Where the bodies a step is foreseen against will be: moved on by their velocity and turn, riding the ground.

Used by :class:`~ecs_loco.systems.stepping.clearance.LegClearance` to pose
every leg of a creature at the moments of a step. Batch contract: body rows
``(...)`` and times ``(...)`` s; origins ``(..., 3)``, rotations ``(..., 3, 3)``,
world frame.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, Transform
from ecs_loco.core.footing import swept
from ecs_loco.core.frames import body_rotation
from ecs_loco.core.gait import plane_tilt

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["bodies_at"]


def _yaw(angle: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` turns about +Y by ``angle`` ``(...)`` rad, +Z toward +X (:func:`ecs_loco.core.footing.turned`)."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(np.shape(angle) + (3, 3))
    out[..., 0, 0], out[..., 0, 2], out[..., 1, 1], out[..., 2, 0], out[..., 2, 2] = c, s, 1.0, -s, c
    return out


def bodies_at(w: LocomotionWorld, b: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Origins ``(..., 3)`` and rotations ``(..., 3, 3)`` of bodies ``b`` after ``t`` s (``(...)`` both)."""
    # At the pace asked (Motion.speed_scale is the last tick's hold-back, which a lift usually ends).
    M, T = w.body[Motion], w.body[Transform]
    turn = M.yaw_rate[b] * t
    pivot = T.position[b]
    travel = swept(M.velocity[b], turn, t)
    origin = pivot + travel
    # It rides the ground: up or down as much as the ground under it rises or falls, where that is
    # no steeper than it travels (it does not climb a wall or drop off a cliff).
    # Cast from a ride height over the body, so a deck overhead is never taken for the ground under it.
    below = pivot[..., 1] + np.broadcast_to(w.body[Body].ride_height[b], pivot.shape[:-1])
    rise = (w.terrain.height_at(origin[..., 0], origin[..., 2], below=below)
            - w.terrain.height_at(pivot[..., 0], pivot[..., 2], below=below))
    run = np.hypot(travel[..., 0], travel[..., 2])
    origin[..., 1] += np.where(np.abs(rise) <= run, rise, 0.0)
    span = w.tuning.clearance.tilt_span * np.broadcast_to(w.footprint[b], pivot.shape[:-1])
    if not np.any(span > 0.0):
        return origin, np.einsum("...ij,...jk->...ik", _yaw(turn), T.rotation[b])
    # And it pitches and rolls with the ground under its footprint (as it rides its feet): by as much as
    # the ground's slope there differs from the slope under it now.
    yaw = T.yaw[b] + turn
    high = below + span
    p1, r1 = _ground_tilt(w, origin, span, high, yaw)
    p0, r0 = _ground_tilt(w, pivot, span, high, T.yaw[b])
    moved = run > 0.0
    pitch = T.pitch[b] + np.where(moved, p1 - p0, 0.0)
    roll = T.roll[b] + np.where(moved, r1 - r0, 0.0)
    return origin, body_rotation(yaw, pitch, roll)


def _ground_tilt(w: LocomotionWorld, at: np.ndarray, span: np.ndarray, below: np.ndarray,
                 yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(pitch, roll)`` ``(...)`` rad a body at ``at`` ``(..., 3)`` facing ``yaw`` ``(...)`` would take on the
    ground there: its slopes across ``span`` ``(...)`` m either side (heights cast at or under ``below``)."""
    x, z = at[..., 0], at[..., 2]
    h = np.maximum(span, 1e-6)
    xs = np.stack([x + h, x - h, x, x], -1)
    zs = np.stack([z, z, z + h, z - h], -1)
    y = w.terrain.height_at(xs, zs, below=below[..., None])
    return plane_tilt((y[..., 0] - y[..., 1]) / (2.0 * h), (y[..., 2] - y[..., 3]) / (2.0 * h), np.cos(yaw),
                      np.sin(yaw))
