"""Gait's common tick in three compiled passes: every body riding its feet over a plane through them.

Not a processor: :class:`ecs_loco.systems.gait.Gait` calls :func:`ride_feet`
first each tick while its pass runs (:data:`PASS`, ``"gait_ride"`` in :func:`ecs_loco.core.jit.passes`).
It takes the tick when every body rides its feet (``Body.realign_mid_step``)
and spans a plane with them; then it computes what Gait's numpy path computes
for that case, in the same operations and order
(:mod:`ecs_loco.core.compiled.gait_ride`), so the bits are the same: the centre
of mass, the plane through the feet, the eased tilt and height, the shortening
that keeps every planted leg in its band. The gate's shift over the coming
support (``Gait._shift``) and the sway (:func:`ecs_loco.systems.sway.support_sway`),
rarer and longer rules, are the numpy path's own functions called here; their
shift is shortened in the last pass with the rest. Any other tick (a body on
the pairs' rule, feet that span no plane) it leaves untouched and returns
False, and Gait's numpy path runs it: that path is the one source of the rules
and the reference the passes are tested against (``tests/test_gait_ride.py``).

Why: a spider's Gait tick on the numpy path is some three hundred Python
calls on arrays of a few rows; here it is three compiled calls and about
twenty numpy ones (the transcendental values, which compiled code must not
compute: numpy's and libm's differ in the last bit).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Limb, TipConstraint, Transform, Weight
from ecs_loco.core import jit
from ecs_loco.core.vec import all_set, clamp
from ecs_loco.systems.sway import support_sway

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.gait import Gait
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["PASS", "ride_feet"]

#: The switch of the fused passes (they run with the compiled kernels); off, Gait keeps its numpy path.
PASS = jit.register_pass("gait_ride", "Gait: every body riding its feet over a plane through them, in three passes")


class _NoField:
    """The grid arguments of the height pass when it does not look the ground up (their types only count)."""

    table = np.zeros(4)
    nx = nz = 2
    x0 = z0 = 0.0
    x1 = z1 = cell = 1.0


_NO_FIELD = (_NoField, (0.0, 0.0, 0.0, 0.0))
_NO_SHIFT = np.zeros((0, 2))


class _Scratch:
    """The passes' working arrays for one world's ``B`` bodies and ``L`` limbs, made once per generation (none
    of them leaves a tick: what the world or the pose memo keeps is made fresh each tick)."""

    def __init__(self, generation: int, B: int, L: int) -> None:
        self.shape = (generation, B, L)
        self.trig_yaw, self.target, self.tilt = np.empty((2, B)), np.empty((2, B)), np.empty((3, B))
        self.coef = np.empty((B, 3))
        self.ok, self.rate, self.decay, self.alpha = np.empty(B, bool), np.empty(B), np.empty(B), np.empty(B)
        self.hips, self.query = np.empty((L, 3)), np.empty((3, B + L))
        self.ground, self.hit = np.empty(B + L), np.empty(B + L, bool)
        self.eased, self.trig0, self.moved = np.empty((3, B)), np.empty((4, B)), np.empty((B, 3))
        self.cols, self.whole = np.empty((4, B)), np.empty(B, bool)


_PASSES = None


def _passes():
    """:mod:`ecs_loco.core.compiled.gait_ride`, imported at first use (it imports numba)."""
    global _PASSES
    if _PASSES is None:
        from ecs_loco.core.compiled import gait_ride

        _PASSES = gait_ride
    return _PASSES


def takes(w: LocomotionWorld) -> bool:
    """Whether this tick is the common case :func:`ride_feet` computes (before its plane is known)."""
    return w.L > 0 and all_set(w.body[Body].realign_mid_step)


def ride_feet(gait: Gait, w: LocomotionWorld) -> bool:
    """Run Gait's tick for the common case and return True, or return False leaving the world untouched.

    ``gait`` the :class:`ecs_loco.systems.gait.Gait` (its plane members and air shares).
    """
    if not PASS.runs() or not takes(w):
        return False
    passes = _passes()
    T, P, tc, limb = w.body[Transform], w.body[Body], w.limb[TipConstraint], w.limb[Limb]
    pos, yaw = T.position, T.yaw
    g = w.tuning.gait
    B, L = w.B, w.L
    s = gait._ride_scratch
    if s is None or s.shape != (w.generation, B, L):
        s = gait._ride_scratch = _Scratch(w.generation, B, L)
    body_of, member = gait._plane_members(w)
    np.cos(yaw, out=s.trig_yaw[0])
    np.sin(yaw, out=s.trig_yaw[1])
    sine = np.sin(np.pi * clamp(tc.progress, 0.0, 1.0))
    com = np.empty((B, 3))
    spans = passes.plane_pass(limb.root, limb.mid, limb.tip, w.limb[Weight].value, w.limb_body, w.body[Weight].value,
                              pos, tc.planted, tc.position, tc.lift_off, tc.destination, tc.progress, sine,
                              gait._air_share(w), float(w.tuning.world.min_weight), member, body_of,
                              float(g.plane_min_spread), w.footprint, s.trig_yaw[0], s.trig_yaw[1], -w.dt,
                              P.realignment_speed, P.ride_height, T.rotation, w.rest_root, w.reach, com, s.coef, s.ok,
                              s.tilt, s.rate, s.hips, s.query)
    if spans != B:
        return False  # a body's feet span no plane: the pairs' rule (numpy path)
    w.com = com
    tilt, query = s.tilt, s.query
    np.arctan(tilt[0], out=s.target[0])
    np.arctan2(tilt[1], tilt[2], out=s.target[1])
    np.exp(s.rate, out=s.decay)
    # The ground under the centres of mass and under the hips in one query (each point's answer is its own),
    # looked up in the pass on a bare heightfield.
    bare = getattr(w.terrain, "bare_heightfield", None)
    bare = None if bare is None else bare()
    if bare is None:
        ground, hit = w.terrain.ground_at(query[0], query[1], below=query[2])
        ground, hit = np.asarray(ground, np.float64), np.asarray(hit, bool)
        field, bounds = _NO_FIELD
    else:
        ground, hit = s.ground, s.hit
        field, bounds = bare
    passes.height_pass(s.decay, T.pitch, s.target[0], T.roll, s.target[1], s.coef, com, pos, P.ride_height, ground,
                       hit, float(g.min_clearance), w.limb_body, s.hips, s.eased, s.alpha, bare is not None, query,
                       field.table, field.nx, field.nz, field.x0, field.z0, field.x1, field.z1, field.cell, *bounds)
    # The gate's shift over the coming support and the sway (numpy: systems.gait.Gait._shift, systems.sway).
    goal = w.shift_goal
    shifted = np.isfinite(goal[:, 0]) if goal is not None and goal.shape == (B, 2) else None
    shift = gait._shift(w, s.alpha)
    sway = support_sway(w, s.alpha, shifted)
    if sway is not None:
        shift = sway if shift is None else shift + sway
    # The rotations' sines as the pose memo takes them (cos then sin, into one array's rows); the eased ones
    # are kept in the memo, so they go into an array of their own.
    eased, trig0, trig1 = s.eased, s.trig0, np.empty((4, B))
    np.cos(T.pitch, out=trig0[0])
    np.sin(T.pitch, out=trig0[1])
    np.cos(T.roll, out=trig0[2])
    np.sin(T.roll, out=trig0[3])
    np.cos(eased[0], out=trig1[0])
    np.sin(eased[0], out=trig1[1])
    np.cos(eased[1], out=trig1[2])
    np.sin(eased[1], out=trig1[3])
    R1, hips1 = np.empty((B, 3, 3)), np.empty((L, 3))
    every = passes.change_pass(s.trig_yaw[0], s.trig_yaw[1], trig0, trig1, pos, eased, T.pitch, T.roll, w.limb_body,
                               w.rest_root, tc.planted, tc.position, tc.destination, w.reach, w.min_reach,
                               float(w.tuning.world.fold_margin), P.stretch_limit, shift is not None,
                               _NO_SHIFT if shift is None else np.ascontiguousarray(shift, np.float64),
                               w.limb[Weight].value, w.body[Weight].value, com, R1, s.moved, hips1, s.cols, s.whole)
    # What the numpy path leaves in the pose memo for IK and the next tick's Movement (the rotation and hips of
    # the eased pose).
    R1 = w.poses.remember_rotation(yaw, eased[0], eased[1], R1, trig1[0:2], trig1[2:4])
    w.poses.remember_hips(s.moved, R1, hips1, fresh=True)
    T.rotation[:] = R1 if every else w.poses.rotation(yaw, T.pitch, T.roll)
    return True
