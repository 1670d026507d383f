"""Stepping: when a leg lifts, where it goes, and how (thesis §3.1 and §3.2).

One processor, :class:`Stepping`, in four parts, each around one kernel:

- :mod:`~ecs_loco.systems.stepping.trigger`: when a planted leg wants to
  lift (:func:`ecs_loco.core.trigger.step_trigger`, and the turn trigger),
  and which of two linked legs goes first. A limb lifts only while its
  opposite limb and its same-side neighbours are planted, and none of them
  starts a step this same tick with a better claim (an over-stretched leg
  first, then the one farther from its target; ties go to the lower row).
  Its target must be on walkable ground and traversable.
- :mod:`~ecs_loco.systems.stepping.landing`: where it lands, fixed at
  lift-off (the predicted target, pulled within reach, on a foothold; with
  adaptive steps the best foothold nearby).
- :mod:`~ecs_loco.systems.stepping.clearance`: the step foreseen against the
  creature's other legs (their bones as capsules); one that would meet them
  is moved aside, swung higher, shortened, or waits.
- :mod:`~ecs_loco.systems.stepping.gate`: the lift-off queue and the
  stability gate (``Body.stable_lift``), which hold a lift back until the feet
  left down carry the body.
- :mod:`~ecs_loco.systems.stepping.swing`: how long the step lasts and the
  arc it travels, and the fall of a foot left in the air.

The stride rhythm (:mod:`~ecs_loco.systems.stepping.rhythm`) biases the
trigger so the legs of a walking body lift in a gait's order. The quadruped crawl (``Body.crawl``) adds its rules at each of these points:
:mod:`ecs_loco.systems.crawl`. The numbers are
:class:`ecs_loco.systems.tuning.StepTuning`,
:class:`~ecs_loco.systems.tuning.AdaptiveStepTuning`,
:class:`~ecs_loco.systems.tuning.GateTuning`,
:class:`~ecs_loco.systems.tuning.ClearanceTuning` and
:class:`~ecs_loco.systems.tuning.CrawlTuning`.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.components import Body, Target, TipConstraint
from ecs_loco.core.trigger import step_trigger
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.crawl import count_standing, crawl_duration, crawl_sway, crawl_turns, crawl_want
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.stepping.clearance import LegClearance
from ecs_loco.systems.stepping.gate import lift_queue
from ecs_loco.systems.stepping.landing import landings
from ecs_loco.systems.stepping.rhythm import rhythm_trigger
from ecs_loco.systems.stepping.swing import advance, drop_unsupported, lift, step_duration
from ecs_loco.systems.stepping.touch import TouchTrigger
from ecs_loco.systems.stepping.trigger import free_of_links, turn_trigger

__all__ = ["Stepping"]


class Stepping(LocomotionSystem):
    """Lifts, aims and swings every limb's tip (``TipConstraint``) once a tick."""

    reads = (
        "Target.position",
        "Target.grounded",
        "Target.traversable",
        "TipConstraint.position",
        "TipConstraint.planted",
        "TipConstraint.progress",
        "TipConstraint.duration",
        "TipConstraint.lift_off",
        "TipConstraint.destination",
        "TipConstraint.arc_height",
        "TipConstraint.arc_lean",
        "TipConstraint.waiting",
        "TipConstraint.held",
        "TipConstraint.blocking",
        "Body.step_size",
        "Body.step_height",
        "Body.step_speed",
        "Body.sprint_multiplier",
        "Body.speed_gait",
        "Body.movement_speed",
        "Body.stretch_limit",
        "Body.adaptive_steps",
        "Body.stable_lift",
        "Body.stability_margin",
        "Body.crawl",
        "MovementIntent.sprint",
        "MovementIntent.forward",
        "MovementIntent.strafe",
        "MovementIntent.turn",
        "Motion.velocity",
        "Motion.speed_scale",
        "Motion.yaw_rate",
        "Motion.rhythm",
        "Transform.position",
        "Transform.rotation",
        "Transform.yaw",
        "Transform.pitch",
        "Transform.roll",
        "Weight.value",
        "LocomotionWorld.reach",
        "LocomotionWorld.min_reach",
        "LocomotionWorld.turn_geometry (cache)",
        "LocomotionWorld.tuning.stepping",
        "LocomotionWorld.tuning.adaptive_steps",
        "LocomotionWorld.tuning.gate",
        "LocomotionWorld.tuning.crawl",
        "LocomotionWorld.tuning.rhythm",
        "LocomotionWorld.tuning.clearance",
        "Body.ride_height",
        "Limb.hint",
        "LocomotionWorld.joints",
        "LocomotionWorld.use_fabrik",
        "LocomotionWorld.limits_on",
        "LocomotionWorld.tick",
        "LocomotionWorld.tuning.ik",
        "LocomotionWorld.tuning.footing",
        "LocomotionWorld.tuning.foothold_score",
        "LocomotionWorld.tuning.strafing",
        "LocomotionWorld.tuning.traversability",
        "LocomotionWorld.tuning.turning",
        "LocomotionWorld.tuning.world",
        "LocomotionWorld.com",
        "LocomotionWorld.shift_goal",
        "LocomotionWorld.support_dirty",
        "LocomotionWorld.support_groups",
        "LocomotionWorld.margin_bound",
        "LocomotionWorld.crawlers",
        "LocomotionWorld.touch",
    )
    writes = (
        "Motion.rhythm",
        "TipConstraint.position",
        "TipConstraint.planted",
        "TipConstraint.progress",
        "TipConstraint.duration",
        "TipConstraint.lift_off",
        "TipConstraint.destination",
        "TipConstraint.arc_height",
        "TipConstraint.arc_lean",
        "TipConstraint.waiting",
        "TipConstraint.held",
        "TipConstraint.blocking",
        "LocomotionWorld.lifted",
        "LocomotionWorld.landed",
        "LocomotionWorld.shift_goal",
        "LocomotionWorld.support_dirty",
        "LocomotionWorld.support_groups",
        "LocomotionWorld.margin_bound",
        "LocomotionWorld.crawlers",
        "LocomotionWorld.stride_plan (cache)",
        "LocomotionWorld.touch",
    )

    def __init__(self, world: LocomotionWorld) -> None:
        super().__init__(world)
        #: The world generation whose feet were last checked for standing in the air.
        self._support_checked: int | None = None
        self._clearance = LegClearance()
        self._touch = TouchTrigger()

    def run(self, w: LocomotionWorld) -> None:
        if w.L == 0:
            return
        tc, tg = w.limb[TipConstraint], w.limb[Target]
        P = w.body[Body]
        lb = w.limb_body
        tuning = w.tuning.stepping
        # Feet are only ever put in the air by set-up or a teleport (the ground is static and
        # steps land on it), so the check runs after a repack or when asked for, not every tick.
        if w.generation != self._support_checked or w.support_dirty:
            drop_unsupported(w)
            self._support_checked = w.generation
            w.support_dirty = False
        planted = tc.planted.copy()

        step_size = P.step_size[lb]
        hips = w.poses.hips()
        dist, stretch, trigger = step_trigger(tc.position, tg.position, hips, w.reach, w.min_reach, step_size,
                                              tuning.fold_trigger, tuning.reach_trigger)
        trigger, timed = rhythm_trigger(w, turn_trigger(w, trigger), dist, stretch, step_size)
        # Planted legs closing on each other: the one further behind its target steps first.
        self._clearance.refresh(w)
        asked = trigger
        trigger = self._touch(w, self._clearance.partners, planted, trigger, dist / np.maximum(step_size, 1e-9))
        # A leg stepping out of a closing pair (FABRIK legs only) goes as a due step: staying planted brings the
        # pair into each other, so the clearance holds it only from a step into another leg, as it holds a due one.
        closing = trigger & ~asked
        if tc.blocking.any():
            # A planted leg in the way of a strained one goes first when it steps (gate.lift_queue), while a
            # planted leg of its creature still waits.
            self._clearance.refresh(w)
            part = self._clearance.partners
            waits = planted & (tc.waiting > 0.0)
            tc.blocking &= planted & np.any((part >= 0) & waits[np.maximum(part, 0)], axis=1)
        crawl = crawl_turns(w, dist, step_size, trigger)
        ready = planted & tg.grounded & tg.traversable
        want = crawl_want(crawl, ready & trigger, ready)

        idx = free_of_links(w, want, planted)
        cand = np.zeros(w.L, bool)
        cand[idx] = True
        duration, dest, raise_by, lean = np.zeros(0), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
        if len(idx):
            b = lb[idx]
            duration = crawl_duration(w, crawl, b, step_duration(w, idx, b))
            duration, dest, ok = landings(w, crawl, idx, b, duration, hips)
            # A leg the rhythm has due goes in its window (rhythm_trigger): the clearance routes it, and holds
            # it only from a step into another leg while waiting costs its leg nothing.
            dest, ok, raise_by, lean = self._clearance.clear(w, idx, b, duration, dest, ok,
                                                             due=timed[idx] | tc.blocking[idx] | closing[idx])
            cand[idx[~ok]] = False
            idx, duration, dest, raise_by, lean = idx[ok], duration[ok], dest[ok], raise_by[ok], lean[ok]
        nominal = w.limb_weight() / P.step_speed[lb]
        start = lift_queue(w, crawl, cand, want, planted, dist, stretch, step_size, nominal, idx, duration, dest,
                           hips)
        if start.any():
            chosen = start[idx]
            lift(w, idx[chosen], duration[chosen], dest[chosen], raise_by[chosen], lean[chosen])
            tc.blocking[start] = False
        landed = advance(w)
        count_standing(w, crawl, landed)
        w.lifted = start
        w.landed = landed
        crawl_sway(w, crawl, nominal)
