"""What the bodies' intents ask for: the ground speed, and which chains strafe.

Read by several systems (the stability gate and sway in Stepping and Gait,
Movement's margin rule, the crawl; Stepping's and Movement's handling of a
strafing chain), so kept apart from any one of them. The intent, not the
velocity: a body held back to keep its balance still means to run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, Transform
from ecs_loco.core.vec import any_set

if TYPE_CHECKING:  # annotations only: this module is imported below resources (by the support margin)
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["asked_speed", "strafing_chains"]


def asked_speed(w: LocomotionWorld, rows: np.ndarray) -> np.ndarray:
    """Ground speed ``(n,)`` m/s the intent of bodies ``rows`` ``(n,)`` asks for (what the stability gate follows).

    ``movement_speed / body weight``, times ``sprint_multiplier`` while
    sprinting, times the intent's length (at most 1).
    """
    P, I = w.body[Body], w.body[MovementIntent]
    sprint = np.where(I.sprint[rows], P.sprint_multiplier[rows], 1.0)
    return P.movement_speed[rows] / w.body_weight()[rows] * sprint * np.minimum(np.hypot(I.forward[rows], I.strafe[rows]), 1.0)


def strafing_chains(w: LocomotionWorld) -> np.ndarray | None:
    """``(B,)`` bodies of a chain of several sections that mostly strafes, or None where there are none.

    Mostly: its root is asked to strafe, and at least
    ``w.tuning.strafing.chain_share`` of the root's ground velocity is across
    its heading (an autopilot's small steering corrections do not count).
    Such a chain's steps land where Stepping keeps them clear of folding under
    the hip and short of stretching past the reach trigger (Movement carries
    any strafing chain sideways, in proportion to its sideways motion).
    """
    if len(w.follow_levels) == 0:
        return None
    root = w.chain_root
    strafe = w.body[MovementIntent].strafe[root] != 0.0
    if not any_set(strafe):
        return None
    v, yaw = w.body[Motion].velocity[root], w.body[Transform].yaw[root]
    side = np.abs(np.cos(yaw) * v[:, 0] - np.sin(yaw) * v[:, 2])
    out = strafe & (side >= w.tuning.strafing.chain_share * np.hypot(v[:, 0], v[:, 2])) & (side > 0.0)
    out &= np.bincount(root, minlength=w.B)[root] > 1
    return out if any_set(out) else None
