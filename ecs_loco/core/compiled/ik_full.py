"""IK's common two-bone tick as one compiled call: the pass, the joint placement and the limb columns.

:func:`two_bone_tick` runs, in order and in one call, the loops the numpy path's twins run one call
each (:func:`ecs_loco.core.compiled.ik_pass.two_bone_pass`'s three and
:func:`ecs_loco.core.compiled.chain.place_joints`'s first), so its bits are theirs, which are the numpy
kernels'. It hands the tick back (returns False, having written nothing the world keeps) where the
numpy path would do more than those loops: a solved first segment outside its root cone (turned back by
:func:`ecs_loco.core.limits.cone_two_bone`) or a straight leg with inner joints (placed on the body's rest
bend normal). The caller is :mod:`ecs_loco.systems.ik_fused`.
"""

from __future__ import annotations

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.chain import _place_joints_into
from ecs_loco.core.compiled.ik import solve_two_bone_into
from ecs_loco.core.compiled.ik_pass import carry_and_aim, pin_and_test

__all__ = ["two_bone_tick"]

# The serial builds: the tick is taken only for batches below the parallel threshold.
_carry = carry_and_aim.serial
_solve = solve_two_bone_into.serial
_pin = pin_and_test.serial
_place = _place_joints_into.serial


@kernel
def two_bone_tick(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, reach, min_reach,
                  band_min, band_max, cone_dot_min, mid_row, inner_limb, inner_joint, inner_segment, inner_local,
                  rows, d, ones, flags, straight, joints, out_root, out_mid, out_tip):
    """Solve and place every limb's two-bone chain; True when the tick is taken.

    Args:
        rotation, position: ``(B, 3, 3)``, ``(B, 3)`` body poses (world).
        limb_body .. cone_dot_min: as :func:`ecs_loco.core.ik_pass.two_bone_pass` takes them (``root`` writable).
        mid_row .. inner_local: the joint layout as :func:`ecs_loco.core.chain.place_joints` takes it.
        rows: ``(6, L, 3)`` scratch (the carried mid joint, tip and hint, the aim, the solved mid and tip);
            ``d``, ``ones`` ``(L,)`` scratch (``ones`` all 1.0); ``flags`` ``(2, L)`` bool scratch;
            ``straight`` ``(K,)`` bool scratch, all False.
        joints: ``(L, J, 3)`` world joints, filled when the tick is taken.
        out_root, out_mid, out_tip: ``(L, 3)`` the limb columns, written only when the tick is taken.
    """
    mid0, tip0, hint, aim, mid, tip = rows[0], rows[1], rows[2], rows[3], rows[4], rows[5]
    _carry(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, band_min, band_max,
           mid0, tip0, hint, aim, d)
    _solve(root, mid0, tip0, aim, hint, ones, ones, False, True, mid, tip)
    reachable, out_of_cone = flags[0], flags[1]
    _pin(root, goal, mid0, mid, tip, d, reach, min_reach, cone_dot_min, reachable, out_of_cone)
    L = d.shape[0]
    for i in range(L):
        if out_of_cone[i]:
            return False
    _place(root, mid, tip, mid_row, inner_limb, inner_joint, inner_segment, inner_local, joints, straight)
    bent = True
    for k in range(straight.shape[0]):
        if straight[k]:
            straight[k] = False  # the scratch stays all False for the next tick
            bent = False
    if not bent:
        return False
    for i in range(L):
        for c in range(3):
            out_root[i, c] = root[i, c]
            out_mid[i, c] = mid[i, c]
            out_tip[i, c] = tip[i, c]
    return True
