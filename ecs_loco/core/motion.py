"""Movement's intent-to-motion terms: the asked direction and speed, and the velocity and yaw rate eased toward them.

Batch contract: per-body values ``(B,)`` and vectors ``(B, 3)``; the intent's ``local`` direction
is in the yaw-only body frame (+Z forward, -X right), velocities in the world frame (m/s), yaw
rates in rad/s (positive turns left, toward +X from +Z).
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.vec import norm

__all__ = ["STILL", "asked_motion", "eased_motion"]

#: An asked direction shorter than this is no motion (no blocked-arc test for it; a round-off guard).
STILL = 1e-9


@jit.twinned
def asked_motion(strafe: np.ndarray, forward: np.ndarray, sprint: np.ndarray, movement_speed: np.ndarray,
                 sprint_multiplier: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The asked direction ``local`` ``(B, 3)`` (``(-strafe, 0, forward)``, shortened to length at most 1),
    the asked speed ``(B,)`` m/s (``movement_speed / weight``, times ``sprint_multiplier`` where ``sprint``)
    and whether each body is asked to move at all (``|local| >`` :data:`STILL`), ``(B,)`` bool.

    ``weight`` ``(B,)`` must be positive (the world floors it).
    """
    local = np.zeros((len(strafe), 3))
    local[:, 0] = -strafe
    local[:, 2] = forward
    local /= np.maximum(norm(local), 1.0)[:, None]
    speed = movement_speed / weight * np.where(sprint, sprint_multiplier, 1.0)
    return local, speed, norm(local) > STILL


@jit.twinned
def eased_motion(local: np.ndarray, speed: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray,
                 foothold_scale: np.ndarray, alpha: np.ndarray, velocity: np.ndarray, yaw_rate: np.ndarray,
                 hit: np.ndarray, turn: np.ndarray, full_rate: np.ndarray,
                 leader: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The new velocity ``(B, 3)`` and yaw rate ``(B,)``: last tick's ``velocity`` and ``yaw_rate`` eased by
    ``alpha`` ``(B,)`` toward the desired ones.

    Desired: ``local`` turned by the heading (``cos_yaw``, ``sin_yaw``), times ``speed`` and
    ``foothold_scale``; ``-turn * full_rate`` rad/s. A body moving into a blocked arc (``hit``)
    takes the desired velocity at once (it never coasts into it); only ``leader`` bodies move here
    (0 for followers, which Movement pulls after their leaders).
    """
    desired = np.zeros((len(speed), 3))
    desired[:, 0] = cos_yaw * local[:, 0] + sin_yaw * local[:, 2]
    desired[:, 2] = -sin_yaw * local[:, 0] + cos_yaw * local[:, 2]
    desired *= speed[:, None]
    desired *= foothold_scale[:, None]
    vel = velocity + (desired - velocity) * alpha[:, None]
    vel = np.where(hit[:, None], desired, vel)
    rate = yaw_rate + (-turn * full_rate - yaw_rate) * alpha
    vel[~leader] = 0.0
    rate[~leader] = 0.0
    return vel, rate
