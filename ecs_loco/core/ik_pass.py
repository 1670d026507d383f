"""IK's per-tick two-bone pass over every limb: rest pose carried by the body, solved, tips pinned where reachable.

One call for the whole world, so a tick of a few creatures is not a handful
of kernel calls each paying its fixed cost (its compiled twin,
:mod:`ecs_loco.core.compiled.ik_pass`, is three compiled calls: the carry and
aim, the two-bone solve, the pinning and cone test). The pass composes the
kernels it names and is their single source of truth: the twin performs the
same operations in the same order, so the results are equal bit for bit.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.frames import transform_rows_many
from ecs_loco.core.ik import solve_two_bone
from ecs_loco.core.limits import clamp_distance, outside_band, outside_cone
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
    band_min: np.ndarray,
    band_max: np.ndarray,
    cone_dot_min: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve every limb's two-bone chain from its rest pose toward its goal (the batch contract is ``(L, 3)``).

    Args:
        rotation: ``(B, 3, 3)`` body rotations; ``position`` ``(B, 3)`` body positions (world, m).
        limb_body: ``(L,)`` int body row of each limb.
        rest_mid, rest_tip, rest_hint: ``(L, 3)`` the mid joint, tip and knee hint in the body frame.
        root: ``(L, 3)`` world hips (the chains' roots, which do not move).
        goal: ``(L, 3)`` world points the tips aim at.
        reach, min_reach: ``(L,)`` m, the distance band from the root in which a goal is reached exactly.
        band_min, band_max: ``(L,)`` m, the root-to-tip distances the mid joint's hinge range allows
            (``-inf``/``inf`` where it is free): a goal outside is aimed at along its ray from the root,
            moved into the band (:func:`ecs_loco.core.limits.clamp_distance`).
        cone_dot_min: ``(L,)`` m², the root cone's test (``-inf`` where there is none), see
            :func:`ecs_loco.core.limits.outside_cone`.

    Returns:
        ``(mid0, hint, mid, tip, reachable, out_of_cone)``: the rest mid joint and the hint carried into
        the world ``(L, 3)``, the solved mid joint and tip ``(L, 3)`` (the tip set to the goal exactly where
        it is reachable), ``reachable`` ``(L,)`` bool (``min_reach <= |goal - root| <= reach``) and
        ``out_of_cone`` ``(L,)`` bool, the solved first segments outside their root cone (for the caller
        to turn back, :func:`ecs_loco.core.limits.cone_two_bone`).
    """
    mid0, tip0, hint = transform_rows_many(rotation, position, limb_body, (rest_mid, rest_tip, rest_hint))
    d = distance(goal, root)
    aim = goal
    out = outside_band(d, band_min, band_max)
    if out.any():
        r = np.flatnonzero(out)
        aim = goal.copy()
        aim[r] = clamp_distance(root[r], goal[r], band_min[r], band_max[r])
    mid, tip = solve_two_bone(root, mid0, tip0, aim, hint, check=False)
    reachable = (d <= reach) & (d >= min_reach)
    return mid0, hint, mid, where_rows(reachable, goal, tip), reachable, outside_cone(root, mid, mid0, cone_dot_min)
