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

Beyond the thesis, per body switches:

- ``Body.multi_joint_ik``: limbs that ask for FABRIK (``Limb.solver``; by
  default chains of five or more joints) are solved by the batched
  :func:`ecs_loco.core.fabrik.solve_fabrik` instead, one call per joint count,
  from the same body-carried rest pose, every joint drawn where it solved.
  Four-joint chains stay two-bone by default: for a crowd of 1,000 reference
  spiders FABRIK would cost several milliseconds a tick, far over the
  ~0.3 ms allowance, for a leg the two-bone solve already reaches exactly.
- ``Body.joint_limits``: limbs with a :class:`components.JointLimits` keep
  them. Two-bone limbs aim at the goal moved into the distance band the
  mid joint's hinge range allows, then their first segment is kept in the
  root cone (see :func:`ecs_loco.core.limits.cone_two_bone`); FABRIK limbs
  enforce hinges and cone on every pass.

``LocomotionWorld.reach``/``min_reach`` follow the solver each limb uses and
its limits (:meth:`LocomotionWorld.refresh_ik`), so stepping, movement and the
metrics judge reach by what the solver can really do.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Limb, TipConstraint, Transform
from ecs_loco.core.ik_pass import two_bone_pass
from ecs_loco.core.limits import cone_two_bone
from ecs_loco.core.vec import norm
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.ik_fused import pose_two_bone
from ecs_loco.systems.limb_solvers import solve_chains

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld


class IK(LocomotionSystem):
    reads = ("Transform.position", "Transform.rotation", "Limb.hint", "TipConstraint.position",
             "Body.multi_joint_ik", "Body.joint_limits", "LocomotionWorld.tuning.ik")
    writes = (
        "Limb.root",
        "Limb.mid",
        "Limb.tip",
        "LocomotionWorld.joints",
        "LocomotionWorld.tick (advanced: the tick is over)",
        # What each limb's solver reaches, re-derived when a body's switches change (refresh_ik):
        "LocomotionWorld.reach/min_reach/use_fabrik/limits_on/fabrik_groups",
        "LocomotionWorld.hinge_band/any_hinge_band/cone_dot_min/any_cone/ik_key",
    )

    #: Iterations the last FABRIK solve of each joint count used (for benchmarks and tests).
    last_fabrik_iterations: dict[int, int]

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.last_fabrik_iterations = {}
        self._fused_scratch = None

    def run(self, w: LocomotionWorld) -> None:
        if w.L == 0:
            w.joints = np.zeros((0, 3, 3))
            w.tick += 1
            return
        w.refresh_ik()
        # The common tick (every limb two-bone, inside its cones) as one compiled call; else the numpy path.
        if pose_two_bone(w, self):
            w.tick += 1
            return
        T = w.body[Transform]
        limb = w.limb[Limb]
        lb = w.limb_body

        # The hips Gait's final pose already placed (w.poses remembers them).
        root = w.poses.hips()
        goal = w.limb[TipConstraint].position
        # Carry the rest pose, aim inside the hinge bands, solve, pin and test the cones in one pass.
        lo, hi = w.hinge_band
        mid0, hint, mid, tip, reachable, out = two_bone_pass(
            T.rotation, T.position, lb, w.rest_mid, w.rest_tip, limb.hint, root, goal, w.reach, w.min_reach,
            lo, hi, w.cone_dot_min,
        )
        if w.any_cone and out.any():
            r = np.flatnonzero(out)
            up0 = mid0[r] - root[r]
            axis = up0 / norm(up0)[:, None]
            mid[r], tip[r] = cone_two_bone(root[r], mid[r], tip[r], axis, w.cone[r])
        joints = w.place_joints(T.rotation, root, mid, tip)
        for J, rows in w.fabrik_groups:
            self._solve_fabrik(w, T, J, rows, root, goal, hint, reachable, joints, mid, tip)
        limb.root[:] = root
        limb.mid[:] = mid
        limb.tip[:] = tip
        w.joints = joints
        w.tick += 1

    def _solve_fabrik(self, w, T, J, rows, root, goal, hint, reachable, joints, mid, tip) -> None:
        b = w.limb_body[rows]
        R = T.rotation[b]
        start = np.einsum("lij,lkj->lki", R, w.rest_joints[rows, :J]) + T.position[b][:, None, :]
        start[:, 0] = root[rows]
        res = solve_chains(w, rows, R, start, goal[rows], hint[rows])
        self.last_fabrik_iterations[J] = res.iterations
        sol = res.joints
        # Hit to rounding: pin the tip on the goal so planted feet do not move by a bit.
        exact = reachable[rows] & (res.error <= 1e-9)
        sol[exact, -1] = goal[rows][exact]
        joints[rows, :J] = sol
        joints[rows, J:] = sol[:, -1:, :]
        mid[rows] = sol[np.arange(len(rows)), w.mid_row[rows]]
        tip[rows] = sol[:, -1]
