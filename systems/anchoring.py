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
(:func:`ecs_loco.core.turning.stagger_fade`): turning or strafing it would only push one side's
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

The placement and cast (:func:`ecs_loco.core.anchor.place_targets`) and the
score (:func:`ecs_loco.core.anchor.score_targets`) are one batched kernel each;
on a bare heightfield each runs as one compiled pass. Targets with no foothold
move in toward the hip (:func:`ecs_loco.core.anchor.nearer_footholds`) and are
scored where they end up, in one more kernel (:func:`ecs_loco.core.anchor.settle_missed`,
also one compiled pass on a bare heightfield).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, Target, Transform
from ecs_loco.core import jit
from ecs_loco.core.anchor import PlaceKnobs, place_targets, score_targets, settle_missed
from ecs_loco.core.vec import any_set
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.stepping.rhythm import lift_schedule
from ecs_loco.systems.support import support_groups
from ecs_loco.systems.turning import turn_geometry

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

#: Anchoring's compiled placement, score and missed-foothold settling: the three kernels' twins, which take the
#: ticks on a bare heightfield.
PASS = jit.register_pass("anchor", "Anchoring: targets placed, cast, settled and scored on a bare heightfield",
                         twins=(place_targets, score_targets, settle_missed))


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

    def __init__(self, world) -> None:
        super().__init__(world)
        self._knob_key: tuple | None = None
        self._knob_value: PlaceKnobs | None = None

    def run(self, w: LocomotionWorld) -> None:
        if w.L == 0:
            return
        T, P, M = w.body[Transform], w.body[Body], w.body[Motion]
        tg = w.limb[Target]
        v = M.velocity
        # The few sines, cosines and lengths of the pass, from numpy (compiled code leaves them alone).
        cy, sy, speed = np.cos(T.yaw), np.sin(T.yaw), np.hypot(v[:, 0], v[:, 2])
        geo = turn_geometry(w)
        hips = w.poses.hips()
        L = w.L
        new, hit, normal_y = np.empty((L, 3)), np.empty(L, bool), np.empty(L)
        every = w.tuning.anchoring.edge_every
        terms = w.tuning.foothold_score.terms(w.tuning.footing.max_slope_deg)
        start = int(w.tick % every)
        # Placed, led, cast and, where every target found its foothold, written and scored in one pass
        # (core.anchor.place_targets: compiled on a bare heightfield).
        *_, missed = place_targets(
            w.terrain, T.position, cy, sy, speed, v, M.speed_scale, M.yaw_rate, P.movement_speed, w.body_weight(),
            w.body[MovementIntent].sprint, P.sprint_multiplier, P.step_size, w.limb_body, tg.rest_offset,
            tg.displacement, tg.position[:, 1], hips, w.reach, geo.radius, geo.duration, geo.max_lead,
            rhythm_stagger_fade(w), self._knobs(w), new, hit, normal_y, tg.position, tg.grounded, tg.edge, tg.score,
            start, every, terms)
        if missed:
            # Targets with no foothold move in toward the hip and are scored where they end up (compiled too).
            settle_missed(w.terrain, hips, w.reach, new, hit, normal_y, tg.position, tg.grounded, tg.edge, tg.score,
                          start, every, w.tuning.anchoring.fallback_samples, w.tuning.footing.max_slope_deg, terms)

    def _knobs(self, w) -> PlaceKnobs:
        """The pass's :class:`PlaceKnobs`, made again only when the tuning records change."""
        key = (w.tuning.anchoring, w.tuning.footing)
        if self._knob_key is None or self._knob_key[0] is not key[0] or self._knob_key[1] is not key[1]:
            a = key[0]
            self._knob_key, self._knob_value = key, PlaceKnobs(a.lead_stretch, a.turn_lead, a.stagger_ahead,
                                                               key[1].max_slope_deg)
        return self._knob_value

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
