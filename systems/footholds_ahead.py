"""Movement's foothold slow-down: with adaptive steps a body slows in front of poor footholds ahead.

``Motion.foothold_scale`` ``(B,)`` eases toward a value set by the worst foothold score
(``Target.score``) of the targets ahead of each body (ahead: on the side its velocity points to,
on the ground plane), so the body slows smoothly in front of an edge or a field of holes instead of
marching its legs into it (knobs: ``LocomotionWorld.tuning.movement``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, Target, Transform
from ecs_loco.core.vec import any_set, clamp, filled

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld


def foothold_steady(w: LocomotionWorld) -> bool:
    """Motion.foothold_scale stays 1 this tick: every foothold ahead fine and nobody slowed (or no adaptive steps)."""
    M, P = w.body[Motion], w.body[Body]
    if w.L == 0 or not any_set(P.adaptive_steps):
        M.foothold_scale[:] = 1.0
        return True
    # (np.minimum.reduce: ndarray.min's Python wrapper costs more than the reduction on a few rows)
    return (np.minimum.reduce(w.limb[Target].score) >= w.tuning.movement.slow_score_high
            and np.minimum.reduce(M.foothold_scale) == 1.0)


def foothold_scale(w: LocomotionWorld) -> np.ndarray:
    """``(B,)`` Motion.foothold_scale eased toward what the worst target ahead of each body allows."""
    M = w.body[Motion]
    eased = foothold_eased(w)
    if eased is not M.foothold_scale:
        M.foothold_scale[:] = eased
    return M.foothold_scale


def foothold_eased(w: LocomotionWorld) -> np.ndarray:
    """``(B,)`` what :func:`foothold_scale` makes Motion.foothold_scale this tick, without writing it.

    Motion.foothold_scale itself where it stays (:func:`foothold_steady`), else a new array.
    """
    M, P = w.body[Motion], w.body[Body]
    if foothold_steady(w):
        return M.foothold_scale  # the common case
    adapt = P.adaptive_steps
    knobs = w.tuning.movement
    high, low, least = knobs.slow_score_high, knobs.slow_score_low, knobs.min_foothold_scale
    score = w.limb[Target].score
    lb = w.limb_body
    rel = w.limb[Target].position - w.body[Transform].position[lb]
    v = M.velocity[lb]
    ahead = rel[:, 0] * v[:, 0] + rel[:, 2] * v[:, 2] > 0.0
    worst = filled(w.B, 1.0)
    np.minimum.at(worst, lb[ahead], score[ahead])
    want = least + (1.0 - least) * clamp((worst - low) / (high - low), 0.0, 1.0)
    want = np.where(adapt, want, 1.0)
    return M.foothold_scale + (want - M.foothold_scale) * (1.0 - np.exp(-w.dt / knobs.foothold_ease_s))
