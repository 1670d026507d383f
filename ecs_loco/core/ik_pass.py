"""IK's per-tick two-bone pass over every limb: rest pose carried by the body, solved, tips pinned where reachable.

One call for the whole world, so a tick of a few creatures is not a handful
of kernel calls each paying its fixed cost (its compiled twin,
:mod:`ecs_loco.core.compiled.ik_pass`, is one loop). The pass composes the
kernels it names and is their single source of truth: the twin performs the
same operations in the same order, so the results are equal bit for bit.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.frames import transform_rows_many
from ecs_loco.core.ik import solve_two_bone
from ecs_loco.core.vec import distance, where_rows

__all__ = ["two_bone_pass"]


@jit.twinned
def two_bone_pass(
    rotation: np.ndarray,
    position: np.ndarray,
    limb_body: np.ndarray,
    rest_mid: np.ndarray,
    rest_tip: np.ndarray,
    rest_hint: np.ndarray,
    root: np.ndarray,
    goal: np.ndarray,
    reach: np.ndarray,
    min_reach: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve every limb's two-bone chain from its rest pose toward its goal (the batch contract is ``(L, 3)``).

    Args:
        rotation: ``(B, 3, 3)`` body rotations; ``position`` ``(B, 3)`` body positions (world, m).
        limb_body: ``(L,)`` int body row of each limb.
        rest_mid, rest_tip, rest_hint: ``(L, 3)`` the mid joint, tip and knee hint in the body frame.
        root: ``(L, 3)`` world hips (the chains' roots, which do not move).
        goal: ``(L, 3)`` world points the tips aim at.
        reach, min_reach: ``(L,)`` m, the distance band from the root in which a goal is reached exactly.

    Returns:
        ``(mid0, hint, mid, tip, reachable)``: the rest mid joint and the hint carried into the world
        ``(L, 3)``, the solved mid joint and tip ``(L, 3)`` (the tip set to the goal exactly where it is
        reachable), and ``reachable`` ``(L,)`` bool (``min_reach <= |goal - root| <= reach``).
    """
    mid0, tip0, hint = transform_rows_many(rotation, position, limb_body, (rest_mid, rest_tip, rest_hint))
    d = distance(goal, root)
    mid, tip = solve_two_bone(root, mid0, tip0, goal, hint, check=False)
    reachable = (d <= reach) & (d >= min_reach)
    return mid0, hint, mid, where_rows(reachable, goal, tip), reachable
