"""IK: bend every leg so its tip reaches its constraint (last in the tick).

One batched call of :func:`ecs_loco.core.ik.solve_two_bone` over every limb
in the world: each chain starts from its rest pose carried by the body's
current transform (so nothing drifts from tick to tick), bends toward its
knee hint, and reaches the TipConstraint position. Where the goal is within
reach the tip is set to it exactly (so planted feet do not move by a single
bit); where it is not, the leg points straight at it. Joints between root and
mid, or mid and tip, ride rigidly on their segment in the leg's bend plane.
Running last makes the drawn pose consistent: hips on the body, planted feet
where they were planted.
"""

from __future__ import annotations

import numpy as np

from components import Limb, TipConstraint, Transform
from ecs_loco.core.frames import transform_rows_many
from ecs_loco.core.ik import solve_two_bone
from ecs_loco.core.vec import norm
from systems.base import LocomotionSystem


class IK(LocomotionSystem):
    reads = ("Transform.position", "Transform.rotation", "Limb.hint", "TipConstraint.position")
    writes = ("Limb.root", "Limb.mid", "Limb.tip", "LocomotionWorld.joints")

    def run(self, w) -> None:
        if w.L == 0:
            w.joints = np.zeros((0, 3, 3))
            w.tick += 1
            return
        T = w.body[Transform]
        limb = w.limb[Limb]
        lb = w.limb_body

        # The hips Gait's final pose already placed (w.hips remembers them).
        root = w.hips()
        mid0, tip0, hint = transform_rows_many(T.rotation, T.position, lb, (w.rest_mid, w.rest_tip, limb.hint))
        goal = w.limb[TipConstraint].position
        mid, tip = solve_two_bone(root, mid0, tip0, goal, hint, check=False)
        d = norm(goal - root)
        reachable = (d <= w.reach) & (d >= w.min_reach)
        tip = np.where(reachable[:, None], goal, tip)
        limb.root[:] = root
        limb.mid[:] = mid
        limb.tip[:] = tip
        w.joints = w.place_joints(T.rotation, root, mid, tip)
        w.tick += 1
