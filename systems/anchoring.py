"""Anchoring: keep each limb's target under the body, on walkable ground (thesis §3.1.1).

A target sits at its rest offset plus its gait-pattern displacement, turned by
the body's heading only (so tilting the body never drags targets about), led
by up to half a step size in the direction of travel (in proportion to speed,
and no farther than keeps it within ``lead_stretch`` of the leg's reach), and
is cast straight down onto the walkable ground there. Where no foothold is found
(off the terrain's edge, a face steeper than ``FootingTuning.max_slope_deg``, ground
beyond the leg's reach below or above the hip) the target keeps its last position and is
marked not grounded, so the leg keeps its last foothold instead of reaching
into nothing.

While the body turns, the lead includes the turn: the target is also turned
about the body's origin (the pivot Movement turns it about) ahead by an angle,
:func:`ecs_loco.systems.turning.landing_lead` times the turn's share of the
target's motion (:func:`ecs_loco.systems.turning.turn_share`: 1 turning in
place at any rate), so its range about the pivot is centred on its rest and as
narrow as the rate allows, and the closely set legs of a spider, whose
neighbours step in anti-phase, never reach into each other's room. Walking
and turning at once, the two leads add up, capped at ``turn_lead`` of a step.
The gait pattern's fore-aft stagger, which phases a walk's steps, fades out
once less than ``stagger_ahead`` of a foot's motion is straight ahead
(:func:`stagger_fade`): turning or strafing it would only push one side's
neighbouring feet together. A quadruped walking to the stride rhythm keeps
only ``rhythm_stagger`` of it (:func:`rhythm_stagger_fade`): the rhythm
phases its steps, and the stagger (up to most of a step between the two hind
feet) would stretch one leg to its trigger before its turn came.

Each target's foothold score (``Target.score``, ``core.foothold_score``) is
written too: the slope and reach terms every tick from the query that
anchors it, the edge-and-hole term (a ring of ground queries) refreshed for
one limb in ``edge_every`` each tick, in turn. Numbers: ``w.tuning.anchoring``
(:class:`ecs_loco.systems.tuning.AnchoringTuning`), ``w.tuning.footing`` and
``w.tuning.foothold_score``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, Target, Transform
from ecs_loco.core import turning
from ecs_loco.core.foothold_score import (
    edge_term,
    foothold_product,
    score_footholds,
)
from ecs_loco.core.footing import (
    fade_stagger,
    foothold,
    foothold_with_normal,
    led_targets,
    rest_targets,
    walk_leads,
)
from ecs_loco.core.vec import any_set, where_rows
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.stepping.rhythm import lift_schedule
from ecs_loco.systems.support import support_groups
from ecs_loco.systems.turning import turn_geometry, turn_lead_angle

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

#: A body whose sideways ground speed is at most this fraction of its speed moves straight ahead
#: (a round-off guard, not a behaviour knob).
SIDEWAYS_EPS = 1e-6


class Anchoring(LocomotionSystem):
    reads = (
        "Transform.position",
        "Transform.yaw",
        "Transform.rotation (hips)",
        "Target.rest_offset",
        "Target.displacement",
        "Motion.velocity",
        "Motion.speed_scale",
        "Motion.yaw_rate",
        "MovementIntent.sprint",
        "Body.step_size",
        "Body.step_speed (turn geometry)",
        "Body.movement_speed",
        "Body.sprint_multiplier",
        "Weight.value (bodies and limbs)",
        "LocomotionWorld.reach",
        "LocomotionWorld.tick (whose edge term is refreshed)",
        "LocomotionWorld.tuning.anchoring",
        "LocomotionWorld.tuning.footing",
        "LocomotionWorld.tuning.foothold_score",
        "LocomotionWorld.tuning.turning",
        "LocomotionWorld.tuning.world",
        "Body.speed_gait/stable_lift/crawl (who walks to the rhythm)",
        "Motion.rhythm",
        "MovementIntent.forward/strafe/turn",
        "LocomotionWorld.support_groups",
        "LocomotionWorld.crawlers",
        "LocomotionWorld.tuning.rhythm",
        "LocomotionWorld.tuning.crawl",
        "LocomotionWorld.tuning.gate",
        "LocomotionWorld.tuning.stepping",
    )
    writes = ("Target.position", "Target.grounded", "Target.score", "Target.edge",
              "LocomotionWorld.turn_geometry (cache)", "LocomotionWorld.stride_plan (cache)")

    def run(self, w: LocomotionWorld) -> None:
        if w.L == 0:
            return
        T, P = w.body[Transform], w.body[Body]
        tg = w.limb[Target]
        lb = w.limb_body
        cy, sy = np.cos(T.yaw), np.sin(T.yaw)
        # Lead the targets by half a step in the direction of travel, in
        # proportion to speed, so a planted foot's range (from landing ahead
        # to a step size behind) is centred on its rest position.
        M = w.body[Motion]
        lead = walk_leads(M.velocity, M.speed_scale, P.movement_speed, w.body_weight(),
                          w.body[MovementIntent].sprint, P.sprint_multiplier, P.step_size, lb)
        hips = w.hips()
        knobs = w.tuning.anchoring
        max_slope = w.tuning.footing.max_slope_deg
        base = rest_targets(T.position, cy, sy, lb, tg.rest_offset, tg.displacement, tg.position[:, 1])
        turns = any_set(M.yaw_rate != 0.0)
        fade = _rhythm_fade(w, stagger_fade(w, cy, sy))
        if fade is not None:
            # The gait pattern's fore-aft stagger phases the steps of a walk ahead; turning or
            # strafing it only pushes neighbouring feet together on one side of the body.
            fade_stagger(base, fade, cy, sy, lb, tg.displacement)
        if turns:
            lead = self._turn_lead(w, base, lead)
        # No further than keeps the target in easy reach of the hip (long steps on short legs).
        x, z = led_targets(base, lead, hips, knobs.lead_stretch * w.reach)
        # Cast from a leg's reach over the hip (no foot stands higher), not from the sky: a bridge or a
        # ceiling overhead is no foothold.
        y, hit, normal_y = foothold_with_normal(w.terrain, x, z, max_slope_deg=max_slope, below=hips[:, 1] + w.reach)
        # Ground farther below (or above) the hip than the leg reaches is no foothold.
        hip_y = hips[:, 1]
        hit &= np.abs(hip_y - y) < w.reach
        fallback = ~hit
        if any_set(fallback):
            x, y, z, hit = self._nearer_foothold(w, hips, x, y, z, hit)
        tg.grounded[:] = hit
        new = np.empty((w.L, 3))
        new[:, 0], new[:, 1], new[:, 2] = x, y, z
        tg.position[:] = where_rows(hit, new, tg.position)
        self._score(w, tg, hips, normal_y, fallback)

    @staticmethod
    def _turn_lead(w, base, lead):
        """Leads ``(L, 3)`` with the turn added: targets turned ahead about the body origin (see the module doc).

        The turn's part of the lead is :func:`ecs_loco.systems.turning.turn_share` times
        :func:`ecs_loco.systems.turning.landing_lead` of angle about the pivot (:func:`turn_lead_angle`).
        """
        T, P = w.body[Transform], w.body[Body]
        return turning.turn_lead(base, T.position, w.limb_body, lead, turn_lead_angle(w), P.step_size,
                                   w.tuning.anchoring.turn_lead)

    @staticmethod
    def _score(w, tg, hips, normal_y, fallback) -> None:
        """Write ``Target.score`` (and refresh ``Target.edge`` for this tick's share of limbs)."""
        every = w.tuning.anchoring.edge_every
        terms = w.tuning.foothold_score.terms(w.tuning.footing.max_slope_deg)
        rows = np.arange(w.tick % every, w.L, every)
        p = tg.position
        tg.edge[rows] = edge_term(w.terrain, p[rows, 0], p[rows, 2], p[rows, 1], w.reach[rows], terms=terms)
        score = foothold_product(normal_y, p, hips, w.reach, tg.edge, terms=terms)
        if any_set(fallback):
            # Targets moved in toward the hip (or kept) were not where the normal was read: score them afresh.
            r = np.flatnonzero(fallback)
            score[r], _, _ = score_footholds(w.terrain, p[r, 0], p[r, 2], hips[r], w.reach[r], terms=terms)
        tg.score[:] = np.where(tg.grounded, score, 0.0)

    @staticmethod
    def _nearer_foothold(w, hips, x, y, z, hit):
        """Targets with no foothold move to the farthest foothold on the way in toward their hip.

        A leg at a cliff edge or a hole then still has somewhere to step on the
        near side (so a creature can walk along an edge instead of standing on
        a leg it may not lift); where even that fails, the target stays put.
        One batched query over the missing rows times ``fallback_samples`` points.
        """
        rows = np.flatnonzero(~hit)
        samples = w.tuning.anchoring.fallback_samples
        t = np.linspace(1.0, 0.0, samples + 1)[1:][None, :]
        hx, hz = hips[rows, 0:1], hips[rows, 2:3]
        cx = hx + (x[rows, None] - hx) * t
        cz = hz + (z[rows, None] - hz) * t
        cy, ok = foothold(w.terrain, cx, cz, max_slope_deg=w.tuning.footing.max_slope_deg,
                          below=(hips[rows, 1] + w.reach[rows])[:, None])
        ok &= np.abs(hips[rows, 1:2] - cy) < w.reach[rows, None]
        first = np.argmax(ok, axis=1)
        found = ok[np.arange(len(rows)), first]
        r, k = rows[found], first[found]
        x, y, z, hit = x.copy(), y.copy(), z.copy(), hit.copy()
        x[r], y[r], z[r] = cx[found, k], cy[found, k], cz[found, k]
        hit[r] = True
        return x, y, z, hit


def rhythm_stagger_fade(w: LocomotionWorld) -> np.ndarray | None:
    """``(L,)`` fraction of each limb's gait-pattern displacement to take away for the stride rhythm, or None.

    ``1 - AnchoringTuning.rhythm_stagger`` for the limbs of four-legged single
    bodies that walk to the stride rhythm now
    (:func:`ecs_loco.systems.stepping.rhythm.lift_schedule`: ``Body.speed_gait``,
    asked to move, not crawling, not turning hard, more forward than
    sideways), 0 for every other limb; None where there are none. The rhythm
    sets when each of their legs lifts; the thesis's stagger, which phases
    a reactive gait, would put one hind foot's target most of a step behind
    the other's, and that leg, stretched to its trigger half a stride early,
    would step again in its own window.
    """
    if w.L == 0 or not support_groups(w).has_quad:
        return None
    keep = w.tuning.anchoring.rhythm_stagger
    if keep >= 1.0:
        return None
    sched = lift_schedule(w)
    if sched is None:
        return None
    groups = support_groups(w)
    on = sched.active & groups.quad[groups.body_group[w.limb_body]]
    if not any_set(on):
        return None
    return np.where(on, 1.0 - keep, 0.0)


def _rhythm_fade(w: LocomotionWorld, fade: np.ndarray | None) -> np.ndarray | None:
    """The larger of ``fade`` ``(L,)`` (or None) and :func:`rhythm_stagger_fade`, per limb; None if both are."""
    rhythm = rhythm_stagger_fade(w)
    if rhythm is None:
        return fade
    return rhythm if fade is None else np.maximum(fade, rhythm)


def stagger_fade(w: LocomotionWorld, cos_yaw: np.ndarray | None = None,
                 sin_yaw: np.ndarray | None = None) -> np.ndarray | None:
    """``(L,)`` fraction of each limb's gait-pattern displacement to take away, or None where none is.

    From the share of the foot's motion that is straight ahead of its body
    (the ground speed ahead over the ground speed plus the foot's speed about
    the pivot at its rest radius, as Movement asks them: before its slow-down,
    so a body held back for a tick keeps its stagger): 0 while that share is at
    least ``w.tuning.anchoring.stagger_ahead``, rising linearly to 1 where it is 0 (turning in place
    or strafing). Only bodies that turn or move sideways at all are touched
    (0 elsewhere, so a walk straight ahead is unchanged to the bit). ``cos_yaw``, ``sin_yaw``
    ``(B,)``: the cosines and sines of the bodies' yaws where the caller has them (else computed).
    """
    M, T = w.body[Motion], w.body[Transform]
    v = M.velocity
    cy = np.cos(T.yaw) if cos_yaw is None else cos_yaw
    sy = np.sin(T.yaw) if sin_yaw is None else sin_yaw
    ahead = sy * v[:, 0] + cy * v[:, 2]
    side = cy * v[:, 0] - sy * v[:, 2]
    speed = np.hypot(v[:, 0], v[:, 2])
    touched = (M.yaw_rate != 0.0) | (np.abs(side) > SIDEWAYS_EPS * speed + 1e-12)
    if not any_set(touched):
        return None
    # Of the motion asked for (a body held back for a tick keeps its stagger). Whole while at least
    # stagger_ahead of the motion is ahead (a walk turning gently keeps its wave), fading to none
    # turning in place or strafing.
    fade, some = turning.stagger_fade(M.yaw_rate, ahead, speed, touched, w.limb_body, turn_geometry(w).radius,
                                      w.tuning.anchoring.stagger_ahead)
    return fade if some else None
