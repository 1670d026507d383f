"""IK's common tick as one compiled call: every limb two-bone, every solved leg inside its cones and bent.

Not a processor: :class:`ecs_loco.systems.ik.IK` calls :func:`pose_two_bone`
first each tick while its pass runs (:data:`PASS`, ``"ik_fused"`` in :func:`ecs_loco.core.jit.passes`).
It takes the tick when no limb is solved by FABRIK and the world has fewer
limbs than the parallel builds' threshold; then
:func:`ecs_loco.core.compiled.ik_full.two_bone_tick` runs the loops of the
numpy path's two-bone pass and joint placement in one call, so the bits are the
same. Where a solved leg leaves its root cone or is straight with inner joints
(rules the numpy path applies after those loops), the call writes nothing and
this returns False, and IK's numpy path runs the tick: that path is the one
source of the rules and the reference the call is tested against
(``tests/test_ik_fused.py``).

Why: on the numpy path (with its twins) a spider's IK tick is four compiled
calls, each with its dispatch and its check of the arguments, and a dozen numpy
calls between them; here it is one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Limb, TipConstraint, Transform
from ecs_loco.core import jit

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.ik import IK
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["PASS", "pose_two_bone"]

#: The switch of the fused call (it runs with the compiled kernels); off, IK keeps its numpy path.
PASS = jit.register_pass("ik_fused", "IK: every limb two-bone, solved and placed in one compiled call")


class _Scratch:
    """The call's working arrays for one world's ``L`` limbs and ``K`` inner joints, made once per generation
    (none of them leaves a tick: the joints the world keeps are made fresh each tick)."""

    def __init__(self, generation: int, L: int, K: int) -> None:
        self.shape = (generation, L, K)
        self.rows = np.empty((6, L, 3))
        self.d = np.empty(L)
        self.ones = np.ones(L)
        self.flags = np.empty((2, L), dtype=np.bool_)
        self.straight = np.zeros(K, dtype=np.bool_)


def pose_two_bone(w: LocomotionWorld, ik: IK) -> bool:
    """Solve and place every limb in one compiled call and end the tick; False (nothing written) otherwise.

    Call after :meth:`LocomotionWorld.refresh_ik`; ``ik`` keeps the scratch (``_fused_scratch``). Writes ``Limb.root/mid/tip``
    and ``LocomotionWorld.joints`` as IK's numpy path does (it does not advance the tick).
    """
    if not PASS.runs() or w.fabrik_groups or w.L >= jit.PARALLEL_ROWS:
        return False
    from ecs_loco.core.compiled.ik_full import two_bone_tick

    K = len(w.inner_limb)
    s = ik._fused_scratch
    if s is None or s.shape != (w.generation, w.L, K):
        s = ik._fused_scratch = _Scratch(w.generation, w.L, K)
    T = w.body[Transform]
    limb = w.limb[Limb]
    root = w.poses.hips()
    # A writable root, as the numpy path's twin hands it to the solve: one specialisation to compile.
    root = root if root.flags.writeable else root.copy()
    lo, hi = w.hinge_band
    joints = np.empty((w.L, w.rest_joints.shape[1], 3))
    taken = two_bone_tick(
        T.rotation, T.position, w.limb_body, w.rest_mid, w.rest_tip, limb.hint, root, w.limb[TipConstraint].position,
        w.reach, w.min_reach, lo, hi, w.cone_dot_min, w.mid_row, w.inner_limb, w.inner_joint, w.inner_segment,
        w.inner_local, s.rows, s.d, s.ones, s.flags, s.straight, joints, limb.root, limb.mid, limb.tip,
    )
    if taken:
        w.joints = joints
    return taken
