"""Stepping: when a leg lifts, where it goes, and how (thesis §3.1 and §3.2).

A planted limb starts a step when all of these hold:

- its tip is farther than ``step_size`` from its target, or its target has
  left the leg's reach, or its hip has moved so far that the planted leg is
  stretched past ``REACH_TRIGGER`` of its reach or folded nearly shut (the
  thesis's reach clause was dead code);
- its target is on walkable ground and traversable;
- its opposite limb and its same-side neighbours are planted, and none of
  them starts a step this same tick with a better claim (an over-stretched
  leg first, then the one farther from its target; ties go to the lower
  row). The rule holds for every creature, built in code or set up automatically.

While the body turns, a foot also steps once it lags its target too far
about the pivot, and waits for a linked foot that lags farther
(:meth:`Stepping._turn_trigger`).

At lift-off the destination is fixed: where the target will be when the foot
lands (the body turned about its origin by its yaw rate over the step's
duration while it travels at its ground velocity; a turning foot's target
leads its rest by half the turn over a step, see ``ecs_loco.systems.anchoring``), pulled in toward where
the hip will be so the leg lands at most
``LANDING_STRETCH`` of its reach (a step that lands out of reach would have
to be taken again at once), and cast onto the ground. The tip then follows the arc
``lerp(lift_off, destination, s) + up·4h·s(1−s)`` and lands exactly on the
destination when ``s`` reaches 1; ``h`` is the step height, raised at lift-off
where the ground between the ends would cut through the arc (a riser, a crest).
The legs of a chain that mostly strafes (``ecs_loco.systems.anchoring.strafing_chains``)
land at least ``FOLD_CLEARANCE`` of the leg's span past folding under the hip
they have at lift-off and at most ``STRAFE_LANDING_STRETCH`` of their reach from
it: a trailing foot aimed near under the hip would otherwise be refused and
left to stretch, and a leading foot aimed at the stretch limit would step again
at once whenever the chain is held back during its swing.
A step lasts ``limb weight / step_speed`` seconds, divided by
``sprint_multiplier`` while sprinting: sprinting makes steps faster, never
slower (with ``Body.speed_gait`` the rate follows speed instead:
:meth:`Stepping._step_duration`). Steps advance by the fixed tick, so where a foot lands does not
depend on the frame rate.

A planted tip left in the air (a creature teleported above the ground) is let
go and falls straight onto the ground under it, whatever its links.

Beyond the thesis (issue 7):

- The lift-off queue (``Body.stable_lift``): a limb's claim adds the seconds it
  has waited (``TipConstraint.waiting``) in nominal step durations, under the
  over-stretched-first rule. The stability gate (:meth:`Stepping._stability_gate`)
  measures only the limbs about to lift: in claim order, the feet of the
  body's support group that stay planted must hold the centre of mass by the
  required margin now and at the end of the step; a refused limb holds back the
  lower claims of its group, becomes the group's queue front
  (``TipConstraint.held``: Movement holds the body, Gait sways it over the
  coming support) and lifts regardless after ``STARVE_STEPS`` nominal steps.
  Gated are support groups of at least ``ecs_loco.systems.gait.STATIC_MIN_LIMBS`` limbs,
  and single four-limbed bodies with ``Body.crawl`` (on by default), which crawl.
- The crawl (four-legged ``stable_lift`` and ``crawl`` bodies at walking speed,
  not turning hard nor mostly strafing; it gives way with the gate's strength):
  one leg in the air at a time in the order left hind, left fore, right hind,
  right fore, read with the direction of travel as forward
  (:mod:`ecs_loco.core.crawl`, :func:`ecs_loco.systems.crawl.travel_sequence`;
  :meth:`Stepping._early_trigger`), so at least three feet always carry the
  body; its swings last ``CRAWL_SWING`` of a step so the crawl keeps its
  intent's pace at a duty factor of 0.75 or more; the body sways toward the
  next step's support triangle during the preceding swing
  (:meth:`Stepping._sway`) and, while the next leg waits for the centre of
  mass to cross the diagonal of its support, walks on toward it
  (``ecs_loco.systems.crawl.crawl_walk_on``); its legs land with the lead of its pace,
  hind legs farther ahead (:meth:`Stepping._crawl_landing`); a waiting leg at
  the end of its reach lifts without waiting longer (``CRAWL_STUCK``).
- Speed gait (``Body.speed_gait``): :meth:`Stepping._step_duration`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecs_loco.components import (
    Body,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.core.arc import arc_point, clearing_lift, path_samples
from ecs_loco.core.crawl import lean_goal, next_in_sequence
from ecs_loco.core.foothold_score import score_footholds
from ecs_loco.core.footing import foothold, swept, swing_over_walls, turned
from ecs_loco.core.schedule import (
    gate_strength,
    queue_claim,
    queue_fronts,
    queue_held,
    required_margin,
    stays_after_claims,
)
from ecs_loco.core.support import support_margin
from ecs_loco.core.trigger import step_trigger
from ecs_loco.core.vec import clamp, distance
from ecs_loco.systems.anchoring import (
    landing_lead,
    strafing_chains,
    turn_geometry,
    turn_share,
)
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.crawl import crawl_pace, crawling, gated_share
from ecs_loco.systems.gait import (
    MarginBound,
    asked_speed,
    group_com,
    group_margin_floor,
    support_groups,
)
from ecs_loco.systems.traversability import inside_obstacle

#: A strafing chain's destination is kept this much more of the leg's span than FOLD_TRIGGER from folding under the hip.
FOLD_CLEARANCE = 0.05
#: A strafing chain's foot lands at most this stretched from the hip it has at lift-off (below REACH_TRIGGER).
STRAFE_LANDING_STRETCH = 0.88
#: A planted leg stretched past this fraction of its reach steps even if its target is near.
REACH_TRIGGER = 0.9
#: A planted leg folded to within this fraction of its span of its minimum reach steps.
FOLD_TRIGGER = 0.15
#: A planted tip this far above the ground under it (fraction of the leg's reach) falls onto it.
DROP_HEIGHT = 0.05
#: Added to the claim of an over-stretched leg, so it steps before legs that only trail their targets.
OVERSTRETCH_CLAIM = 1e3
#: Progress values at which a new step's arc is checked against the ground.
ARC_SAMPLES = 31
#: Clearance of a raised arc over the ground, as a fraction of the leg's reach.
ARC_CLEARANCE = 0.02
#: A step's destination is pulled in toward the (predicted) hip to land at most this stretched.
LANDING_STRETCH = 0.8
#: Adaptive steps: a step lasts this much longer per leg reach of height between its ends past RISE_FREE...
RISE_DURATION = 1.5
#: ...a height (fraction of the reach) that a step on an even slope travels anyway.
RISE_FREE = 0.15
#: Adaptive steps: clearance of a raised arc over the ground (a riser, the lip of a drop), fraction of reach.
SWING_CLEARANCE = 0.06
#: Adaptive steps: the clearance is tapered over this much progress at each end of the swing.
SWING_TAPER = 0.2
#: Adaptive steps: ground this fraction of ARC_CLEARANCE above the straight path already counts as in the way.
SWING_FLOOR = 0.25
#: Adaptive steps: a predicted destination scoring below this looks for a better foothold nearby.
GOOD_FOOTHOLD = 0.5
#: Adaptive steps: rings of candidate footholds around the predicted one, in step sizes.
CANDIDATE_RINGS = (0.25, 0.5)
#: Adaptive steps: candidates on each ring.
CANDIDATES_PER_RING = 6
#: Adaptive steps: a candidate's score is lowered by this per step size it lies from the predicted destination.
CANDIDATE_DISTANCE_COST = 0.3
#: Adaptive steps: a candidate at most this fraction of the predicted destination's distance from the body centre is refused.
CANDIDATE_MIN_SPREAD = 0.8
#: A limb the stability gate has held this many nominal step durations lifts anyway (no deadlock).
STARVE_STEPS = 4.0
#: A sway aims this many times the required margin clear, so easing toward it gets there.
SWAY_SLACK = 1.6
#: A turning foot steps once it lags its target's angle about the pivot by the target's lead plus
#: this fraction of the angle to its nearest neighbour (see Stepping._turn_trigger)...
TURN_TRIGGER_SPACING = 0.1
#: ...where the turn is at least this share of the foot's motion.
TURN_TRIGGER_SHARE = 0.5
#: In a crawl the leg whose turn it is wants to step once this fraction of ``step_size`` from its target.
CRAWL_STEP = 0.3
#: In a crawl a hind leg lands this fraction of ``step_size`` farther ahead than its target's lead.
CRAWL_HIND_LEAD = 0.3
#: A crawling leg's swing lasts this share of the step duration it would have outside the crawl:
#: one leg at a time, a crawl must swing faster to keep its intent's pace (at 1.0 the quadrupeds
#: made 0.53-0.80 of the commanded distance; at 0.5, 0.86-0.91).
CRAWL_SWING = 0.5
#: A crawling leg planted this close to its stretch limit (share of it) lifts without waiting for the gate:
#: its body cannot move on to bring the centre of mass over its support, so waiting only burns the
#: starve time (the crab on the 20° slope lost a second a cycle: 0.53 of the commanded distance).
CRAWL_STUCK = 0.99
#: A standing crawling leg's progress counts on (1 plus the seconds since it landed) up to this.
CRAWL_PROGRESS_CAP = 1e3
#: Above walking speed the step rate grows as speed to this power (1: the thesis's sprint rate).
RATE_EXPONENT = 0.5


@dataclass(slots=True, eq=False)
class CrawlTurn:
    """This tick's turns in the crawling bodies (``n`` of them), from :meth:`Stepping._early_trigger`.

    ``group``, ``root`` ``(n,)`` support group and body row; ``seq`` ``(n, 4)``
    limb rows in crawl order; ``next`` ``(n,)`` the limb row whose turn it
    is; ``down`` ``(n,)`` all four feet planted; ``strength`` ``(n,)`` the
    gate's strength; ``allowed`` ``(L,)`` limbs that may start a step (every
    limb outside a crawl, and the next leg of a body with four feet down);
    ``early`` ``(L,)`` next legs far enough from their targets to want to go.
    """

    group: np.ndarray
    root: np.ndarray
    seq: np.ndarray
    next: np.ndarray
    down: np.ndarray
    strength: np.ndarray
    allowed: np.ndarray
    early: np.ndarray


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
    writes = ("TipConstraint.*", "LocomotionWorld.lifted", "LocomotionWorld.landed", "LocomotionWorld.shift_goal",
              "LocomotionWorld margin bounds (ecs_loco.systems.gait.MarginBound: the margins of the lifts let through)")

    def run(self, w) -> None:
        if w.L == 0:
            return
        tc, tg = w.limb[TipConstraint], w.limb[Target]
        P = w.body[Body]
        lb = w.limb_body
        # Feet are only ever put in the air by set-up or a teleport (the ground is static and
        # steps land on it), so the check runs after a repack or when asked for, not every tick.
        if w.generation != getattr(self, "_support_checked", None) or getattr(w, "support_dirty", False):
            self._drop_unsupported(w, tc)
            self._support_checked = w.generation
            w.support_dirty = False
        planted = tc.planted.copy()

        step_size = P.step_size[lb]
        hips = w.hips()
        dist, stretch, trigger = step_trigger(tc.position, tg.position, hips, w.reach, w.min_reach, step_size,
                                              FOLD_TRIGGER, REACH_TRIGGER)
        trigger = self._turn_trigger(w, tc, tg, trigger)
        crawl = self._early_trigger(w, dist, step_size, trigger)
        want = planted & tg.grounded & tg.traversable & trigger
        if crawl is not None:
            # A crawling body lifts only the leg whose turn it is, and only with all four feet down.
            want = (want | (planted & tg.grounded & tg.traversable & crawl.early)) & crawl.allowed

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
            duration = self._step_duration(w, idx, b)
            if crawl is not None:
                duration = self._crawl_duration(w, crawl, b, duration)
            adapt = P.adaptive_steps[b]
            hip, hip_now, predicted, dest, hit = self._landing(w, idx, b, duration, hips)
            if crawl is not None:
                predicted, dest, hit = self._crawl_landing(w, crawl, idx, b, duration, hip_now, predicted, dest, hit)
            if np.any(adapt):
                # A step up or down takes longer in proportion to the height it travels past
                # RISE_FREE (an even slope's steps keep their pace); the landing is then
                # predicted again for the longer step.
                rise = np.abs(dest[:, 1] - tc.position[idx, 1]) / w.reach[idx]
                longer = adapt & (rise > RISE_FREE)
                if np.any(longer):
                    duration = np.where(longer, duration * (1.0 + RISE_DURATION * (rise - RISE_FREE)), duration)
                    hip, hip_now, predicted, dest, hit = self._landing(w, idx, b, duration, hips)
                    if crawl is not None:
                        predicted, dest, hit = self._crawl_landing(w, crawl, idx, b, duration, hip_now, predicted,
                                                                   dest, hit)
                dest, hit = self._best_foothold(w, idx, b, adapt, predicted, dest, hit, hip, hip_now)
            # A destination the leg could not reach (a drop, a ledge), or that lies beyond an
            # untraversable obstacle, is no foothold: the limb stays planted.
            com = w.com[lb[idx]]
            near = w.min_reach[idx] + FOLD_TRIGGER * (w.reach[idx] - w.min_reach[idx])
            ok = hit
            for h in (hip, hip_now):
                landing = distance(dest, h)
                ok &= (landing <= P.stretch_limit[b] * w.reach[idx]) & (landing >= near)
            if w.terrain.can_block():
                trav = w.tuning.traversability
                ok &= ~w.terrain.segment_blocked(com, com + trav.trim * (dest - com)) & ~inside_obstacle(
                    w.terrain, dest, trav.foot_clearance
                )
                if np.any(adapt):
                    # A swing that would pass through a trunk or wall at any lift it may take is no step.
                    _, clear = swing_over_walls(w.terrain, tc.position[idx], dest, P.step_height[b],
                                                2.0 * w.chain_length[idx])
                    ok &= clear | ~adapt
            cand[idx[~ok]] = False
            idx, duration, dest = idx[ok], duration[ok], dest[ok]
        queued = P.stable_lift[lb]
        nominal = w.limb_weight() / P.step_speed[lb]
        claim = queue_claim(self._claim(dist / step_size, stretch), tc.waiting, nominal, queued)
        start = cand & ~self._outranked(w, cand, claim)
        w.shift_goal = None
        tc.held[:] = False
        if np.any(start & queued):
            stuck = None
            if crawl is not None:
                # A crawling leg held at the end of its reach stops its body (Movement may not
                # stretch it further), so no sway can bring the centre of mass over its support:
                # waiting would only burn the starve time, it lifts now.
                stuck = np.zeros(w.L, bool)
                feet = crawl.seq.ravel()
                hip_dist = distance(hips[feet], tc.position[feet])
                stuck[feet] = hip_dist >= CRAWL_STUCK * P.stretch_limit[lb[feet]] * w.reach[feet]
            start = self._stability_gate(w, start, planted, claim, idx, duration, dest, nominal, stuck)
        # Seconds each limb has wanted to step and been held (the queue's seniority).
        tc.waiting[:] = np.where(want & ~start, tc.waiting + w.dt, 0.0)
        if np.any(start):
            chosen = start[idx]
            idx, duration, dest = idx[chosen], duration[chosen], dest[chosen]
            tc.lift_off[idx] = tc.position[idx]
            tc.destination[idx] = dest
            tc.duration[idx] = duration
            tc.progress[idx] = 0.0
            tc.planted[idx] = False
            tc.arc_height[idx] = self._clearing_height(w, tc.position[idx], dest, P.step_height[lb[idx]], idx)

        moving = ~tc.planted
        landed = np.zeros(w.L, bool)
        if np.any(moving):
            idx = np.flatnonzero(moving)
            s = np.minimum(tc.progress[idx] + w.dt / tc.duration[idx], 1.0)
            tc.progress[idx] = s
            tc.position[idx] = arc_point(tc.lift_off[idx], tc.destination[idx], s, tc.arc_height[idx])
            done = s >= 1.0
            tc.planted[idx[done]] = True
            landed[idx[done]] = True
        if crawl is not None:
            # A crawling leg's progress keeps counting while it stands: whose turn comes next
            # is read from it (the leg that landed last has the least).
            feet = crawl.seq.ravel()
            stand = feet[tc.planted[feet] & ~landed[feet]]
            # In seconds, the same for every leg: counted in each leg's own step duration, legs
            # of unequal durations overtook each other and the turn flipped between two legs
            # every tick (a crab resuming its crawl after a turn then never lifted a leg again).
            tc.progress[stand] = np.minimum(np.maximum(tc.progress[stand], 1.0) + w.dt, CRAWL_PROGRESS_CAP)
        w.lifted = start
        w.landed = landed
        if crawl is not None:
            self._sway(w, crawl, nominal)

    @staticmethod
    def _turn_trigger(w, tc, tg, trigger) -> np.ndarray:
        """``trigger`` ``(L,)`` with the feet of turning bodies that lag too far, less those that must wait for a farther one.

        Turning in place, a planted foot falls behind about the pivot at the
        yaw rate; were it left until it trails its target by a step size, it
        would reach into its neighbour's room (a spider's legs stand about 30
        degrees apart). So where the turn is at least TURN_TRIGGER_SHARE of a
        foot's motion (:func:`ecs_loco.systems.anchoring.turn_share`), the foot is due
        once its angle about the body origin lags its target's by more than
        the target's lead (:func:`ecs_loco.systems.anchoring.landing_lead`) plus
        TURN_TRIGGER_SPACING of the angle to its nearest neighbour.

        A due foot that lags less than a due linked one (opposite or
        neighbour) kept down by a foot in the air waits for it: otherwise
        neighbours take turns past a foot that trails on until it reaches
        under them. The farthest behind never waits, so the queue cannot lock,
        and the legs fall into alternating sets, each foot's range about its
        rest the turn over about one step. Bodies that do not turn are left as
        they were.
        """
        M, T = w.body[Motion], w.body[Transform]
        if not np.any(M.yaw_rate != 0.0):
            return trigger
        # The outermost rest foot has the largest share: a body whose turn is not at least
        # half of it is not measured (a crowd walking and turning gently).
        geo = turn_geometry(w)
        tangential = np.abs(M.yaw_rate) * geo.body_radius
        if not np.any(tangential >= np.hypot(M.velocity[:, 0], M.velocity[:, 2])):
            return trigger
        share = turn_share(w)
        # Only the planted feet of bodies turning more than walking are measured (none in a crowd
        # walking and turning gently): the rest keep ``lag`` -inf and are never due.
        rows = np.flatnonzero((np.abs(share) >= TURN_TRIGGER_SHARE) & tc.planted)
        if len(rows) == 0:
            return trigger
        pivot = T.position[w.limb_body[rows]]
        p, q = tc.position[rows], tg.position[rows]
        foot = np.arctan2(p[:, 0] - pivot[:, 0], p[:, 2] - pivot[:, 2])
        target = np.arctan2(q[:, 0] - pivot[:, 0], q[:, 2] - pivot[:, 2])
        lag = np.full(w.L, -np.inf)
        lag[rows] = np.sign(share[rows]) * (np.mod(target - foot + np.pi, 2.0 * np.pi) - np.pi)
        limit = np.abs(share[rows]) * landing_lead(w)[rows] + TURN_TRIGGER_SPACING * geo.spacing[rows]
        due = np.zeros(w.L, bool)
        due[rows] = lag[rows] > limit
        out = trigger | due
        late = np.flatnonzero(due)
        nb = w.conflicts[late]
        valid = nb >= 0
        o = np.maximum(nb, 0)
        waits = np.zeros(w.L, bool)
        waits[late] = np.any(valid & ~tc.planted[o], axis=1)
        behind = valid & waits[o] & (lag[o] > lag[late, None])
        out[late[np.any(behind, axis=1)]] = False
        return out

    @staticmethod
    def _step_duration(w, idx: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Seconds ``(n,)`` the steps of limbs ``idx`` (bodies ``b``) starting now will last.

        Without ``Body.speed_gait`` (the thesis's rule): ``limb weight /
        step_speed``, divided by ``sprint_multiplier`` while sprinting. With it,
        the step follows the body's ground speed ``v`` (``Motion.velocity``)
        continuously instead of the sprint flag: divided by ``(v / v_walk) **
        RATE_EXPONENT`` (a square root; 1 for the sections of a chain, which are
        dragged after their leader) clipped to ``[1, sprint_multiplier]``,
        ``v_walk = movement_speed / body weight``. Up to walking speed steps keep their duration and the duty
        factor is high (a slow wave gait: the stance lasts as long as the body
        takes to cover a step); above it the step rate grows more slowly than
        the speed, so strides lengthen, the stance shortens relative to the
        swing and the duty factor falls toward 0.5 at a sprint (a trot for a
        quadruped, alternating tripods/tetrapods for six or eight legs), while
        the stability gate gives way to dynamic support
        (:func:`ecs_loco.core.schedule.gate_strength`). Opposite and neighbour
        links still never let all of a body's legs be in the air at once.
        """
        P = w.body[Body]
        sprint = w.body[MovementIntent].sprint[b]
        base = w.limb_weight()[idx] / P.step_speed[b]
        today = base / np.where(sprint, P.sprint_multiplier[b], 1.0)
        follows = P.speed_gait[b]
        if not np.any(follows):
            return np.maximum(today, w.dt)
        M = w.body[Motion]
        speed = np.hypot(M.velocity[b, 0], M.velocity[b, 2])
        walk = P.movement_speed[b] / w.body_weight()[b]
        ratio = np.where(walk > 0.0, speed / np.where(walk > 0.0, walk, 1.0), 0.0)
        # Step rate grows as the square root of speed above walking speed: strides lengthen
        # and the duty factor falls toward a trot or tripod as the body speeds up.
        # A chain's sections are dragged after their leader and cannot take longer strides
        # without falling behind it: they keep the step rate in proportion to speed.
        groups = support_groups(w)
        power = np.where(groups.single[groups.body_group[b]], RATE_EXPONENT, 1.0)
        rate = clamp(ratio**power, 1.0, P.sprint_multiplier[b])
        return np.maximum(np.where(follows, base / rate, today), w.dt)

    @staticmethod
    def _stability_gate(w, start, planted, claim, idx, duration, dest, nominal, stuck=None) -> np.ndarray:
        """``start`` ``(L,)`` less the lifts the feet left planted could not support, and those queued behind them.

        For each limb about to lift in a ``stable_lift`` body, the feet of its
        support group (see :func:`ecs_loco.systems.gait.support_groups`) that stay
        planted, without it and without every other limb lifting this tick or
        already in the air, must keep the group's centre of mass inside their
        polygon by :func:`ecs_loco.core.schedule.required_margin` both now and
        where the body will have carried it when the step lands (COM plus ground
        velocity times the step's duration; between the two it stays inside, the
        polygon being convex). Only these few candidate rows are measured.
        Leaving more feet down only grows the polygon, so every lift let through
        stays safe whichever of the others are refused. A refused limb holds back
        the lower claims of its group (a queue, not a free-for-all), and the
        front of each group's refused queue asks Gait to shift the body over the
        feet that will carry it (``w.shift_goal``). A limb held for
        ``STARVE_STEPS`` nominal step durations lifts regardless: a body that
        cannot be shifted far enough must still walk; so does a limb marked
        ``stuck`` ``(L,)`` (a crawling leg at the end of its reach).
        """
        P, M = w.body[Body], w.body[Motion]
        lb = w.limb_body
        tc = w.limb[TipConstraint]
        groups = support_groups(w)
        rows = np.flatnonzero(start & P.stable_lift[lb] & groups.static[groups.body_group[lb]])
        b = lb[rows]
        vel = M.velocity[b][:, [0, 2]] * gated_share(w, b)[:, None]
        speed = asked_speed(w, b)
        strength = gate_strength(
            speed, P.movement_speed[b] / w.body_weight()[b], P.sprint_multiplier[b], P.speed_gait[b]
        )
        g = groups.body_group[b]
        gated = (strength > 0.0) & (tc.waiting[rows] < STARVE_STEPS * nominal[rows])
        if stuck is not None:
            gated &= ~stuck[rows]
        if not np.any(gated):
            return start
        # In claim order within each group: each lift is measured with the lifts
        # already let through this tick (and every foot in the air) taken away.
        order = np.lexsort((-claim[rows], g))
        rows, b, g, gated, vel, strength = rows[order], b[order], g[order], gated[order], vel[order], strength[order]
        lifting = ~planted.copy()
        lifting[rows[~gated]] = True  # starved (or running) lifts go whatever the gate says
        com_all = group_com(w, groups)[:, [0, 2]]
        at = np.searchsorted(idx, rows)
        travel = vel * duration[at][:, None]
        # The swinging leg carries its share of the mass forward too: its parts' mean
        # moves by about half its tip's step.
        wl, wb = w.limb[Weight].value, w.body[Weight].value
        total = np.bincount(groups.body_group, weights=wb, minlength=groups.G) + np.bincount(
            groups.body_group[lb], weights=wl, minlength=groups.G)
        swing = (dest[at] - tc.position[rows])[:, [0, 2]] * (0.5 * wl[rows] / np.maximum(total[g], 1e-12))[:, None]
        need = required_margin(strength, P.stability_margin[b], groups.footprint[g])
        # One margin call for every rank at once. Each candidate is measured
        # with the gated candidates ranked above it in its group taken away as
        # if they all lift: that is exactly what it meets when it is reached,
        # because the first refusal of a group holds back every lower claim
        # (``queue_held``), so a candidate is only decided while all above it lifted.
        sel = np.flatnonzero(gated)
        r, gg = rows[sel], g[sel]
        slots = groups.slots[gg]
        s = np.maximum(slots, 0)
        stays, start_sel = stays_after_claims(slots, r, gg, lifting)
        com = com_all[gg]
        # Only whether each margin reaches the need matters here (a floor settles most rows).
        both = group_margin_floor(w, groups, np.concatenate([gg, gg]), np.concatenate([stays, stays]),
                                  np.concatenate([com, com + travel[sel] + swing[sel]]),
                                  np.concatenate([need[sel], need[sel]]))
        refused = np.minimum(both[: len(r)], both[len(r):]) < need[sel]
        # Only a group's first refusal is decided by the gate: it is the queue front.
        front_only, through = queue_fronts(refused, start_sel)
        blocked = np.zeros(len(rows), bool)
        blocked[sel[front_only]] = True
        # The last lift let through in each group leaves the feet its margins were measured
        # over: Movement may move the body on that bound instead of measuring it again.
        last = through & np.concatenate([gg[1:] != gg[:-1], [True]])
        last &= ~np.isin(gg, gg[refused])  # a refused group waits: Movement measures it
        if np.any(last):
            k = np.flatnonzero(last)
            MarginBound.of(w, groups).remember(
                w, groups, gg[k], com[k], both[k], com[k] + travel[sel[k]] + swing[sel[k]],
                both[len(r) + k], stays[k])
        front = front_only & groups.single[gg]
        if np.any(front):
            f = np.flatnonzero(front)
            pts = w.limb[TipConstraint].position[s[f]][..., [0, 2]]
            if w.shift_goal is None:
                w.shift_goal = np.full((w.B, 2), np.nan)
            w.shift_goal[groups.root[gg[f]]] = Stepping._sway_goal(
                pts, stays[f], com[f], travel[sel[f]] + swing[sel[f]], need[sel[f]]
            )
            tc.held[r[f]] = True
        held = queue_held(g, claim[rows], blocked, groups.G)
        out = start.copy()
        out[rows[blocked | held]] = False
        return out

    @staticmethod
    def _early_trigger(w, dist, step_size, trigger) -> CrawlTurn | None:
        """Whose turn it is in each crawling body this tick (see :mod:`ecs_loco.core.crawl`), or None.

        Only ``stable_lift`` bodies walking slowly enough for the gate
        (``gate_strength > 0``) crawl. Of such a body only the leg whose turn
        it is may lift (``allowed``), and only while its other three feet are
        down: one leg in the air at a time, so the duty factor is at least
        0.75. That leg wants to step once it is ``CRAWL_STEP`` of
        ``step_size`` from its target (``early``), well before the usual
        trigger: its turn comes round in a fixed order, and the sooner it
        goes once the centre of mass is over the other three feet, the less
        the body waits. The gate still decides whether it may lift.
        """
        found = crawling(w)
        if found is None:
            return None
        g, root, seq, strength = found
        tc = w.limb[TipConstraint]
        planted = tc.planted[seq]
        n = np.arange(len(g))
        nxt = seq[n, next_in_sequence(planted, tc.progress[seq], dist[seq])]
        # A leg the gate held last tick keeps its turn: a body whose legs have not stepped in
        # the crawl yet picks its first by lag, and two legs lagging alike would take the turn
        # from each other every tick, neither waiting long enough to starve.
        held = tc.held[seq]
        nxt = np.where(held.any(axis=1), seq[n, np.argmax(held, axis=1)], nxt)
        down = planted.all(axis=1)
        allowed = np.ones(w.L, bool)
        allowed[seq] = False
        allowed[nxt[down]] = True
        # The next leg also goes when any leg of its body needs a step (one stretched or
        # far behind holds the whole body back until its turn comes).
        early = np.zeros(w.L, bool)
        early[nxt] = (dist[nxt] > CRAWL_STEP * step_size[nxt]) | trigger[seq].any(axis=1)
        return CrawlTurn(g, root, seq, nxt, down, strength, allowed, early)

    @staticmethod
    def _crawl_duration(w, crawl: CrawlTurn, b, duration) -> np.ndarray:
        """``duration`` ``(n,)`` with the steps of crawling bodies (of ``b`` ``(n,)``) shortened to ``CRAWL_SWING``.

        At least two ticks: a step that lifted and landed in one tick (weightless limbs) would
        look like a planted foot jumping.
        """
        mine = np.zeros(w.B, bool)
        mine[crawl.root] = True
        return np.where(mine[b], np.maximum(CRAWL_SWING * duration, 2.0 * w.dt), duration)

    @staticmethod
    def _crawl_landing(w, crawl: CrawlTurn, idx, b, duration, hip_now, predicted, dest, hit):
        """``(predicted, dest, hit)`` of crawling legs moved to where the crawl's own pace puts them.

        A crawling body is often held back for a moment (a fore leg waits for
        the centre of mass to come back over its support), and a step lifting
        then would be aimed as for a body standing still: no lead, landing
        beside the hip, so the next fore leg's support would never hold. A
        crawling leg lands as far ahead as at the crawl's speed
        (``CRAWL_SCALE`` of the intent's, see :func:`ecs_loco.systems.crawl.crawl_scale`):
        the target's lead and the travel over the step that the held-back
        speed left out are added. A hind leg lands ``CRAWL_HIND_LEAD`` of
        ``step_size`` farther ahead still: the fore leg after it lifts over the
        diagonal the new hind foot makes, with the centre of mass behind it,
        and the hind leg has room to trail before its next turn. Then within
        reach of the hip now and of the hip at that pace, cast onto the
        ground. Other rows are returned as they are.
        """
        mine = np.zeros(w.B, bool)
        mine[crawl.root] = True
        rows = np.flatnonzero(mine[b])
        if len(rows) == 0:
            return predicted, dest, hit
        P, M = w.body[Body], w.body[Motion]
        bb = b[rows]
        pace = np.zeros(w.B)
        pace[crawl.root] = crawl_pace(crawl.strength)
        full = P.movement_speed[bb] / w.body_weight()[bb]
        missing = M.velocity[bb] * np.maximum(pace[bb] - M.speed_scale[bb], 0.0)[:, None]
        missing[:, 1] = 0.0
        ahead = duration[rows] + 0.5 * P.step_size[bb] / np.maximum(full, 1e-9)
        shift = missing * ahead[:, None]
        i = idx[rows]
        # Hind legs land farther ahead still: the fore leg after them needs the centre of
        # mass behind the diagonal the new hind foot makes.
        hind = np.zeros(w.L, bool)
        hind[crawl.seq[:, [0, 2]].ravel()] = True  # CRAWL_ORDER: left hind, left fore, right hind, right fore
        v = M.velocity[bb]
        vn = np.hypot(v[:, 0], v[:, 2])
        extra = np.where(hind[i] & (vn > 1e-9), CRAWL_HIND_LEAD * P.step_size[bb] / np.maximum(vn, 1e-9), 0.0)
        shift[:, 0] += v[:, 0] * extra
        shift[:, 2] += v[:, 2] * extra
        moved = Stepping._within_reach(dest[rows] + shift, hip_now[rows] + missing * duration[rows, None],
                                       LANDING_STRETCH * w.reach[i])
        moved = Stepping._within_reach(moved, hip_now[rows], P.stretch_limit[bb] * w.reach[i])
        y, ok = foothold(w.terrain, moved[:, 0], moved[:, 2])
        moved[:, 1] = y
        take = ok & hit[rows]
        dest, predicted = dest.copy(), predicted.copy()
        dest[rows[take]] = moved[take]
        predicted[rows[take]] += shift[take]
        return predicted, dest, hit

    @staticmethod
    def _sway(w, crawl: CrawlTurn, nominal) -> None:
        """Sway crawling bodies ahead of time over the three feet that will carry the next step.

        The next leg is the one whose turn it is (``crawl.next``), even while
        the leg before it is still in the air: the body starts moving over
        the coming support during the preceding swing, so the next lift finds
        the centre of mass already inside. Its three supporting feet count
        where they are held or will land; the path the centre of mass will
        take over that step starts where the body will be when the leg in
        the air lands (ground velocity times the rest of its swing) and lasts
        a nominal step. Where their triangle would not hold that path by the
        required margin, the goal is the least sway that makes it
        (:func:`ecs_loco.core.crawl.lean_goal` for the path's middle, ``SWAY_SLACK``
        times the margin plus half the path clear). Keeping the support it
        stands on comes first: while a leg is in the air and the three planted
        feet hold the centre of mass by less than the margin, the goal is the
        least sway back inside them. Gait eases toward the goal without leaving
        the support of the feet planted now. Replaces a goal the gate set for
        the same leg this tick. A body asked to stand still is not swayed
        unless a leg of it must step (or is in the air).
        """
        P, M = w.body[Body], w.body[Motion]
        tc = w.limb[TipConstraint]
        # A body asked to stand still sways only for a leg that must step anyway.
        busy = (asked_speed(w, crawl.root) > 0.0) | crawl.early[crawl.next] | ~crawl.down
        if not np.any(busy):
            return
        root, seq, nxt, g, strength = crawl.root, crawl.seq, crawl.next, crawl.group, crawl.strength
        if not np.all(busy):
            root, seq, nxt, g, strength = root[busy], seq[busy], nxt[busy], g[busy], strength[busy]
        n = len(root)
        vel = M.velocity[root][:, [0, 2]] * M.speed_scale[root][:, None]
        planted = tc.planted[seq]
        rest = np.where(~planted, (1.0 - tc.progress[seq]) * tc.duration[seq], 0.0).max(axis=1)
        ahead = vel * rest[:, None]
        travel = vel * nominal[nxt][:, None]
        com = w.com[root][:, [0, 2]]
        pts = w.anchors()[seq][..., [0, 2]]
        stays = seq != nxt[:, None]
        start = com + ahead
        # One batch: the next step's support over its path, and the feet planted now over
        # the rest of the swing in the air.
        m = support_margin(np.concatenate([pts, pts, pts, pts]), np.concatenate([stays, stays, planted, planted]),
                           np.concatenate([start, start + travel, com, start]))
        need = required_margin(strength, P.stability_margin[root], support_groups(w).footprint[g])
        # Three feet down, one in the air: its support must hold to the end of the swing.
        keep = (planted.sum(axis=1) == 3) & (np.minimum(m[2 * n:3 * n], m[3 * n:]) < need)
        short = keep | (np.minimum(m[:n], m[n:2 * n]) < need)
        if not np.any(short):
            return
        k = np.flatnonzero(short)
        feet = np.where(keep[k, None], planted[k], stays[k])
        path = np.where(keep[k, None], ahead[k], travel[k])
        mid = com[k] + 0.5 * path + np.where(keep[k, None], 0.0, ahead[k])
        tri = pts[k][feet].reshape(len(k), 3, 2)
        clear = SWAY_SLACK * need[k] + 0.5 * np.hypot(path[:, 0], path[:, 1])
        goal = w.shift_goal
        if goal is None:
            goal = np.full((w.B, 2), np.nan)
        goal[root[k]] = com[k] + lean_goal(tri, mid, clear) - mid
        w.shift_goal = goal

    @staticmethod
    def _sway_goal(pts, keep, com, travel, need) -> np.ndarray:
        """Where ``(n, 2)`` to move the centre of mass so the feet ``keep`` hold it over a step, moving it least.

        The path of the centre of mass over the step, ``com`` to ``com +
        travel``, is slid toward the centroid of the feet kept just far enough
        that its middle clears ``need`` plus half the path's length (then the
        whole path clears ``need``, the margin being 1-Lipschitz). The margin is
        concave along the slide, so the fraction from the two ends is safe; a
        shorter sway stretches the legs less than going all the way.
        """
        centroid = (pts * keep[..., None]).sum(1) / np.maximum(keep.sum(1), 1)[:, None]
        mid = com + 0.5 * travel
        both = support_margin(np.concatenate([pts, pts]), np.concatenate([keep, keep]),
                              np.concatenate([mid, centroid]))
        m_mid, m_c = both[: len(com)], both[len(com):]
        want = SWAY_SLACK * need + 0.5 * np.hypot(travel[:, 0], travel[:, 1])
        f = clamp((want - m_mid) / np.where(m_c > m_mid, m_c - m_mid, 1.0), 0.0, 1.0)
        f = np.where(m_c > m_mid, f, 1.0)
        return com + f[:, None] * (centroid - mid)

    @staticmethod
    def _drop_unsupported(w, tc) -> None:
        """Planted tips held in the air (a creature spawned or put above the ground) drop onto it.

        A planted tip more than DROP_HEIGHT of its leg's reach above the
        walkable ground under it holds nothing up: it is let go and falls
        straight down onto that ground over a step's duration, with no arc and
        without waiting for its linked limbs (a fall is not a chosen step).
        Once the feet are down, Gait brings the body to its ride height. A tip
        with no ground under it at all (off the terrain's edge) keeps its foothold.
        """
        planted = tc.planted
        if not np.any(planted):
            return
        g, hit = w.terrain.ground_at(tc.position[:, 0], tc.position[:, 2])
        drop = planted & hit & (tc.position[:, 1] - np.where(hit, g, 0.0) > DROP_HEIGHT * w.reach)
        if not np.any(drop):
            return
        idx = np.flatnonzero(drop)
        P = w.body[Body]
        b = w.limb_body[idx]
        dest = tc.position[idx].copy()
        dest[:, 1] = g[idx]
        tc.lift_off[idx] = tc.position[idx]
        tc.destination[idx] = dest
        tc.duration[idx] = np.maximum(w.limb_weight()[idx] / P.step_speed[b], w.dt)
        tc.progress[idx] = 0.0
        tc.arc_height[idx] = 0.0
        tc.planted[idx] = False

    @staticmethod
    def _claim(distance_ratio: np.ndarray, stretch: np.ndarray) -> np.ndarray:
        """How urgently each limb wants to step; the higher claim of two linked limbs goes first.

        An over-stretched leg (past REACH_TRIGGER) outranks any leg that only
        trails its target: it is the one holding the body back, and a leg that
        cannot get nearer its target (on a steep descent) would otherwise win
        again every time it lands and starve it.
        """
        urgent = stretch > REACH_TRIGGER
        return np.where(urgent, OVERSTRETCH_CLAIM + stretch, np.maximum(distance_ratio, stretch / REACH_TRIGGER))

    @staticmethod
    def _clearing_height(w, lift_off, dest, step_height, idx) -> np.ndarray:
        """Arc heights ``(n,)`` at least ``step_height`` that keep the arc above the ground between its ends.

        The arc is sampled at ARC_SAMPLES progress values; where the walkable
        ground near a sample (a riser between two treads, a crest between two
        slopes, a rock) stands more than ARC_CLEARANCE of the leg's reach above the
        straight path, the lift is raised to clear it by that much (by
        SWING_CLEARANCE with adaptive steps, so a foot stepping down off a ledge
        does not skim its lip), up to twice the leg's chain length. With
        adaptive steps the swing is also lifted over untraversable obstacles
        in its way where it can be (``footing.swing_over_walls``). One batched
        ground query over every lifting limb.
        """
        s = np.arange(ARC_SAMPLES + 2) / (ARC_SAMPLES + 1)
        x, y, z = path_samples(lift_off, dest, s)
        g, hit = w.terrain.ground_at(x, z)
        adapt = w.body[Body].adaptive_steps[w.limb_body[idx]]
        top = 2.0 * w.chain_length[idx]
        h = clearing_lift(g, hit, y, s, w.reach[idx], adapt, step_height, top, ARC_CLEARANCE, SWING_CLEARANCE,
                          SWING_FLOOR, SWING_TAPER)
        if w.terrain.can_block() and np.any(adapt):
            rows = np.flatnonzero(adapt)
            raised, _ = swing_over_walls(w.terrain, lift_off[rows], dest[rows], h[rows], top[rows])
            h[rows] = raised
        return h

    def _landing(self, w, idx, b, duration, hips):
        """Where limbs ``idx`` (bodies ``b``) lifting now for ``duration`` ``(n,)`` s will land.

        Returns ``(hip, hip_now, predicted, dest, hit)``: the hips then and
        now, where the target will be (the body turns about its origin by its
        yaw rate over the step while it travels), the destination pulled within reach of
        both hips and cast onto the ground, and whether it has a foothold.
        """
        P, M = w.body[Body], w.body[Motion]
        tg = w.limb[Target]
        scale = M.speed_scale[b]
        turn = M.yaw_rate[b] * scale * duration
        travel = swept(M.velocity[b] * scale[:, None], turn, duration)
        pivot = w.body[Transform].position[b]
        hip_now = hips[idx]
        hip = turned(hip_now, pivot, turn) + travel
        predicted = turned(tg.position[idx], pivot, turn) + travel
        # Land within easy reach of where the hip will be, and within reach of where
        # it is now, in case the body is held back during the step.
        dest = self._within_reach(predicted, hip, LANDING_STRETCH * w.reach[idx])
        dest = self._within_reach(dest, hip_now, P.stretch_limit[b] * w.reach[idx])
        chains = strafing_chains(w)
        if chains is not None and np.any(chains[b]):
            # A strafing chain's trailing foot is aimed for the pace asked and lands near
            # under the hip it has now: kept clear of folding there (else the step is refused).
            r = np.flatnonzero(chains[b])
            i = idx[r]
            near = w.min_reach[i] + (FOLD_TRIGGER + FOLD_CLEARANCE) * (w.reach[i] - w.min_reach[i])
            dest[r] = self._beyond_reach(dest[r], hip_now[r], near)
            # Its leading foot, aimed past the reach of the hip it has now, is pulled in short of
            # re-triggering there (a chain held back during the swing would have it step again at once).
            dest[r] = self._within_reach(dest[r], hip_now[r], STRAFE_LANDING_STRETCH * w.reach[i])
        y, hit = foothold(w.terrain, dest[:, 0], dest[:, 2])
        dest[:, 1] = y
        return hip, hip_now, predicted, dest, hit

    def _best_foothold(self, w, idx, b, adapt, predicted, dest, hit, hip, hip_now):
        """Adaptive steps: destinations ``(n, 3)`` moved to the best-scoring foothold near the predicted ones.

        The destination (``predicted`` where the target will be, pulled within
        reach: ``dest``) is scored (``foothold_score``); only where it scores
        below GOOD_FOOTHOLD (a hole, an edge, a steep face, a long or folded
        reach) are CANDIDATE_RINGS x CANDIDATES_PER_RING candidates around the
        prediction, each pulled within reach the same way, scored in one
        batch; the best by score less a cost for its distance from the
        prediction replaces the destination if it scores better. Candidates
        nearer the body centre than CANDIDATE_MIN_SPREAD of the prediction are
        refused (a leg folded under the body). Returns the destinations and
        whether each has a foothold (none where even the best scores 0).
        """
        P = w.body[Body]
        reach = w.reach[idx]
        score, _, _ = score_footholds(w.terrain, dest[:, 0], dest[:, 2], hip, reach)
        look = adapt & (score < GOOD_FOOTHOLD)
        if not np.any(look):
            return dest, hit
        r = np.flatnonzero(look)
        angle = 2.0 * np.pi * np.arange(CANDIDATES_PER_RING) / CANDIDATES_PER_RING
        ring = np.concatenate([k * np.stack([np.cos(angle + k), np.sin(angle + k)], -1) for k in CANDIDATE_RINGS])
        step = P.step_size[b[r]]
        n, m = len(r), len(ring)
        cand = np.repeat(predicted[r, None, :], m, axis=1)
        cand[..., 0] += step[:, None] * ring[:, 0]
        cand[..., 2] += step[:, None] * ring[:, 1]
        flat = cand.reshape(-1, 3)
        hip_r, now_r = np.repeat(hip[r], m, axis=0), np.repeat(hip_now[r], m, axis=0)
        reach_r = np.repeat(reach[r], m)
        flat = self._within_reach(flat, hip_r, LANDING_STRETCH * reach_r)
        flat = self._within_reach(flat, now_r, np.repeat(P.stretch_limit[b[r]], m) * reach_r)
        sc, cy, cok = score_footholds(w.terrain, flat[:, 0], flat[:, 2], hip_r, reach_r)
        moved = np.hypot(flat[:, 0] - np.repeat(predicted[r, 0], m), flat[:, 2] - np.repeat(predicted[r, 2], m))
        # A foot pulled in under the body would fold its leg under it (knee into the ground): not a candidate.
        centre = w.body[Transform].position[b[r]]
        out0 = np.hypot(predicted[r, 0] - centre[:, 0], predicted[r, 2] - centre[:, 2])
        centre = np.repeat(centre, m, axis=0)
        inward = np.hypot(flat[:, 0] - centre[:, 0], flat[:, 2] - centre[:, 2]) < CANDIDATE_MIN_SPREAD * np.repeat(out0, m)
        sc = np.where(inward, 0.0, sc)
        value = (sc - CANDIDATE_DISTANCE_COST * moved / np.repeat(step, m)).reshape(n, m)
        best = np.argmax(value, axis=1)
        pick = np.arange(n) * m + best
        # The best by value replaces the prediction if it is a better foothold by score.
        better = (sc[pick] > score[r]) & cok[pick]
        rows = r[better]
        dest, hit = dest.copy(), hit.copy()
        dest[rows, 0], dest[rows, 1], dest[rows, 2] = flat[pick[better], 0], cy[pick[better]], flat[pick[better], 2]
        hit[rows] = True
        # Nothing near scores above nothing (the prediction in a hole, every candidate a hole or
        # its rim): no foothold, the foot stays where it is for now.
        hit[r[~better & (score[r] <= 0.0)]] = False
        return dest, hit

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
    def _beyond_reach(dest: np.ndarray, hip: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """Push destinations ``(n, 3)`` away from the hip on the ground plane until at least ``radius`` ``(n,)`` from it.

        Straight out along the hip-to-destination direction on the ground
        plane (a destination right under the hip is left where it is).
        """
        d = dest - hip
        flat = np.hypot(d[:, 0], d[:, 2])
        need = np.sqrt(np.maximum(radius * radius - d[:, 1] ** 2, 0.0))
        k = np.where((flat < need) & (flat > 1e-9), need / np.maximum(flat, 1e-9), 1.0)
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
