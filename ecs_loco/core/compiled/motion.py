"""Compiled twins of :mod:`ecs_loco.core.motion` (same operations and order, same bits).

They take every call (Movement passes the packed columns: float64 values, bool masks).
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.motion import STILL


def asked_motion(strafe, forward, sprint, movement_speed, sprint_multiplier, weight):
    """``motion.asked_motion``; its outputs made here and filled by the loop (cheaper than the loop's own)."""
    n = strafe.shape[0]
    local = np.empty((n, 3))
    speed = np.empty(n)
    moving = np.empty(n, np.bool_)
    asked_motion_into(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, local, speed, moving)
    return local, speed, moving


@kernel
def asked_motion_into(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, local, speed, moving):
    """Into ``local`` ``(n, 3)``, ``speed`` and ``moving`` ``(n,)``."""
    n = strafe.shape[0]
    for i in range(n):
        l0 = -strafe[i]
        l1 = 0.0
        l2 = forward[i]
        m = math.sqrt((l0 * l0 + l1 * l1) + l2 * l2)
        m = 1.0 if m < 1.0 else m  # np.maximum(m, 1.0), NaN kept
        l0 /= m
        l1 /= m
        l2 /= m
        local[i, 0] = l0
        local[i, 1] = l1
        local[i, 2] = l2
        speed[i] = movement_speed[i] / weight[i] * (sprint_multiplier[i] if sprint[i] else 1.0)
        moving[i] = math.sqrt((l0 * l0 + l1 * l1) + l2 * l2) > STILL


def eased_motion(local, speed, cos_yaw, sin_yaw, foothold_scale, alpha, velocity, yaw_rate, hit, turn, full_rate,
                 leader):
    """``motion.eased_motion``; its outputs made here and filled by the loop."""
    n = speed.shape[0]
    vel = np.empty((n, 3))
    rate = np.empty(n)
    eased_motion_into(local, speed, cos_yaw, sin_yaw, foothold_scale, alpha, velocity, yaw_rate, hit, turn, full_rate,
                      leader, vel, rate)
    return vel, rate


@kernel
def eased_motion_into(local, speed, cos_yaw, sin_yaw, foothold_scale, alpha, velocity, yaw_rate, hit, turn,
                      full_rate, leader, vel, rate):
    """Into ``vel`` ``(n, 3)`` and ``rate`` ``(n,)``."""
    n = speed.shape[0]
    for i in range(n):
        if not leader[i]:
            vel[i, 0] = 0.0
            vel[i, 1] = 0.0
            vel[i, 2] = 0.0
            rate[i] = 0.0
            continue
        c, s, a = cos_yaw[i], sin_yaw[i], alpha[i]
        d0 = ((c * local[i, 0] + s * local[i, 2]) * speed[i]) * foothold_scale[i]
        d1 = (0.0 * speed[i]) * foothold_scale[i]
        d2 = ((-s * local[i, 0] + c * local[i, 2]) * speed[i]) * foothold_scale[i]
        if hit[i]:
            vel[i, 0] = d0
            vel[i, 1] = d1
            vel[i, 2] = d2
        else:
            vel[i, 0] = velocity[i, 0] + (d0 - velocity[i, 0]) * a
            vel[i, 1] = velocity[i, 1] + (d1 - velocity[i, 1]) * a
            vel[i, 2] = velocity[i, 2] + (d2 - velocity[i, 2]) * a
        rate[i] = yaw_rate[i] + (-turn[i] * full_rate[i] - yaw_rate[i]) * a

