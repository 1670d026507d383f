"""When a planted foot wants to step (thesis §3.1, with the reach checks Stepping adds).

Batch contract: per-limb points ``(L, 3)`` and values ``(L,)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ecs_loco.core import jit
from ecs_loco.core.vec import distance

if TYPE_CHECKING:
    import numpy as np


@jit.twinned
def step_trigger(tip: np.ndarray, target: np.ndarray, hips: np.ndarray, reach: np.ndarray, min_reach: np.ndarray,
                 step_size: np.ndarray, fold: float, stretch_limit: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(dist, stretch, trigger)``, each ``(L,)``: the tip's distance from its target, its hip distance over
    its reach, and whether it wants to step.

    A foot wants to step when its target is more than ``step_size`` away, when its leg is stretched past
    ``stretch_limit`` of its ``reach``, when the leg is folded to within ``fold`` of its span above
    ``min_reach``, or when the target is out of the hip's reach.
    """
    dist = distance(tip, target)
    hip_dist = distance(hips, tip)
    stretch = hip_dist / reach
    folded = hip_dist < min_reach + fold * (reach - min_reach)
    target_gone = distance(hips, target) > reach
    return dist, stretch, (dist > step_size) | (stretch > stretch_limit) | folded | target_gone
