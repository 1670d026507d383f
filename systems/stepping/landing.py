"""Where a lifting leg lands: the predicted target, pulled within reach, on a foothold (thesis §3.2).

At lift-off the destination is fixed: where the target will be when the foot
lands (the body turned about its origin by its yaw rate over the step's
duration while it travels at its ground velocity; a turning foot's target
leads its rest by half the turn over a step, see
:mod:`ecs_loco.systems.anchoring`), pulled in toward where the hip will be so
the leg lands at most ``StepTuning.landing_stretch`` of its reach (a step that
lands out of reach would have to be taken again at once), and cast onto the
ground (:func:`landing`). The legs of a chain that mostly strafes
(:func:`ecs_loco.systems.anchoring.strafing_chains`) land at least
``fold_clearance`` of the leg's span past folding under the hip they have at
lift-off and at most ``strafe_landing_stretch`` of their reach from it: a
trailing foot aimed near under the hip would otherwise be refused and left to
stretch, and a leading foot aimed at the stretch limit would step again at
once whenever the chain is held back during its swing. A crawling leg lands
with the crawl's own lead (:func:`ecs_loco.systems.crawl.crawl_landing`).

With ``Body.adaptive_steps`` a step up or down lasts longer in proportion to
the height it travels past ``AdaptiveStepTuning.rise_free`` (the landing is
then predicted again for the longer step), and a poor foothold is traded for
the best one nearby (:func:`best_foothold`). A destination the leg could not
reach from the hip now or then, behind an untraversable obstacle, or whose
swing would pass through one, is no step (:func:`can_land`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, Target, TipConstraint, Transform
from ecs_loco.core.foothold_score import score_footholds
from ecs_loco.core.footing import foothold, swept, swing_over_walls, turned
from ecs_loco.core.landing import beyond_reach, within_reach
from ecs_loco.core.vec import distance
from ecs_loco.systems.intent import strafing_chains
from ecs_loco.systems.crawl import CrawlTurn, crawl_landing
from ecs_loco.systems.traversability import inside_obstacle

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["best_foothold", "can_land", "landing", "landings"]


def landings(w: LocomotionWorld, crawl: CrawlTurn | None, idx: np.ndarray, b: np.ndarray, duration: np.ndarray,
             hips: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(duration, dest, ok)`` of the steps limbs ``idx`` (bodies ``b``) would start now.

    ``duration`` ``(n,)`` s the steps' durations (lengthened here for a rise
    with adaptive steps), ``hips`` ``(L, 3)`` every hip now; ``dest`` ``(n,
    3)`` the destinations and ``ok`` ``(n,)`` whether each is a step the leg
    may take (:func:`can_land`).
    """
    tc = w.limb[TipConstraint]
    adapt = w.body[Body].adaptive_steps[b]
    hip, hip_now, predicted, dest, hit = landing(w, idx, b, duration, hips)
    predicted, dest, hit = crawl_landing(w, crawl, idx, b, duration, hip_now, predicted, dest, hit)
    if adapt.any():
        tuning = w.tuning.adaptive_steps
        # A step up or down takes longer in proportion to the height it travels past
        # rise_free (an even slope's steps keep their pace).
        rise = np.abs(dest[:, 1] - tc.position[idx, 1]) / w.reach[idx]
        longer = adapt & (rise > tuning.rise_free)
        if longer.any():
            duration = np.where(longer, duration * (1.0 + tuning.rise_duration * (rise - tuning.rise_free)), duration)
            hip, hip_now, predicted, dest, hit = landing(w, idx, b, duration, hips)
            predicted, dest, hit = crawl_landing(w, crawl, idx, b, duration, hip_now, predicted, dest, hit)
        dest, hit = best_foothold(w, idx, b, adapt, predicted, dest, hit, hip, hip_now)
    return duration, dest, can_land(w, idx, b, adapt, dest, hit, hip, hip_now)


def can_land(w: LocomotionWorld, idx: np.ndarray, b: np.ndarray, adapt: np.ndarray, dest: np.ndarray, hit: np.ndarray,
             hip: np.ndarray, hip_now: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: destinations ``dest`` ``(n, 3)`` of limbs ``idx`` that are footholds the leg may step to.

    ``hit`` ``(n,)`` whether each has ground (consumed: the result is
    written into it); ``hip``, ``hip_now`` ``(n, 3)`` the hips at landing and
    now. A destination the leg could not reach from either hip (beyond
    ``Body.stretch_limit`` of its reach, or folded within ``fold_trigger`` of
    its span), that lies beyond an untraversable obstacle from the centre of
    mass (:class:`ecs_loco.systems.tuning.TraversabilityTuning`), or, with
    adaptive steps, whose swing would pass through a trunk or wall at any lift
    it may take, is no foothold: the limb stays planted.
    """
    P = w.body[Body]
    com = w.com[w.limb_body[idx]]
    near = w.min_reach[idx] + w.tuning.stepping.fold_trigger * (w.reach[idx] - w.min_reach[idx])
    ok = hit
    for h in (hip, hip_now):
        reach = distance(dest, h)
        ok &= (reach <= P.stretch_limit[b] * w.reach[idx]) & (reach >= near)
    if w.terrain.can_block():
        trav = w.tuning.traversability
        ok &= ~w.terrain.segment_blocked(com, com + trav.trim * (dest - com)) & ~inside_obstacle(
            w.terrain, dest, trav.foot_clearance
        )
        if adapt.any():
            footing = w.tuning.footing
            _, clear = swing_over_walls(w.terrain, w.limb[TipConstraint].position[idx], dest, P.step_height[b],
                                        2.0 * w.chain_length[idx], pieces=footing.swing_pieces,
                                        raises=footing.swing_raises)
            ok &= clear | ~adapt
    return ok


def landing(
    w: LocomotionWorld, idx: np.ndarray, b: np.ndarray, duration: np.ndarray, hips: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where limbs ``idx`` (bodies ``b``) lifting now for ``duration`` ``(n,)`` s will land.

    Returns ``(hip, hip_now, predicted, dest, hit)``: the hips ``(n, 3)``
    then and now, where the target will be (the body turns about its origin
    by its yaw rate over the step while it travels), the destination pulled
    within reach of both hips and cast onto the ground, and ``(n,)`` whether
    it has a foothold.
    """
    P, M = w.body[Body], w.body[Motion]
    tg = w.limb[Target]
    tuning = w.tuning.stepping
    scale = M.speed_scale[b]
    turn = M.yaw_rate[b] * scale * duration
    travel = swept(M.velocity[b] * scale[:, None], turn, duration)
    pivot = w.body[Transform].position[b]
    hip_now = hips[idx]
    hip = turned(hip_now, pivot, turn) + travel
    predicted = turned(tg.position[idx], pivot, turn) + travel
    # Land within easy reach of where the hip will be, and within reach of where
    # it is now, in case the body is held back during the step.
    dest = within_reach(predicted, hip, tuning.landing_stretch * w.reach[idx])
    dest = within_reach(dest, hip_now, P.stretch_limit[b] * w.reach[idx])
    chains = strafing_chains(w)
    if chains is not None and chains[b].any():
        # A strafing chain's trailing foot is aimed for the pace asked and lands near
        # under the hip it has now: kept clear of folding there (else the step is refused).
        r = np.flatnonzero(chains[b])
        i = idx[r]
        near = w.min_reach[i] + (tuning.fold_trigger + tuning.fold_clearance) * (w.reach[i] - w.min_reach[i])
        dest[r] = beyond_reach(dest[r], hip_now[r], near)
        # Its leading foot, aimed past the reach of the hip it has now, is pulled in short of
        # re-triggering there (a chain held back during the swing would have it step again at once).
        dest[r] = within_reach(dest[r], hip_now[r], tuning.strafe_landing_stretch * w.reach[i])
    y, hit = foothold(w.terrain, dest[:, 0], dest[:, 2], max_slope_deg=w.tuning.footing.max_slope_deg,
                      below=np.maximum(hip[:, 1], hip_now[:, 1]) + w.reach[idx])
    dest[:, 1] = y
    return hip, hip_now, predicted, dest, hit


def best_foothold(w: LocomotionWorld, idx: np.ndarray, b: np.ndarray, adapt: np.ndarray, predicted: np.ndarray,
                  dest: np.ndarray, hit: np.ndarray, hip: np.ndarray,
                  hip_now: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Adaptive steps: destinations ``(n, 3)`` moved to the best-scoring foothold near the predicted ones.

    The destination (``predicted`` where the target will be, pulled within
    reach: ``dest``) is scored (:func:`ecs_loco.core.foothold_score.score_footholds`);
    only where it scores below ``AdaptiveStepTuning.good_foothold`` (a hole,
    an edge, a steep face, a long or folded reach) are ``candidate_rings`` x
    ``candidates_per_ring`` candidates around the prediction, each pulled
    within reach the same way, scored in one batch; the best by score less
    ``candidate_distance_cost`` per step size of its distance from the
    prediction replaces the destination if it scores better. Candidates
    nearer the body centre than ``candidate_min_spread`` of the prediction are
    refused (a leg folded under the body). Returns the destinations and
    whether each has a foothold (none where even the best scores 0).
    """
    P = w.body[Body]
    tuning = w.tuning.adaptive_steps
    landing_stretch = w.tuning.stepping.landing_stretch
    reach = w.reach[idx]
    terms = w.tuning.foothold_score.terms(w.tuning.footing.max_slope_deg)
    score, _, _ = score_footholds(w.terrain, dest[:, 0], dest[:, 2], hip, reach, terms=terms)
    look = adapt & (score < tuning.good_foothold)
    if not look.any():
        return dest, hit
    r = np.flatnonzero(look)
    per_ring = tuning.candidates_per_ring
    angle = 2.0 * np.pi * np.arange(per_ring) / per_ring
    ring = np.concatenate([k * np.stack([np.cos(angle + k), np.sin(angle + k)], -1) for k in tuning.candidate_rings])
    step = P.step_size[b[r]]
    n, m = len(r), len(ring)
    cand = np.repeat(predicted[r, None, :], m, axis=1)
    cand[..., 0] += step[:, None] * ring[:, 0]
    cand[..., 2] += step[:, None] * ring[:, 1]
    flat = cand.reshape(-1, 3)
    hip_r, now_r = np.repeat(hip[r], m, axis=0), np.repeat(hip_now[r], m, axis=0)
    reach_r = np.repeat(reach[r], m)
    flat = within_reach(flat, hip_r, landing_stretch * reach_r)
    flat = within_reach(flat, now_r, np.repeat(P.stretch_limit[b[r]], m) * reach_r)
    sc, cy, cok = score_footholds(w.terrain, flat[:, 0], flat[:, 2], hip_r, reach_r, terms=terms)
    moved = np.hypot(flat[:, 0] - np.repeat(predicted[r, 0], m), flat[:, 2] - np.repeat(predicted[r, 2], m))
    # A foot pulled in under the body would fold its leg under it (knee into the ground): not a candidate.
    centre = w.body[Transform].position[b[r]]
    out0 = np.hypot(predicted[r, 0] - centre[:, 0], predicted[r, 2] - centre[:, 2])
    centre = np.repeat(centre, m, axis=0)
    inward = (np.hypot(flat[:, 0] - centre[:, 0], flat[:, 2] - centre[:, 2])
              < tuning.candidate_min_spread * np.repeat(out0, m))
    sc = np.where(inward, 0.0, sc)
    value = (sc - tuning.candidate_distance_cost * moved / np.repeat(step, m)).reshape(n, m)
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
