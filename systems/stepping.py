"""Stepping: when a leg lifts, where it goes, and how (thesis §3.1 and §3.2).

A planted limb starts a step when all of these hold:

- its tip is farther than ``step_size`` from its target, or its target has
  left the leg's reach, or its hip has moved so far that the planted leg is
  stretched past ``REACH_TRIGGER`` of its reach or folded nearly shut (the
  thesis's reach clause was dead code);
- its target is on walkable ground and traversable;
- its opposite limb and its same-side neighbours are planted, and none of
  them starts a step this same tick with a better claim (the one farther
  from its target goes first; ties go to the lower row). The rule holds for
  every creature, built in code or set up automatically.

At lift-off the destination is fixed: the target plus the body's ground
velocity times the step's duration (where the target will be when the foot
lands), pulled in toward where the hip will be so the leg lands at most
``LANDING_STRETCH`` of its reach (a step that lands out of reach would have
to be taken again at once), and cast onto the ground. The tip then follows the arc
``lerp(lift_off, destination, s) + up·4h·s(1−s)`` and lands exactly on the
destination when ``s`` reaches 1. A step lasts ``limb weight / step_speed``
seconds, divided by ``sprint_multiplier`` while sprinting: sprinting makes
steps faster, never slower. Steps advance by the fixed tick, so where a foot
lands does not depend on the frame rate.
"""

from __future__ import annotations

import numpy as np

from components import Body, Motion, MovementIntent, Target, TipConstraint
from ecs_loco.core.arc import arc_point
from ecs_loco.core.footing import foothold
from ecs_loco.core.vec import norm
from systems.base import LocomotionSystem
from systems.traversability import TRIM, inside_obstacle

#: A planted leg stretched past this fraction of its reach steps even if its target is near.
REACH_TRIGGER = 0.9
#: A planted leg folded to within this fraction of its span of its minimum reach steps.
FOLD_TRIGGER = 0.15
#: A step's destination is pulled in toward the (predicted) hip to land at most this stretched.
LANDING_STRETCH = 0.8


class Stepping(LocomotionSystem):
    reads = (
        "Target.position",
        "Target.grounded",
        "Target.traversable",
        "Body.step_size",
        "Body.step_height",
        "Body.step_speed",
        "Body.sprint_multiplier",
        "MovementIntent.sprint",
        "Motion.velocity",
        "Weight.value (limb)",
        "Transform (hips)",
    )
    writes = ("TipConstraint.*", "LocomotionWorld.lifted", "LocomotionWorld.landed")

    def run(self, w) -> None:
        if w.L == 0:
            return
        tc, tg = w.limb[TipConstraint], w.limb[Target]
        P = w.body[Body]
        lb = w.limb_body
        planted = tc.planted.copy()

        dist = norm(tc.position - tg.position)
        step_size = P.step_size[lb]
        hips = w.hips()
        hip_dist = norm(hips - tc.position)
        stretch = hip_dist / w.reach
        folded = hip_dist < w.min_reach + FOLD_TRIGGER * (w.reach - w.min_reach)
        target_gone = norm(hips - tg.position) > w.reach
        trigger = (dist > step_size) | (stretch > REACH_TRIGGER) | folded | target_gone
        want = planted & tg.grounded & tg.traversable & trigger

        # Only limbs that want to step are checked against their conflicts (a few a tick).
        air = ~planted
        idx = np.flatnonzero(want)
        nb = w.conflicts[idx]
        busy = np.any((nb >= 0) & air[np.maximum(nb, 0)], axis=1)
        idx = idx[~busy]
        cand = np.zeros(w.L, bool)
        cand[idx] = True
        if len(idx):
            b = lb[idx]
            sprint = w.body[MovementIntent].sprint[b]
            duration = w.limb_weight()[idx] / P.step_speed[b] / np.where(sprint, P.sprint_multiplier[b], 1.0)
            duration = np.maximum(duration, w.dt)
            M = w.body[Motion]
            lead = M.velocity[b] * M.speed_scale[b][:, None] * duration[:, None]
            hip_now = hips[idx]
            hip = hip_now + lead
            # Land within easy reach of where the hip will be, and within reach of where
            # it is now, in case the body is held back during the step.
            dest = self._within_reach(tg.position[idx] + lead, hip, LANDING_STRETCH * w.reach[idx])
            dest = self._within_reach(dest, hip_now, P.stretch_limit[b] * w.reach[idx])
            y, hit = foothold(w.terrain, dest[:, 0], dest[:, 2])
            dest[:, 1] = y
            # A destination the leg could not reach (a drop, a ledge), or that lies beyond an
            # untraversable obstacle, is no foothold: the limb stays planted.
            com = w.com[lb[idx]]
            near = w.min_reach[idx] + FOLD_TRIGGER * (w.reach[idx] - w.min_reach[idx])
            ok = hit
            for h in (hip, hip_now):
                landing = norm(dest - h)
                ok &= (landing <= P.stretch_limit[b] * w.reach[idx]) & (landing >= near)
            if w.terrain.has_walls:
                ok &= ~w.terrain.segment_blocked(com, com + TRIM * (dest - com)) & ~inside_obstacle(w.terrain, dest)
            cand[idx[~ok]] = False
            idx, duration, dest = idx[ok], duration[ok], dest[ok]
        start = cand & ~self._outranked(w, cand, np.maximum(dist / step_size, stretch / REACH_TRIGGER))
        if np.any(start):
            chosen = start[idx]
            idx, duration, dest = idx[chosen], duration[chosen], dest[chosen]
            tc.lift_off[idx] = tc.position[idx]
            tc.destination[idx] = dest
            tc.duration[idx] = duration
            tc.progress[idx] = 0.0
            tc.planted[idx] = False

        moving = ~tc.planted
        landed = np.zeros(w.L, bool)
        if np.any(moving):
            idx = np.flatnonzero(moving)
            s = np.minimum(tc.progress[idx] + w.dt / tc.duration[idx], 1.0)
            tc.progress[idx] = s
            tc.position[idx] = arc_point(tc.lift_off[idx], tc.destination[idx], s, P.step_height[lb[idx]])
            done = s >= 1.0
            tc.planted[idx[done]] = True
            landed[idx[done]] = True
        w.lifted = start
        w.landed = landed

    @staticmethod
    def _within_reach(dest: np.ndarray, hip: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """Pull destinations toward the hip on the ground plane until within ``radius`` of it."""
        d = dest - hip
        flat = np.hypot(d[:, 0], d[:, 2])
        allowed = np.sqrt(np.maximum(radius * radius - d[:, 1] ** 2, 0.0))
        k = np.where(flat > allowed, allowed / np.maximum(flat, 1e-12), 1.0)
        out = dest.copy()
        out[:, 0] = hip[:, 0] + d[:, 0] * k
        out[:, 2] = hip[:, 2] + d[:, 2] * k
        return out

    @staticmethod
    def _outranked(w, cand: np.ndarray, claim: np.ndarray) -> np.ndarray:
        """Candidates that a conflicting candidate (opposite or neighbour) beats this tick.

        ``(L,)``; only candidate rows are examined (False elsewhere).
        """
        rows = np.flatnonzero(cand)
        nb = w.conflicts[rows]
        valid = nb >= 0
        o = np.maximum(nb, 0)
        mine = claim[rows][:, None]
        beats = (claim[o] > mine) | ((claim[o] == mine) & (o < rows[:, None]))
        out = np.zeros(w.L, bool)
        out[rows] = np.any(valid & cand[o] & beats, axis=1)
        return out
