"""Which IK solver each limb may use, its joint limits, and what each choice can reach.

Filled at a repack (:func:`derive_ik`) and refreshed by the IK system every
tick (:func:`refresh_ik`, cheap when no body switched ``multi_joint_ik`` or
``joint_limits``), so every system judges reach by what the solver can really
do. The fields are declared on :class:`~ecs_loco.systems.resources.LocomotionWorld`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import esper
import numpy as np

from ecs_loco.components import Body, JointLimits
from ecs_loco.core.fabrik import FabrikResult, solve_fabrik
from ecs_loco.core.limits import hinge_reach
from ecs_loco.core.vec import norm

if TYPE_CHECKING:  # annotations only: resources imports this module
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["derive_ik", "planar_chain_reach", "refresh_ik", "solve_chains"]


def derive_ik(w: LocomotionWorld, limbs: list) -> None:
    """Which solver each limb may use, its joint limits, and the reach of each choice.

    The two-bone values (``reach``/``min_reach`` as computed above) stay the
    reach of two-bone limbs without limits; :meth:`refresh_ik` picks, per
    limb and per the bodies' switches, what ``reach``/``min_reach`` hold.
    """
    L = w.L if limbs else 0
    jmax = w.rest_joints.shape[1]
    w.reach_two_bone = w.reach.copy()
    w.min_reach_two_bone = w.min_reach.copy()
    w.fabrik_eligible = np.array([c[0].uses_fabrik for _, c in limbs], bool).reshape(L)
    found = [esper.try_component(e, JointLimits) for e, _ in limbs]
    w.has_limits = np.array([f is not None for f in found], bool).reshape(L)
    lo = np.zeros((L, max(jmax - 2, 0)))
    hi = np.full((L, max(jmax - 2, 0)), np.pi)
    cone = np.full(L, np.pi)
    for i, f in enumerate(found):
        if f is not None:
            q = len(f.hinge_min_deg)
            lo[i, :q] = np.radians(f.hinge_min_deg)
            hi[i, :q] = np.radians(f.hinge_max_deg)
            cone[i] = np.radians(f.cone_deg)
    w.hinge_min, w.hinge_max, w.cone = lo, hi, cone
    ar = np.arange(L)
    # Two-bone: the mid joint's range applies to the root-mid-tip triangle, the one bend
    # that solver has (on a chain with riders the real joint's angle differs from it by
    # a constant; holding the triangle keeps "straight" reachable, as the solver can).
    k = np.clip(w.mid_row - 1, 0, max(jmax - 3, 0))
    t_lo = lo[ar, k] if L and jmax > 2 else np.zeros(L)
    t_hi = hi[ar, k] if L and jmax > 2 else np.full(L, np.pi)
    upper = np.linalg.norm(w.rest_mid - w.rest_root, axis=-1)
    lower = np.linalg.norm(w.rest_tip - w.rest_mid, axis=-1)
    d_lo, d_hi = hinge_reach(upper, lower, t_lo, t_hi)
    w.two_bone_dmin = np.maximum(d_lo, w.min_reach_two_bone)
    w.two_bone_dmax = np.minimum(d_hi, w.reach_two_bone)
    # FABRIK: straight out (or as open as the hinges allow) and folded in.
    w.fabrik_reach = w.chain_length.copy()
    w.fabrik_min_reach = w.min_reach_two_bone.copy()
    w.fabrik_reach_limited = w.chain_length.copy()
    w.fabrik_min_reach_limited = w.min_reach_two_bone.copy()
    lim = np.flatnonzero(w.has_limits & w.fabrik_eligible)
    for r in lim:
        J = int(w.joint_count[r])
        d_open, d_fold = planar_chain_reach(w.rest_joints[r, :J], lo[r, : J - 2], hi[r, : J - 2])
        w.fabrik_reach_limited[r] = d_open
        w.fabrik_min_reach_limited[r] = min(max(w.min_reach_two_bone[r], d_fold), d_open)
    w.ik_key = None
    refresh_ik(w)


def refresh_ik(w: LocomotionWorld) -> None:
    """Apply the bodies' ``multi_joint_ik``/``joint_limits`` switches to the limbs.

    Sets :attr:`use_fabrik`, :attr:`limits_on` ``(L,)`` bool, the FABRIK
    groups :attr:`fabrik_groups` (``[(J, rows)]``), and ``reach``/``min_reach``
    to what each limb's solver can reach root to tip under its limits: the
    two-bone reach for two-bone limbs (narrowed by a hinge range), the chain's
    for FABRIK limbs. Cheap when no switch changed (the IK system calls it
    every tick; a change shows in the other systems from the next tick).
    """
    P = w.body[Body]
    key = (P.multi_joint_ik.tobytes(), P.joint_limits.tobytes(), w.generation)
    if key == w.ik_key:
        return
    w.ik_key = key
    lb = w.limb_body
    mj = P.multi_joint_ik[lb] if w.L else np.zeros(0, bool)
    jl = P.joint_limits[lb] if w.L else np.zeros(0, bool)
    fab = w.fabrik_eligible & mj
    lim = w.has_limits & jl
    w.use_fabrik = fab
    w.limits_on = lim
    tb_lim = lim & ~fab
    # Per-limb bounds the IK system compares against every tick, open (±inf) where unused,
    # so the common case costs two comparisons over all limbs and no gather.
    w.hinge_band = (
        np.where(tb_lim, w.two_bone_dmin, -np.inf),
        np.where(tb_lim, w.two_bone_dmax, np.inf),
    )
    w.any_hinge_band = bool(tb_lim.any())
    # cos(cone) * l1²: a first segment (length l1, like its rest direction) is out of its
    # cone when its dot product with the rest direction falls below this.
    cone_on = tb_lim & (w.cone < np.pi)
    upper2 = np.sum((w.rest_mid - w.rest_root) ** 2, axis=-1)
    w.cone_dot_min = np.where(cone_on, np.cos(w.cone) * upper2, -np.inf)
    w.any_cone = bool(cone_on.any())
    w.reach = np.where(
        fab,
        np.where(lim, w.fabrik_reach_limited, w.fabrik_reach),
        np.where(lim, w.two_bone_dmax, w.reach_two_bone),
    )
    w.min_reach = np.where(
        fab,
        np.where(lim, w.fabrik_min_reach_limited, w.fabrik_min_reach),
        np.where(lim, w.two_bone_dmin, w.min_reach_two_bone),
    )
    rows = np.flatnonzero(fab)
    w.fabrik_groups = [(int(J), rows[w.joint_count[rows] == J]) for J in np.unique(w.joint_count[rows])]


def planar_chain_reach(rest: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
    """Root-to-tip distance of a rest chain ``(J, 3)`` with every joint as open, then as folded, as allowed.

    Bends keep the side the rest pose bends them (as FABRIK does); ``lo``/``hi``
    ``(J-2,)`` interior angles in radians. Both poses are ones the solver can
    take, so every distance between them is reachable.
    """
    bones = np.diff(rest, axis=0)
    lengths = np.linalg.norm(bones, axis=1)
    x = rest[-1] - rest[0]
    x = x / max(np.linalg.norm(x), 1e-12)
    n = np.cross(bones[0], bones[-1])
    y = np.cross(n, x) if np.linalg.norm(n) > 1e-9 else bones[0] - (bones[0] @ x) * x
    y = y / max(np.linalg.norm(y), 1e-12)
    phi = np.arctan2(bones @ y, bones @ x)
    side = np.sign(np.remainder(np.diff(phi) + np.pi, 2 * np.pi) - np.pi)
    side = np.where(side == 0, 1.0, side)

    def reach(bend):
        ang = np.concatenate([[0.0], np.cumsum(side * bend)])
        return float(np.hypot((lengths * np.cos(ang)).sum(), (lengths * np.sin(ang)).sum()))

    return reach(np.pi - hi), reach(np.pi - lo)


def solve_chains(w: LocomotionWorld, rows: np.ndarray, rotation: np.ndarray, start: np.ndarray, goal: np.ndarray,
                 hint: np.ndarray) -> FabrikResult:
    """FABRIK as the IK system solves limbs ``rows`` ``(m,)`` of one joint count ``J``, under their joint limits.

    ``rotation`` ``(m, 3, 3)``: each limb's body rotation (the first bone's
    cone axis is its rest direction carried by it); ``start`` ``(m, J, 3)``
    world: the start pose, root first (the rest pose carried by the body onto
    the hip); ``goal`` and ``hint`` ``(m, 3)`` world: the tip's target and the
    knee hint. Iterations and tolerance are ``IKTuning``'s. Every part of the
    library that poses a FABRIK limb calls this, so a foreseen pose is the pose
    the IK will give.
    """
    J = start.shape[1]
    kwargs = {}
    on = w.limits_on[rows]
    if on.any():
        kwargs["hinge_min"] = np.where(on[:, None], w.hinge_min[rows, : J - 2], 0.0)
        kwargs["hinge_max"] = np.where(on[:, None], w.hinge_max[rows, : J - 2], np.pi)
        rest_dir = np.einsum("lij,lj->li", rotation, w.rest_joints[rows, 1] - w.rest_root[rows])
        kwargs["cone_axis"] = rest_dir / norm(rest_dir)[:, None]
        kwargs["cone"] = np.where(on, w.cone[rows], np.pi)
    knobs = w.tuning.ik
    return solve_fabrik(start, goal, hint, tolerance=knobs.fabrik_tolerance, max_iterations=knobs.fabrik_max_iterations,
                        **kwargs)
