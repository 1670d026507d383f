"""Movement: turn input into body motion (pelvis-driven control, thesis §3.4.1).

Intent is body-relative (forward along +Z, strafe to the right along -X) but
only ``turn`` turns the body, so holding strafe or back never spins it (the
original re-read input against the current heading every frame). Speed is
``movement_speed / body weight``, times ``sprint_multiplier`` while
sprinting; velocity and yaw rate ease toward the intent with smoothing time
``body weight / turn_speed``. Motion into a blocked arc is refused: the part
of the velocity pointing into it is removed so the body slides along a wall or
cliff edge instead of stopping dead. Finally the move is shortened so that no
planted leg (nor a stepping leg's destination) is stretched past
``stretch_limit`` of its reach or folded tighter than its solver allows: a
creature never outruns its legs, and planted feet never slide.

The yaw rate is capped where the legs stand too close together for the rate the
legs can step at: a turn asks every leg to step, and past it neighbouring feet would
reach past each other (:func:`ecs_loco.systems.turning.turn_cap`; a spider's eight
legs, about 30° apart, allow about 90°/s, its full rate). Where a shortened move
would also shorten the turn, the full turn is tried with the shortened travel first
and kept if every leg stays in reach, so a held turn stays smooth while the legs
catch up (the turn is what the player sees stutter). With adaptive steps, the speed
is also scaled by ``Motion.foothold_scale``: eased toward a value set by the worst
foothold score (``Target.score``) of the targets ahead of the body, so the body
slows smoothly in front of an edge or a field of holes instead of marching its legs into it.

Following sections (``Follow``) are then pulled after their leader, level by
level, each kept ``spacing`` behind on the line toward its old position. A
chain whose root is asked to strafe is first carried sideways by the part of
the root's move across its heading (``_sideways``; in full where the move is
mostly sideways, fading out where it is mostly ahead), so its sections walk
sideways beside the head instead of swinging round behind it; their
``Motion.velocity`` is then that sideways velocity (0 otherwise), which their
feet lead and land for.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import (
    AwarenessCircle,
    Body,
    Motion,
    MovementIntent,
    TipConstraint,
    Transform,
)
from ecs_loco.core import jit
from ecs_loco.core.arclimit import slide_kept, slide_off_blocked, slide_walls
from ecs_loco.core.follow import follow_leaders
from ecs_loco.core.full_move import full_motion, full_reach
from ecs_loco.core.motion import asked_motion, eased_motion
from ecs_loco.core.reach import chain_fraction_in_annulus, leaves_reach
from ecs_loco.core.short_move import hips_moved, turn_kept
from ecs_loco.core.vec import all_set, any_set, filled
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.crawl import crawl_scale, crawling
from ecs_loco.systems.footholds_ahead import foothold_eased, foothold_scale
from ecs_loco.systems.intent import asked_speed
from ecs_loco.systems.short_move import margin_clear, stability_scale
from ecs_loco.systems.turning import turn_cap

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

PASS = jit.register_pass("full_move", "Movement: single leaders moving in full, in ecs_loco.core.full_move's passes")
_FULL = jit.TWINS["ecs_loco.core.full_move.full_motion"]  # wired (and not switched off alone)
jit.register_pass("slide_off", "Movement: the slide off a blocked arc, two compiled calls around numpy's arctangents",
                  twins=(slide_walls, slide_kept))
jit.register_pass("short_hips", "Movement: a shortened move's hips and its turn retry's reach test, one call each",
                  twins=(hips_moved, turn_kept))


class Movement(LocomotionSystem):
    reads = (
        "MovementIntent.*",
        "Body.movement_speed",
        "Body.sprint_multiplier",
        "Body.turn_speed",
        "Body.turn_rate_deg",
        "Body.arc_half_width_deg",
        "Body.stretch_limit",
        "Body.step_size (turn geometry)",
        "Body.step_speed (turn geometry)",
        "Body.adaptive_steps",
        "Body.stable_lift/stability_margin/speed_gait/crawl (stability and crawl pace)",
        "Weight.value (bodies and limbs)",
        "AwarenessCircle.blocked",
        "Target.score (adaptive steps)",
        "Target.position (adaptive steps)",
        "TipConstraint.position",
        "TipConstraint.planted",
        "TipConstraint.destination",
        "TipConstraint.held",
        "Transform.pitch",
        "Transform.roll",
        "LocomotionWorld.com (last tick's, for the support margin)",
        "LocomotionWorld.reach",
        "LocomotionWorld.min_reach",
        "LocomotionWorld.tuning.movement",
        "LocomotionWorld.tuning.crawl",
        "LocomotionWorld.tuning.rhythm",
        "LocomotionWorld.tuning.gate",
        "LocomotionWorld.tuning.strafing",
        "LocomotionWorld.tuning.turning",
        "LocomotionWorld.tuning.world",
    )
    writes = (
        "Transform.position (x, z)",
        "Transform.yaw",
        "Transform.rotation",
        "Motion.*",
        "LocomotionWorld.margin_bound (what it measures)",
        "LocomotionWorld.support_groups (cache)",
        "LocomotionWorld.crawlers (cache)",
        "LocomotionWorld.turn_geometry (cache)",
        "LocomotionWorld.turn_cap (cache)",
    )

    def run(self, w: LocomotionWorld) -> None:
        if w.B == 0:
            return
        self._motion = None
        if PASS.runs() and _FULL.on and self._move_in_full(w):
            return
        dt = w.dt
        T, M, P = w.body[Transform], w.body[Motion], w.body[Body]
        if self._motion is None:
            vel, yaw_rate, hit = self._asked(w, foothold_scale(w))
        else:  # the pass's motion, the same bits as _asked's (only the move's length was left to decide)
            vel, yaw_rate, hit, foothold = self._motion
            self._motion = None
            if foothold is not M.foothold_scale:
                M.foothold_scale[:] = foothold
        M.blocked[:] = hit
        d = vel * dt
        dyaw = yaw_rate * dt
        pos0, yaw0 = T.position.copy(), T.yaw.copy()
        # Hips before the move and every foot's anchor, shared by the estimate and the exact check.
        hips0, anchors = self._hips(w, pos0, yaw0), w.anchors()
        est_pos, est_yaw = self._moved(w, pos0, yaw0, d, dyaw)
        est_hips = self._hips(w, est_pos, est_yaw) if w.L else None
        scale = self._reach_scale(w, hips0, est_hips, anchors)
        scale = np.minimum(scale, self._stability_scale(w, d))
        # A crawling quadruped walks slower than its intent (ecs_loco.systems.crawl).
        scale = crawl_scale(w, scale)
        pos1, yaw1 = self._moved(w, pos0, yaw0, d * scale[:, None], dyaw * scale)
        hips1 = self._hips_after(w, est_hips, scale, pos1, yaw1)
        yaw1, hips1, _ = self._keep_turn(w, scale < 1.0, pos1, yaw0 + dyaw, yaw1, hips1, hips0, anchors)
        pos1, yaw1, held = self._guard(w, hips0, hips1, anchors, pos0, yaw0, pos1, yaw1)
        scale = np.where(held, 0.0, scale)
        if w.L and any_set(held):
            # A held body still turns if its legs allow it.
            stay = np.where(held[w.limb_body][:, None], hips0, hips1)
            yaw1, hips1, turned = self._keep_turn(w, held, pos1, yaw0 + dyaw, yaw1, stay, hips0, anchors)
            held &= ~turned
        # The rotation that matches the new heading: Anchoring and Stepping place hips with it
        # (w.poses remembers the hips of the final pose).
        R1 = w.poses.rotation(yaw1, T.pitch, T.roll)
        T.rotation[:] = R1
        if w.L and any_set(held):
            w.poses.remember_hips(pos1, R1, np.where(held[w.limb_body][:, None], hips0, hips1), fresh=True)
        # The velocity state keeps the intent: a body held back for a tick by an
        # over-stretched leg resumes at speed once the leg has stepped.
        M.velocity[:] = vel
        M.yaw_rate[:] = yaw_rate
        M.speed_scale[:] = scale
        T.position[:] = pos1
        T.yaw[:] = yaw1

    def _asked(self, w, foothold: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """This tick's eased velocity ``(B, 3)`` and yaw rate ``(B,)``, and the bodies that hit a blocked arc ``(B,)``.

        The intent's motion in the yaw-only body frame (+Z forward, -X right), less its part into a
        blocked arc (:func:`ecs_loco.core.arclimit.slide_off_blocked`), eased toward; followers are
        still, or carried sideways with a strafing chain's root. ``foothold`` ``(B,)``: this tick's
        foothold slow-down (:func:`ecs_loco.systems.footholds_ahead.foothold_scale`). Changes no state.
        """
        T, M, I, P = w.body[Transform], w.body[Motion], w.body[MovementIntent], w.body[Body]
        wb = w.body_weight()
        leader = w.leader < 0
        local, speed, moving = asked_motion(I.strafe, I.forward, I.sprint, P.movement_speed, P.sprint_multiplier, wb)
        local, hit = slide_off_blocked(w.body[AwarenessCircle].blocked, local, moving, P.arc_half_width_deg)
        cy, sy = np.cos(T.yaw), np.sin(T.yaw)
        alpha = 1.0 - np.exp(-w.dt * P.turn_speed / wb)
        full_rate = np.radians(P.turn_rate_deg)
        if any_set(I.turn != 0.0):
            full_rate = np.minimum(full_rate, turn_cap(w))
        # Eased toward the intent; a body moving into a blocked arc never coasts into it.
        vel, yaw_rate = eased_motion(local, speed, cy, sy, foothold, alpha, M.velocity, M.yaw_rate,
                                     hit, I.turn, full_rate, leader)
        if not all_set(leader):
            # A strafing chain's sections are carried sideways with its root (``_sideways``):
            # their feet lead and land as for that ground velocity.
            carried = self._sideways(w, T.yaw, vel)
            if carried is not None:
                vel[~leader] = carried[~leader]
        return vel, yaw_rate, hit

    def _move_in_full(self, w) -> bool:
        """The tick of bodies that move in full, in three compiled calls.

        :mod:`ecs_loco.core.full_move` does the motion, the reach and the margin screen of :meth:`run`
        for that case (sines, exponentials and the rotation before the move from numpy here). False,
        having changed no state (only the pose caches), wherever a rule it leaves out may apply:
        a quadruped crawling this tick, a move shortened or held, a margin to measure. The numpy path
        then runs the whole tick, with this tick's motion handed over (``self._motion``). Followers
        move by run()'s numpy functions (still, carried, pulled after their leaders) between the first
        two calls; where some arc is blocked, every body's motion and move are run()'s numpy ones
        (:meth:`_asked`, :meth:`_moved`) and only the reach and the margin screen are compiled. A
        foothold slow-down's eased scale goes into the motion and is written only with the move.
        """
        # A quadruped not crawling this tick walks by the common rules (crawl_scale leaves it alone).
        if w.L == 0 or crawling(w) is not None:
            return False
        # A foothold slow-down's scale, written only where the pass takes the tick.
        foothold = foothold_eased(w)
        dt = float(w.dt)
        T, M, I, P = w.body[Transform], w.body[Motion], w.body[MovementIntent], w.body[Body]
        wb = w.body_weight()
        B = w.B
        if any_set(w.body[AwarenessCircle].blocked):
            # A blocked arc's slide is run()'s numpy motion and move (the estimate, kept to the bit in full).
            vel, yaw_rate, hit = self._asked(w, foothold)
            pos1, yaw1 = self._moved(w, T.position, T.yaw, vel * dt, yaw_rate * dt)
            return self._reach_in_full(w, vel, yaw_rate, pos1, yaw1, hit, foothold, dt, wb)
        cap = turn_cap(w) if any_set(I.turn) else wb  # (the kernel reads a cap only once a body turns)
        vel, yaw_rate, pos1, yaw1 = full_motion(
            I.strafe, I.forward, I.sprint, P.movement_speed, P.sprint_multiplier, wb, np.cos(T.yaw), np.sin(T.yaw),
            foothold, 1.0 - np.exp(-dt * P.turn_speed / wb), M.velocity, M.yaw_rate, I.turn, P.turn_rate_deg,
            cap, dt, T.position, T.yaw, np.empty((B, 3)), np.empty(B), np.empty((B, 3)), np.empty(B))
        leader = w.leader < 0
        if not all_set(leader):
            # Followers as run() moves them (its estimate, which a move taken in full keeps to the bit).
            vel[~leader] = 0.0
            yaw_rate[~leader] = 0.0
            carried = self._sideways(w, T.yaw, vel)
            if carried is not None:
                vel[~leader] = carried[~leader]
            pos1, yaw1 = self._moved(w, T.position, T.yaw, vel * dt, yaw_rate * dt)
        return self._reach_in_full(w, vel, yaw_rate, pos1, yaw1, None, foothold, dt, wb)

    def _reach_in_full(self, w, vel, yaw_rate, pos1, yaw1, hit, foothold, dt, wb) -> bool:
        """The move to ``pos1`` ``(B, 3)``, ``yaw1`` ``(B,)`` written, with ``vel``, ``yaw_rate`` and the
        blocked ``hit`` ``(B,)`` (None: nothing blocked) and the foothold slow-down ``foothold`` ``(B,)``,
        where it is taken in full with no margin to measure.

        False, having changed no state but the pose caches, otherwise.
        """
        B = w.B
        T, M, P = w.body[Transform], w.body[Motion], w.body[Body]
        # The rotation after the move is built in the pass from numpy's sines and remembered as
        # w.poses.rotation would make it.
        poses = w.poses
        trig_yaw = np.empty((2, B))
        np.cos(yaw1, out=trig_yaw[0]), np.sin(yaw1, out=trig_yaw[1])
        tc = w.limb[TipConstraint]
        R1, hips1, full = full_reach(w.poses.rotation(T.yaw, T.pitch, T.roll), T.position, trig_yaw,
                                     poses.trig(T.pitch), poses.trig(T.roll), pos1, w.limb_body,
                                     w.rest_root, tc.planted, tc.position, tc.destination, P.stretch_limit, w.reach,
                                     w.min_reach, float(w.tuning.world.fold_margin), w.chain_root,
                                     np.empty((B, 3, 3)), np.empty((w.L, 3)))
        R1 = poses.remember_rotation(yaw1, T.pitch, T.roll, R1, None, None, trig_yaw)
        w.poses.remember_hips(pos1, R1, hips1, fresh=True)  # the numpy path's estimate, if it runs
        if not full or not self._margin_clear(w, vel, dt, wb):
            # run()'s numpy path takes this tick's motion as it is (not the move).
            self._motion = (vel, yaw_rate, np.zeros(B, bool) if hit is None else hit, foothold)
            return False
        M.blocked[:] = False if hit is None else hit
        if foothold is not M.foothold_scale:
            M.foothold_scale[:] = foothold
        T.rotation[:] = R1
        M.velocity[:] = vel
        M.yaw_rate[:] = yaw_rate
        M.speed_scale[:] = 1.0
        T.position[:] = pos1
        T.yaw[:] = yaw1
        return True

    @staticmethod
    def _margin_clear(w, vel, dt, wb) -> bool:
        """No support group's move ``vel * dt`` needs its margin measured.

        ``vel`` ``(B, 3)`` world frame, ``wb`` ``(B,)`` body weights
        (:func:`ecs_loco.systems.short_move.margin_clear`).
        """
        return margin_clear(w, vel, dt, wb)

    def _keep_turn(self, w, slowed, pos, yaw_full, yaw1, hips1, hips0, anchors):
        """Slowed or held leaders keep their full turn where every leg still reaches: a held turn stays smooth.

        Only single-body leaders that turn are retried (``slowed`` ``(B,)``),
        at ``pos`` with ``yaw_full``, with the exact hips of that pose.
        Returns ``(yaw1, hips1, kept)``; ``hips1`` is remembered as the
        hips of the returned pose.
        """
        kept = np.zeros(w.B, bool)
        if w.L == 0 or not any_set(slowed):
            return yaw1, hips1, kept
        single = np.bincount(w.chain_root, minlength=w.B) == 1
        retry = slowed & (yaw_full != yaw1) & single & (w.leader < 0)
        if not any_set(retry):
            return yaw1, hips1, kept
        yaw_try = np.where(retry, yaw_full, yaw1)
        T = w.body[Transform]
        R = w.poses.rotation(yaw_try, T.pitch, T.roll)
        hips = np.empty_like(hips1)
        if not turn_kept(R, pos, w.limb_body, w.rest_root, retry, hips0, anchors, w.reach, w.min_reach,
                         float(w.tuning.world.fold_margin), w.body[Body].stretch_limit, hips1, hips, kept):
            return yaw1, hips1, kept
        yaw1 = np.where(kept, yaw_try, yaw1)
        return yaw1, w.poses.remember_hips(pos, w.poses.rotation(yaw1, T.pitch, T.roll), hips, fresh=True), kept

    @staticmethod
    def _moved(w, pos0, yaw0, d, dyaw):
        """Positions and yaws after moving leaders by ``d``, ``dyaw`` and pulling followers after them."""
        pos = pos0.copy()
        yaw = yaw0 + dyaw
        carry = None
        if w.follow_levels:
            # Followers are placed after their leader below (a strafing chain's carry their velocity).
            d = np.where((w.leader < 0)[:, None], d, 0.0)
            carry = Movement._sideways(w, yaw0, d)
        pos[:, 0] += d[:, 0]
        pos[:, 2] += d[:, 2]
        if w.follow_levels:  # (no followers: nothing to place)
            follow_leaders(pos, yaw, w.leader, w.spacing, w.follow_levels, carry)
        return pos, yaw

    @staticmethod
    def _sideways(w, yaw0, d):
        """``(B, 3)`` the sideways part of each strafing chain root's move ``d``, for every body of its chain; or None.

        A strafing chain is carried sideways as a whole (its sections walk
        sideways beside the head, as the head does) instead of swinging round
        behind the head's path until the first section stands beside it and
        its legs reach over the head's. Only the part of the root's move
        across its heading (``yaw0``) is carried, and only while the root is
        asked to strafe: in full once at least ``w.tuning.strafing.chain_share``
        of the move is sideways, not at all at or below ``carry_from`` (a walk steered by the
        autopilot's small strafe keeps following the head's path); along its
        heading the sections still follow its path. None where no chain
        strafes (a walk ahead is unchanged to the bit).
        """
        root = w.chain_root
        strafing = w.body[MovementIntent].strafe[root] != 0.0
        if not any_set(strafing):
            return None
        y = yaw0[root]
        # The root's right-hand axis on the ground plane (heading yaw faces (sin, cos)).
        rx, rz = np.cos(y), -np.sin(y)
        side = d[root, 0] * rx + d[root, 2] * rz
        # In full once the move is mostly sideways, fading out below: a walk with an
        # autopilot's small steering strafe keeps following the head's path.
        share = np.abs(side) / np.maximum(np.hypot(d[root, 0], d[root, 2]), 1e-300)
        knobs = w.tuning.strafing
        full = np.clip((share - knobs.carry_from) / (knobs.chain_share - knobs.carry_from), 0.0, 1.0)
        side = np.where(strafing, side * full, 0.0)
        out = np.zeros((w.B, 3))
        out[:, 0] = side * rx
        out[:, 2] = side * rz
        return out

    @staticmethod
    def _hips(w, pos, yaw):
        T = w.body[Transform]
        return w.poses.hips(pos, w.poses.rotation(yaw, T.pitch, T.roll))

    def _reach_scale(self, w, hips0, hips1, anchors) -> np.ndarray:
        """Per-body fraction of this tick's move that keeps every planted leg of its chain in reach."""
        if w.L == 0:
            return filled(w.B, 1.0)
        r_min, r_max = w.reach_band(w.body[Body].stretch_limit[w.limb_body])
        return chain_fraction_in_annulus(hips0, hips1, anchors, r_min, r_max, w.limb_body, w.chain_root)

    def _stability_scale(self, w, d) -> np.ndarray:
        """Per-body fraction ``(B,)`` of this tick's move ``d`` ``(B, 3)`` that keeps the COM over the planted feet
        (:func:`ecs_loco.systems.short_move.stability_scale`: a compiled screen, then the exact rule)."""
        return stability_scale(w, d)

    def _hips_after(self, w, est_hips, scale, pos1, yaw1):
        """Hips of the shortened move: the estimate's wherever a chain moves in full.

        A chain with scale 1 moved by exactly the estimated ``d`` and ``dyaw``
        (times 1.0), so its bodies' poses and hips are the estimate's, bit for
        bit; only the shortened chains' hips are transformed again.
        """
        if w.L == 0:
            return None
        short = scale < 1.0
        if not any_set(short):
            return est_hips  # the pose is the estimate's, bit for bit, and its hips are remembered
        R1 = w.poses.rotation(yaw1, w.body[Transform].pitch, w.body[Transform].roll)
        hips = hips_moved(R1, pos1, w.limb_body, w.rest_root, short, est_hips, np.empty_like(est_hips))
        return w.poses.remember_hips(pos1, R1, hips, fresh=True)

    def _guard(self, w, hips0, hips1, anchors, pos0, yaw0, pos1, yaw1):
        """Undo the move of any chain that would leave a planted foot out of the leg's reach.

        Followers move non-linearly, so the linear reach estimate can be off
        for them; this exact check keeps planted feet from ever sliding.
        ``hips1`` are the hips at ``pos1``, ``yaw1``.
        """
        held = np.zeros(w.B, bool)
        if w.L == 0:
            return pos1, yaw1, held
        bad = leaves_reach(hips0, hips1, anchors, w.reach, w.min_reach)
        if not any_set(bad):
            return pos1, yaw1, held
        chain_bad = np.zeros(w.B, bool)
        chain_bad[w.chain_root[w.limb_body[bad]]] = True
        held = chain_bad[w.chain_root]
        pos1 = np.where(held[:, None], pos0, pos1)
        yaw1 = np.where(held, yaw0, yaw1)
        return pos1, yaw1, held
