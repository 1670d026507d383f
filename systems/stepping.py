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

At lift-off the destination is fixed: the target plus the body's ground
velocity times the step's duration (where the target will be when the foot
lands), pulled in toward where the hip will be so the leg lands at most
``LANDING_STRETCH`` of its reach (a step that lands out of reach would have
to be taken again at once), and cast onto the ground. The tip then follows the arc
``lerp(lift_off, destination, s) + up·4h·s(1−s)`` and lands exactly on the
destination when ``s`` reaches 1; ``h`` is the step height, raised at lift-off
where the ground between the ends would cut through the arc (a riser, a crest).
A step lasts ``limb weight / step_speed`` seconds, divided by
``sprint_multiplier`` while sprinting: sprinting makes steps faster, never
slower. Steps advance by the fixed tick, so where a foot lands does not
depend on the frame rate.

A planted tip left in the air (a creature teleported above the ground) is let
go and falls straight onto the ground under it, whatever its links.
"""

from __future__ import annotations

import numpy as np

from components import Body, Motion, MovementIntent, Target, TipConstraint, Transform
from ecs_loco.core.arc import arc_point
from ecs_loco.core.foothold_score import score_footholds
from ecs_loco.core.footing import foothold, swept, swing_over_walls, turned
from ecs_loco.core.vec import norm
from systems.anchoring import turn_setback
from systems.base import LocomotionSystem
from systems.traversability import TRIM, inside_obstacle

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
        # Feet are only ever put in the air by set-up or a teleport (the ground is static and
        # steps land on it), so the check runs after a repack or when asked for, not every tick.
        if w.generation != getattr(self, "_support_checked", None) or getattr(w, "support_dirty", False):
            self._drop_unsupported(w, tc)
            self._support_checked = w.generation
            w.support_dirty = False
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
            duration = self._step_duration(w, idx, b)
            adapt = P.adaptive_steps[b]
            hip, hip_now, predicted, dest, hit = self._landing(w, idx, b, duration, hips)
            if np.any(adapt):
                # A step up or down takes longer in proportion to the height it travels past
                # RISE_FREE (an even slope's steps keep their pace); the landing is then
                # predicted again for the longer step.
                rise = np.abs(dest[:, 1] - tc.position[idx, 1]) / w.reach[idx]
                longer = adapt & (rise > RISE_FREE)
                if np.any(longer):
                    duration = np.where(longer, duration * (1.0 + RISE_DURATION * (rise - RISE_FREE)), duration)
                    hip, hip_now, predicted, dest, hit = self._landing(w, idx, b, duration, hips)
                dest, hit = self._best_foothold(w, idx, b, adapt, predicted, dest, hit, hip, hip_now)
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
                if np.any(adapt):
                    # A swing that would pass through a trunk or wall at any lift it may take is no step.
                    _, clear = swing_over_walls(w.terrain, tc.position[idx], dest, P.step_height[b],
                                                2.0 * w.chain_length[idx])
                    ok &= clear | ~adapt
            cand[idx[~ok]] = False
            idx, duration, dest = idx[ok], duration[ok], dest[ok]
        start = cand & ~self._outranked(w, cand, self._claim(dist / step_size, stretch))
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
        w.lifted = start
        w.landed = landed

    @staticmethod
    def _step_duration(w, idx, b) -> np.ndarray:
        """Seconds ``(n,)`` a step of limbs ``idx`` (bodies ``b``) lasts: limb weight over step speed, faster sprinting."""
        P = w.body[Body]
        sprint = w.body[MovementIntent].sprint[b]
        duration = w.limb_weight()[idx] / P.step_speed[b] / np.where(sprint, P.sprint_multiplier[b], 1.0)
        return np.maximum(duration, w.dt)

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
        s = (np.arange(ARC_SAMPLES + 2) / (ARC_SAMPLES + 1))[None, :]
        line = lift_off[:, None, :] + (dest - lift_off)[:, None, :] * s[..., None]
        g, hit = w.terrain.ground_at(line[..., 0], line[..., 2])
        g = np.where(hit, g, -np.inf)
        # Path plus lift is concave in s, so between two samples it is lowest at one of
        # them: each sample must clear the highest ground of the intervals either side
        # (a riser between two samples counts for both).
        ground = np.maximum(np.maximum(g[:, :-2], g[:, 1:-1]), g[:, 2:])
        si = s[:, 1:-1]
        reach = w.reach[idx, None]
        clearance = ARC_CLEARANCE * reach
        adapt = w.body[Body].adaptive_steps[w.limb_body[idx]][:, None]
        excess = ground - line[:, 1:-1, 1]
        # Only ground well above the path is in the way: on an even slope the neighbouring
        # sample is a little higher anyway, and the lift already clears that. Adaptive
        # steps clear any ground above the path (the lip of a drop right by the foot) by
        # SWING_CLEARANCE, tapered toward the ends, where the foot leaves or meets the ground.
        taper = np.minimum(1.0, np.minimum(si, 1.0 - si) / SWING_TAPER)
        lift = np.where(adapt, SWING_CLEARANCE * reach * taper, clearance)
        floor = np.where(adapt, SWING_FLOOR * clearance, clearance)
        need = np.where(excess > floor, (excess + lift) / (4.0 * si * (1.0 - si)), 0.0).max(axis=1)
        top = 2.0 * w.chain_length[idx]
        h = np.maximum(step_height, np.minimum(need, top))
        if w.terrain.has_walls and np.any(adapt):
            rows = np.flatnonzero(adapt[:, 0])
            raised, _ = swing_over_walls(w.terrain, lift_off[rows], dest[rows], h[rows], top[rows])
            h[rows] = raised
        return h

    def _landing(self, w, idx, b, duration, hips):
        """Where limbs ``idx`` (bodies ``b``) lifting now for ``duration`` ``(n,)`` s will land.

        Returns ``(hip, hip_now, predicted, dest, hit)``: the hips then and
        now, where the target will be (the body turns about its origin by its
        yaw rate over the step while it travels, and a turning foot lands short
        along the turn: see Anchoring), the destination pulled within reach of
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
        if np.any(turn != 0.0):
            predicted = turned(predicted, pivot + travel, turn_setback(w, b, predicted, pivot + travel))
        # Land within easy reach of where the hip will be, and within reach of where
        # it is now, in case the body is held back during the step.
        dest = self._within_reach(predicted, hip, LANDING_STRETCH * w.reach[idx])
        dest = self._within_reach(dest, hip_now, P.stretch_limit[b] * w.reach[idx])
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
