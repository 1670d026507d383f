"""Gait: centre of mass, body tilt and body height (thesis §3.6.1-3.6.2).

- Centre of mass: weighted mean of every weighted part, the body at its origin
  and each limb at the mean of its solved root, mid and tip, recomputed every
  tick from the current weights (the original froze the total at start and
  counted only some joints).
- The body rides its feet (``Body.realign_mid_step``, on by default): every
  tick its height and tilt ease toward the plane fitted through its feet
  (:func:`ecs_loco.core.gait.fit_plane`), each foot weighted by its limb's
  weight times how planted it is (:func:`ecs_loco.core.gait.contact_weight`:
  1 planted, ``GaitTuning.air_share`` at mid-swing (``pair_air_share`` for a
  walking or trotting quadruped), with no jump at lift-off
  or touch-down) at the point it bears on
  (:func:`ecs_loco.core.gait.contact_point`: a foot in the air counts on its
  way from lift-off to destination). A centipede section's plane takes in
  the feet of the sections its limb pairs reach into. Pitch and roll put the
  body's up axis on the plane's normal
  (:func:`ecs_loco.core.gait.plane_tilt`); the height eases toward
  ``ride_height`` above the plane under the centre of mass, but never closer
  to the ground under it than ``GaitTuning.min_clearance`` of the ride height
  (a crest between the feet, a riser the body passes first). Feet that do not
  span a plane (spread less than ``GaitTuning.plane_min_spread`` of the
  footprint across their narrowest direction) fall back to the pairs below,
  and the height to the ground under the centre of mass.
- The thesis's rule (``realign_mid_step=False``, thesis §3.6.1-3.6.2): pitch
  comes only from front-hind pairs (same-side neighbours), roll only from
  left-right pairs (a limb and its opposite), measured between the feet's
  ground contacts (a stepping foot counts at its destination), each pair's
  angle measured in the body's yaw frame with its sign from body-frame
  coordinates, averaged with the pair's mean limb weight; a pair whose height
  difference is under ``realignment_threshold`` counts as level. Roll is
  measured with the pitch taken out, so feet out of step on a slope do not
  read as roll. No 45° cap, no rounding. The tilt eases toward that target
  only while all of the body's limbs are planted; the height eases toward
  ``ride_height`` above the ground under the centre of mass every tick.
- Either way the ease runs at rate ``realignment_speed / body weight``.
- Neither change may stretch a planted leg past ``stretch_limit`` of its reach:
  where it would, the change is shortened for that body.

Beyond the thesis (``Body.stable_lift``):

- Body realignment between steps (thesis §5.2): when the front of a body's
  lift-off queue is refused by the stability gate (Stepping writes the goal),
  the body is shifted on the ground plane so its centre of mass eases toward
  the centroid of the feet that will stay planted, less half the distance it
  travels over the coming swing; at rate ``realignment_speed / body weight``,
  at most ``GaitTuning.sway_speed`` times the body's walking speed (a walking
  crawl no faster over the ground than its intent asks:
  :func:`ecs_loco.systems.crawl.sway_within_pace`), and shortened with the tilt and height
  change so no planted leg is over-stretched. Only bodies that are a support
  group by themselves are shifted (not the sections of a chain).
- Body sway (:mod:`ecs_loco.systems.sway`): a walking or trotting quadruped
  not shifted by the gate leans across its way toward the feet that carry
  it, phase-locked to its stride, shortened with the tilt and height change
  like the shift above.
- ``LocomotionWorld.support_margin`` ``(B,)`` metres: the signed stability
  margin of each body's support group after this tick's steps (see
  :func:`ecs_loco.systems.support.support_groups`), measured by
  :func:`ecs_loco.systems.support.measure_support_margin` when first read
  after this tick (Gait marks it stale every tick).

While the compiled kernels run, a tick whose bodies all ride their feet over a
plane through them is computed in three compiled passes
(:mod:`ecs_loco.systems.gait_ride`), with the same bits; the code here is the
rule set, and runs every other tick.

The numbers are :class:`ecs_loco.systems.tuning.GaitTuning`.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.components import Body, Limb, Motion, TipConstraint, Transform, Weight
from ecs_loco.core.gait import (
    centre_of_mass,
    contact_weight,
    feet_plane,
    plane_tilt,
    settled_tilt,
    shortened_change,
    tilt_by_body,
)
from ecs_loco.core.reach import max_fraction_in_annulus
from ecs_loco.core.schedule import required_margin
from ecs_loco.core.vec import all_set, any_set, filled
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.crawl import crawling_rows, sway_within_pace
from ecs_loco.systems.gait_ride import ride_feet
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.support import body_gate_strength, group_com, move_fraction, support_groups
from ecs_loco.systems.sway import support_sway

__all__ = ["Gait"]


class Gait(LocomotionSystem):
    """Centre of mass, body tilt, body height, and the sway over the coming support, once a tick."""

    reads = (
        "Transform.position",
        "Transform.yaw",
        "Transform.pitch",
        "Transform.roll",
        "Transform.rotation",
        "TipConstraint.position",
        "TipConstraint.planted",
        "TipConstraint.destination",
        "TipConstraint.lift_off",
        "TipConstraint.progress",
        "Limb.root",
        "Limb.mid",
        "Limb.tip",
        "Weight.value",
        "Body.realignment_speed",
        "Body.realignment_threshold",
        "Body.ride_height",
        "Body.stretch_limit",
        "Body.realign_mid_step",
        "Body.movement_speed",
        "Body.sprint_multiplier",
        "Body.speed_gait",
        "Body.stability_margin",
        "Body.stable_lift",
        "Body.crawl",
        "MovementIntent.forward",
        "MovementIntent.strafe",
        "MovementIntent.turn",
        "MovementIntent.sprint",
        "Motion.velocity",
        "Motion.speed_scale",
        "LocomotionWorld.reach",
        "LocomotionWorld.min_reach",
        "LocomotionWorld.tuning.gait",
        "LocomotionWorld.tuning.gate",
        "LocomotionWorld.tuning.crawl",
        "LocomotionWorld.tuning.rhythm",
        "LocomotionWorld.tuning.world",
        "LocomotionWorld.tuning.sway",
        "Motion.rhythm",
        "Body.step_size",
        "Body.step_speed",
        "LocomotionWorld.tuning.stepping",
        "LocomotionWorld.shift_goal",
        "LocomotionWorld.support_groups",
        "LocomotionWorld.crawlers",
    )
    writes = (
        "Transform.position",
        "Transform.pitch",
        "Transform.roll",
        "Transform.rotation",
        "LocomotionWorld.com",
        "LocomotionWorld.shift_goal",
        "LocomotionWorld.support_margin",
        "LocomotionWorld.support_groups",
        "LocomotionWorld.crawlers",
        "LocomotionWorld.stride_plan (cache)",
    )

    def __init__(self, world: LocomotionWorld) -> None:
        super().__init__(world)
        self._members: tuple[int, np.ndarray, np.ndarray] | None = None
        self._ride_scratch = None  # the fused tick's working arrays (systems.gait_ride)

    def run(self, w: LocomotionWorld) -> None:
        w.support_margin_stale()
        if w.B == 0:
            return
        # The common tick (every body riding its feet, none shifted or swayed) in compiled passes, the same
        # bits; this numpy path is the rule set and runs every other tick.
        if ride_feet(self, w):
            w.support_margin_stale()
            return
        T, P = w.body[Transform], w.body[Body]
        pos, yaw = T.position, T.yaw
        w.com = self._centre_of_mass(w)

        # Ground contacts only: a foot in the air counts where it will land.
        anchors = w.anchors() if w.L else np.zeros((0, 3))
        # Sines of each body's angles once, gathered per pair (a spider has ten pairs).
        yaw_cs = (np.cos(yaw), np.sin(yaw))
        rides = P.realign_mid_step.copy()
        if any_set(rides) and w.L:
            plane, on_plane = self._feet_plane(w)
            on_plane &= rides
        else:
            plane, on_plane = np.zeros((w.B, 3)), np.zeros(w.B, bool)
        if all_set(on_plane):
            pitch_t, roll_t = plane_tilt(plane[:, 0], plane[:, 1], *yaw_cs)
        else:
            pitch_t = self._tilt(w, anchors, yaw_cs, w.pitch_pairs, "pitch")
            roll_t = self._tilt(w, anchors, yaw_cs, w.roll_pairs, "roll", (np.cos(pitch_t), np.sin(pitch_t)))
            if any_set(on_plane):
                pitch_p, roll_p = plane_tilt(plane[:, 0], plane[:, 1], *yaw_cs)
                pitch_t = np.where(on_plane, pitch_p, pitch_t)
                roll_t = np.where(on_plane, roll_p, roll_t)
        tc = w.limb[TipConstraint]
        lb = w.limb_body
        alpha = 1.0 - np.exp(-w.dt * P.realignment_speed / w.body_weight())
        pitch1, roll1 = settled_tilt(tc.planted, lb, rides, alpha, T.pitch, pitch_t, T.roll, roll_t)

        # Ride height above the plane under the centre of mass (or above the ground there); riding its feet,
        # the body and each of its hips stay min_clearance of the ride height above the ground under them
        # (a crest between the feet, a riser ahead of the feet).
        # Cast from a ride height over the body, so a deck overhead is never taken for the ground under it.
        ground, hit = w.terrain.ground_at(w.com[:, 0], w.com[:, 2], below=pos[:, 1] + P.ride_height)
        goal = ground + P.ride_height
        if any_set(on_plane):
            level = plane[:, 2] + plane[:, 0] * (w.com[:, 0] - pos[:, 0]) + plane[:, 1] * (w.com[:, 2] - pos[:, 2])
            goal = np.where(on_plane, np.maximum(level + P.ride_height, self._floor(w, ground, hit)), goal)
            hit = hit | on_plane
        y1 = np.where(hit, pos[:, 1] + (goal - pos[:, 1]) * alpha, pos[:, 1])

        p1 = pos.copy()
        p1[:, 1] = y1
        goal = w.shift_goal
        shifted = np.isfinite(goal[:, 0]) if goal is not None and goal.shape == (w.B, 2) else None
        shift = self._shift(w, alpha)
        sway = support_sway(w, alpha, shifted)
        if sway is not None:
            shift = sway if shift is None else shift + sway
        if shift is not None:
            p1[:, 0] += shift[:, 0]
            p1[:, 2] += shift[:, 1]
        R1 = w.poses.rotation(yaw, pitch1, roll1)
        t = np.zeros(0)
        if w.L:
            R0 = w.poses.rotation(yaw, T.pitch, T.roll)
            r_min, r_max = w.reach_band(P.stretch_limit[lb])
            t = max_fraction_in_annulus(w.poses.hips(pos, R0), w.poses.hips(p1, R1), anchors, r_min, r_max)
        # A change not shortened lands exactly on its target values (and on the
        # rotation and hips already computed for them).
        scale, whole, T.pitch[:], T.roll[:], pos[:, 1] = shortened_change(t, lb, T.pitch, pitch1, T.roll, roll1,
                                                                          pos[:, 1], y1)
        T.rotation[:] = R1 if all_set(whole) else w.poses.rotation(yaw, T.pitch, T.roll)
        if shift is not None:
            moved = np.where(whole[:, None], shift, shift * scale[:, None])
            pos[:, 0] = np.where(whole, p1[:, 0], pos[:, 0] + moved[:, 0])
            pos[:, 2] = np.where(whole, p1[:, 2], pos[:, 2] + moved[:, 1])
            # The body part of the centre of mass moved with it (the legs follow in IK).
            share = w.body[Weight].value / np.maximum(
                w.body[Weight].value + np.bincount(lb, weights=w.limb[Weight].value, minlength=w.B), 1e-12
            )
            w.com[:, 0] += moved[:, 0] * share
            w.com[:, 2] += moved[:, 1] * share
        w.support_margin_stale()

    @staticmethod
    def _shift(w, alpha: np.ndarray) -> np.ndarray | None:
        """``(B, 2)`` ground-plane shift of bodies swayed over their coming support, or None.

        Stepping leaves ``w.shift_goal`` ``(B, 2)``: where the centre of mass
        should be for the next limb of the queue to lift (NaN for bodies with
        nothing to do). The shift eases toward it, at most the body's walking
        speed, and is shortened where it would take the centre of mass below
        half the required margin of the feet planted now (unless it raises
        that margin): the margin is concave along the shift, so interpolating
        between its ends is safe.
        """
        goal = w.shift_goal
        w.shift_goal = None  # this tick's request only
        if goal is None or goal.shape != (w.B, 2):
            return None
        active = np.isfinite(goal[:, 0])
        if not any_set(active):
            return None
        P, M = w.body[Body], w.body[Motion]
        rows = np.flatnonzero(active)
        delta = goal[rows] - w.com[rows][:, [0, 2]]
        # Never back against this tick's motion: holding the body back is Movement's
        # business (it stops a body whose queue front the gate refused, and then the
        # shift may go back), and a shift that undid every move would stall the legs.
        v = M.velocity[rows][:, [0, 2]] * M.speed_scale[rows][:, None]
        vv = np.maximum((v * v).sum(1), 1e-12)
        back = np.minimum((delta * v).sum(1), 0.0) / vv
        # A crawl leans back over its hind feet before a fore leg lifts while it walks on
        # (Movement slows it; its feet land ahead at its pace, so the legs do not stall).
        crawls = crawling_rows(w, rows)
        back = np.where(crawls, 0.0, back)
        delta = delta - back[:, None] * v
        step = delta * alpha[rows, None]
        n = np.hypot(step[:, 0], step[:, 1])
        cap = w.tuning.gait.sway_speed * P.movement_speed[rows] / w.body_weight()[rows] * w.dt
        step *= np.minimum(1.0, cap / np.maximum(n, 1e-12))[:, None]
        step = sway_within_pace(w, rows, crawls, v, step)
        groups = support_groups(w)
        g = groups.body_group[rows]
        root = groups.root[g]
        strength = body_gate_strength(w, root)
        need = 0.5 * required_margin(strength, P.stability_margin[root], groups.footprint[g])
        com = group_com(w, groups)[g][:, [0, 2]]
        planted = w.limb[TipConstraint].planted
        t, _m0, _m1, _exact = move_fraction(w, groups, g, planted, com, com + step, need)
        out = np.zeros((w.B, 2))
        out[rows] = step * t[:, None]
        return out

    @staticmethod
    def _floor(w, ground: np.ndarray, hit: np.ndarray) -> np.ndarray:
        """``(B,)`` lowest height of each body's origin that keeps it and its hips clear of the ground.

        ``ground``, ``hit`` ``(B,)``: the walkable ground under the centres of mass. Clear means
        ``GaitTuning.min_clearance`` of the ride height above the ground under each, a hip counting as if
        it were the origin (its offset from the origin kept); -inf where nothing is under them.
        """
        P = w.body[Body]
        pos = w.body[Transform].position
        clear = w.tuning.gait.min_clearance * P.ride_height
        floor = np.where(hit, ground + clear, -np.inf)
        if w.L:
            lb = w.limb_body
            hips = w.poses.hips()
            g, on = w.terrain.ground_at(hips[:, 0], hips[:, 2], below=hips[:, 1] + w.reach)
            need = np.where(on, g + clear[lb] + (pos[lb, 1] - hips[:, 1]), -np.inf)
            np.maximum.at(floor, lb, need)
        return floor

    def _feet_plane(self, w) -> tuple[np.ndarray, np.ndarray]:
        """``(coef (B, 3), ok (B,))``: each body's plane through its feet (see :func:`ecs_loco.core.gait.fit_plane`).

        The plane's height ``coef[:, 2]`` is measured above the body's position.
        """
        body, limb = self._plane_members(w)
        tc = w.limb[TipConstraint]
        g = w.tuning.gait
        weight = w.limb_weight() * contact_weight(tc.planted, tc.progress, self._air_share(w))
        return feet_plane(tc.planted, tc.position, tc.lift_off, tc.destination, tc.progress, weight, limb, body,
                          w.body[Transform].position, g.plane_min_spread * w.footprint)

    @staticmethod
    def _air_share(w) -> np.ndarray:
        """``(L,)`` each foot's weight at mid-swing: ``GaitTuning.pair_air_share`` where a fore and hind foot of
        one side may swing together (a walking or trotting quadruped), else ``air_share``."""
        g = w.tuning.gait
        share = filled(w.L, g.air_share)
        groups = support_groups(w)
        if groups.has_quad and w.tuning.rhythm.enabled:
            lb = w.limb_body
            pair = groups.quad[groups.body_group[lb]] & w.body[Body].speed_gait[lb]
            share[pair] = g.pair_air_share
        return share

    def _plane_members(self, w) -> tuple[np.ndarray, np.ndarray]:
        """``(body, limb)`` rows ``(M,)``: every body's own limbs and those its limb pairs reach (once each)."""
        if self._members is None or self._members[0] != w.generation:
            rows = [np.column_stack([w.limb_body, np.arange(w.L)])]
            for pairs in (w.pitch_pairs, w.roll_pairs):
                if len(pairs):
                    rows += [pairs[:, [2, 0]], pairs[:, [2, 1]]]
            members = np.unique(np.concatenate(rows).astype(np.int64), axis=0)
            self._members = (w.generation, members[:, 0].copy(), members[:, 1].copy())
        return self._members[1], self._members[2]

    @staticmethod
    def _centre_of_mass(w) -> np.ndarray:
        limb = w.limb[Limb]
        return centre_of_mass(limb.root, limb.mid, limb.tip, w.limb[Weight].value, w.limb_body, w.body[Weight].value,
                              w.body[Transform].position)

    @staticmethod
    def _tilt(w, anchors: np.ndarray, yaw_cs, pairs: np.ndarray, axis: str, pitch_cs=None) -> np.ndarray:
        """Weighted mean pair angle per body; 0 for bodies with no informative pair.

        ``yaw_cs``, ``pitch_cs``: ``(cos, sin)`` of each body's yaw and (for roll) target pitch.
        """
        if len(pairs) == 0:
            return np.zeros(w.B)
        # (A centipede section's pairs reach into the next section, whose feet may be mid-step.)
        return tilt_by_body(anchors, pairs, yaw_cs[0], yaw_cs[1], axis, w.body[Body].realignment_threshold,
                            w.limb[Weight].value, w.tuning.gait.min_spread, pitch_cs)

