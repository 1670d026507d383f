"""The step arc (thesis §3.2, as it means it).

A stepping tip moves on the straight segment from lift-off to destination and
is lifted along ``up`` by ``4·h·s·(1−s)`` for progress ``s`` in [0, 1]: zero at
both ends, ``h`` at mid-step. At ``s = 1`` it is exactly the destination.
Batch contract: points ``(..., 3)``, ``s`` and ``h`` ``(...)``.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.vec import clamp

UP = np.array([0.0, 1.0, 0.0])


def arc_height(s, h) -> np.ndarray:
    """Lift above the straight path, ``4·h·s·(1−s)``; ``s`` clipped to [0, 1]."""
    s = clamp(s, 0.0, 1.0)
    return 4.0 * np.asarray(h, np.float64) * s * (1.0 - s)


def arc_point(lift_off, destination, s, h, up=UP) -> np.ndarray:
    """Tip position at progress ``s`` of a step from ``lift_off`` to ``destination``.

    Where ``s >= 1`` the result is ``destination`` bit for bit, so feet land
    exactly where the step was aimed whatever the tick length.
    """
    lift_off = np.asarray(lift_off, np.float64)
    destination = np.asarray(destination, np.float64)
    s = np.asarray(s, np.float64)
    sc = clamp(s, 0.0, 1.0)[..., None]
    p = lift_off + (destination - lift_off) * sc + np.asarray(up, np.float64) * arc_height(s, h)[..., None]
    return np.where((s >= 1.0)[..., None], destination, p)
