"""The lift-off queue and the stability gate (``Body.stable_lift``).

Limbs that want to step queue for lift-off: a limb's claim
(:func:`ecs_loco.systems.stepping.trigger.claim`) adds the seconds it has waited
(``TipConstraint.waiting``) in nominal step durations
(:func:`ecs_loco.core.schedule.queue_claim`), under the over-stretched-first
rule. The stability gate (:func:`stability_gate`) measures only the limbs
about to lift: in claim order, the feet of the body's support group that stay
planted must hold the centre of mass by the required margin now and at the end
of the step; a refused limb holds back the lower claims of its group, becomes
the group's queue front (``TipConstraint.held``: Movement holds the body, Gait
sways it over the coming support) and lifts regardless after
``GateTuning.starve_steps`` nominal steps. Gated are support groups of at least
``GateTuning.static_min_limbs`` limbs, the crawling quadrupeds
(:mod:`ecs_loco.systems.crawl`) and the quadrupeds whose walk is slow enough
to be statically stable (:func:`static_walkers`).

A quadruped's walk is statically stable only at its slowest: with a duty
factor of 0.75 or more, three feet (or four) are always down, and the feet
can be timed so the centre of mass never leaves their triangle. Faster, the
walk has phases with two feet down, which an animal carries by its momentum
and by swaying. So a four-legged body walking to the stride rhythm is held
by the gate (with ``GateTuning.walk_margin``) while the duty factor its
stride has at the speed its intent asks (:func:`planned_duty`) is at least
``GateTuning.static_duty``, and left to its sway above that. The duty factor
is read from the intent, not the ground speed: a body the gate holds back
would otherwise see its own slowing as a slower walk and be held for good.
Such a walk walks on while a leg waits (the body is not stopped: going on
brings the centre of mass over a hind leg's support, and Gait sways it over a
fore leg's), its stride clock waits with the leg (:func:`_hold_stride`), so
the legs after it keep their places in the stride, and a leg held for
``GateTuning.walk_starve_steps`` nominal steps lifts anyway: a body too
narrow to sway over its support in time keeps its pace.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, TipConstraint, Weight
from ecs_loco.core.rhythm import alexander_period
from ecs_loco.core.schedule import queue_claim, queue_fronts, queue_held, required_margin, stays_after_claims
from ecs_loco.core.support import support_margin
from ecs_loco.core.vec import any_set, clamp
from ecs_loco.systems.crawl import CrawlTurn, crawl_stuck, gated_share
from ecs_loco.systems.intent import asked_speed
from ecs_loco.systems.stepping import quiet
from ecs_loco.systems.stepping.rhythm import GRAVITY, leg_layout, lift_schedule
from ecs_loco.systems.stepping.swing import step_duration
from ecs_loco.systems.stepping.trigger import OVERSTRETCH_CLAIM, claim, outranked
from ecs_loco.systems.support import MarginBound, body_gate_strength, group_com, group_margin_floor, support_groups

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["lift_queue", "planned_duty", "stability_gate", "static_walkers", "sway_goal"]


def planned_duty(w: LocomotionWorld, g: np.ndarray) -> np.ndarray:
    """``(n,)`` the duty factor of the stride of four-legged groups ``g`` ``(n,)`` at the speed their intents ask.

    As the stride rhythm times a quadruped's stride
    (:mod:`ecs_loco.systems.stepping.rhythm`): Alexander's stride at that speed,
    never so short that a foot stands less than ``RhythmTuning.min_duty`` of
    it, less the mean time (s) a step of the group's legs is in the air at
    that speed, over the stride's period. 1 for a body asked to stand.
    """
    groups = support_groups(w)
    root = groups.root[g]
    speed = asked_speed(w, root)
    slots = groups.slots[g]
    valid = slots >= 0
    rows = slots[valid]
    body = w.limb_body[rows]
    swing = np.zeros(slots.shape)
    swing[valid] = step_duration(w, rows, body, np.repeat(speed, valid.sum(axis=1)))
    swing = swing.sum(axis=1) / np.maximum(valid.sum(axis=1), 1)
    period = alexander_period(speed, leg_layout(w).hip_height[g], swing, GRAVITY, w.tuning.rhythm.min_duty)
    return np.where(np.isfinite(period), 1.0 - swing / np.where(np.isfinite(period), period, 1.0), 1.0)


def static_walkers(w: LocomotionWorld) -> np.ndarray:
    """``(G,)`` bool: the four-legged groups whose walk the stability gate holds statically stable this tick.

    Single bodies of four limbs with ``Body.stable_lift`` that walk to the
    stride rhythm now (:func:`ecs_loco.systems.stepping.rhythm.lift_schedule`:
    ``Body.speed_gait``, asked to move, not crawling, not turning hard, more
    forward than sideways), not so fast that the gate has given way (a sprint:
    :func:`ecs_loco.core.schedule.gate_strength` 0), at a :func:`planned_duty`
    of at least ``GateTuning.static_duty``. Read from the state whenever asked.
    """
    groups = support_groups(w)
    out = np.zeros(groups.G, bool)
    if not groups.has_quad or w.tuning.gate.static_duty > 1.0:
        return out
    sched = lift_schedule(w)
    if sched is None:
        return out
    lg = groups.body_group[w.limb_body]
    walking = np.bincount(lg, weights=sched.active, minlength=groups.G) > 0
    root = groups.root
    g = np.flatnonzero(walking & groups.quad & w.body[Body].stable_lift[root] & (body_gate_strength(w, root) > 0.0))
    if len(g):
        out[g] = planned_duty(w, g) >= w.tuning.gate.static_duty
    return out


def _gated_groups(w: LocomotionWorld) -> tuple[np.ndarray, np.ndarray]:
    """``(static, walkers)``, each ``(G,)`` bool: the groups the stability gate holds this tick, and of them the
    statically stable walks (:func:`static_walkers`; the others are ``SupportGroups.static``)."""
    groups = support_groups(w)
    walkers = static_walkers(w)
    return groups.static | walkers, walkers


def _gate_margin(w: LocomotionWorld, root: np.ndarray, walkers: np.ndarray) -> np.ndarray:
    """``(n,)`` the margin, as a fraction of the footprint, the gate keeps for bodies ``root`` ``(n,)``.

    ``GateTuning.walk_margin`` where ``walkers`` ``(n,)`` (a statically stable
    walk), else the body's own ``Body.stability_margin``.
    """
    return np.where(walkers, w.tuning.gate.walk_margin, w.body[Body].stability_margin[root])


def lift_queue(w: LocomotionWorld, crawl: CrawlTurn | None, cand: np.ndarray, want: np.ndarray, planted: np.ndarray,
               dist: np.ndarray, stretch: np.ndarray, step_size: np.ndarray, nominal: np.ndarray, idx: np.ndarray,
               duration: np.ndarray, dest: np.ndarray, hips: np.ndarray) -> np.ndarray:
    """``(L,)`` bool: the limbs that lift this tick, of the candidates ``cand`` ``(L,)``.

    ``want`` ``(L,)`` the limbs that want to step, ``planted`` ``(L,)`` the
    feet down at the start of the tick, ``dist``, ``stretch``, ``step_size``,
    ``nominal`` ``(L,)`` each tip's distance from its target, its stretch,
    its body's step size and its nominal step duration (s); ``idx`` ``(n,)``
    the candidate rows, ``duration`` ``(n,)`` and ``dest`` ``(n, 3)`` their
    steps; ``hips`` ``(L, 3)``. A candidate beaten by a linked one's claim
    waits; a queued one passes the gate. Clears ``w.shift_goal`` and
    ``TipConstraint.held`` and sets them again for the queue fronts the gate
    refuses; counts on ``TipConstraint.waiting`` for every limb held back.
    """
    if quiet.PASS.enabled and not any_set(cand):
        return quiet.idle_queue(w, want)
    P = w.body[Body]
    tc = w.limb[TipConstraint]
    queued = P.stable_lift[w.limb_body]
    claims = queue_claim(claim(dist / step_size, stretch, w.tuning.stepping.reach_trigger), tc.waiting, nominal,
                         queued)
    # A leg in the way of a strained one (TipConstraint.blocking) outranks even an over-stretched one.
    claims = np.where(tc.blocking, claims + OVERSTRETCH_CLAIM, claims)
    start = cand & ~outranked(w, cand, claims)
    w.shift_goal = None
    tc.held[:] = False
    if (start & queued).any():
        stuck = crawl_stuck(w, crawl, hips)
        start = stability_gate(w, start, planted, claims, idx, duration, dest, nominal, stuck)
        _hold_stride(w)
    # Seconds each limb has wanted to step and been held (the queue's seniority).
    tc.waiting[:] = np.where(want & ~start, tc.waiting + w.dt, 0.0)
    return start


def _hold_stride(w: LocomotionWorld) -> None:
    """Take back this tick's advance of the stride clock (``Motion.rhythm``) of the statically stable walks whose
    queue front the gate holds: the walk waits for the leg, and the legs after it keep their places in the
    stride instead of coming due while it is still down."""
    tc = w.limb[TipConstraint]
    if not tc.held.any():
        return
    groups = support_groups(w)
    _, walkers = _gated_groups(w)
    lg = groups.body_group[w.limb_body]
    rows = np.flatnonzero(tc.held & walkers[lg])
    if len(rows) == 0:
        return
    # One limb of each held group: its period is the group's.
    g, first = np.unique(lg[rows], return_index=True)
    period = lift_schedule(w).period[rows[first]]
    M = w.body[Motion]
    root = groups.root[g]
    back = np.where(np.isfinite(period) & (period > 0.0), w.dt / np.where(period > 0.0, period, 1.0), 0.0)
    M.rhythm[root] = np.mod(M.rhythm[root] - back, 1.0)


def stability_gate(w: LocomotionWorld, start: np.ndarray, planted: np.ndarray, claims: np.ndarray, idx: np.ndarray,
                   duration: np.ndarray, dest: np.ndarray, nominal: np.ndarray,
                   stuck: np.ndarray | None = None) -> np.ndarray:
    """``start`` ``(L,)`` less the lifts the feet left planted could not support, and those queued behind them.

    For each limb about to lift in a ``stable_lift`` body, the feet of its
    support group (see :func:`ecs_loco.systems.support.support_groups`) that stay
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
    ``GateTuning.starve_steps`` nominal step durations lifts regardless: a body that
    cannot be shifted far enough must still walk; so does a limb marked
    ``stuck`` ``(L,)`` (a crawling leg at the end of its reach). ``claims``,
    ``nominal`` ``(L,)``; ``idx``, ``duration``, ``dest`` as in :func:`lift_queue`.
    """
    P, M = w.body[Body], w.body[Motion]
    lb = w.limb_body
    tc = w.limb[TipConstraint]
    groups = support_groups(w)
    static, walkers = _gated_groups(w)
    rows = np.flatnonzero(start & P.stable_lift[lb] & static[groups.body_group[lb]])
    b = lb[rows]
    g = groups.body_group[b]
    vel = M.velocity[b][:, [0, 2]] * gated_share(w, b)[:, None]
    strength = body_gate_strength(w, b)
    starve = np.where(walkers[g], w.tuning.gate.walk_starve_steps, w.tuning.gate.starve_steps)
    gated = (strength > 0.0) & (tc.waiting[rows] < starve * nominal[rows])
    if stuck is not None:
        gated &= ~stuck[rows]
    if not gated.any():
        return start
    # In claim order within each group: each lift is measured with the lifts
    # already let through this tick (and every foot in the air) taken away.
    order = np.lexsort((-claims[rows], g))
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
    need = required_margin(strength, _gate_margin(w, b, walkers[g]), groups.footprint[g])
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
    if last.any():
        k = np.flatnonzero(last)
        MarginBound.of(w, groups).remember(
            w, groups, gg[k], com[k], both[k], com[k] + travel[sel[k]] + swing[sel[k]],
            both[len(r) + k], stays[k])
    front = front_only & groups.single[gg]
    if front.any():
        f = np.flatnonzero(front)
        pts = tc.position[s[f]][..., [0, 2]]
        if w.shift_goal is None:
            w.shift_goal = np.full((w.B, 2), np.nan)
        w.shift_goal[groups.root[gg[f]]] = sway_goal(
            pts, stays[f], com[f], travel[sel[f]] + swing[sel[f]], need[sel[f]], w.tuning.gate.sway_slack
        )
        tc.held[r[f]] = True
    held = queue_held(g, claims[rows], blocked, groups.G)
    out = start.copy()
    out[rows[blocked | held]] = False
    return out


def sway_goal(pts: np.ndarray, keep: np.ndarray, com: np.ndarray, travel: np.ndarray, need: np.ndarray,
              slack: float) -> np.ndarray:
    """Where ``(n, 2)`` to move the centre of mass so the feet ``keep`` hold it over a step, moving it least.

    ``pts`` ``(n, N, 2)`` ground-plane tips, ``keep`` ``(n, N)`` the feet that
    stay planted, ``com`` and ``travel`` ``(n, 2)`` the centre of mass and its
    path over the step, ``need`` ``(n,)`` the required margin (m). The path,
    ``com`` to ``com + travel``, is slid toward the centroid of the feet kept
    just far enough that its middle clears ``slack`` times ``need`` plus half
    the path's length (then the whole path clears ``need``, the margin being
    1-Lipschitz). The margin is concave along the slide, so the fraction from
    the two ends is safe; a shorter sway stretches the legs less than going
    all the way.
    """
    centroid = (pts * keep[..., None]).sum(1) / np.maximum(keep.sum(1), 1)[:, None]
    mid = com + 0.5 * travel
    both = support_margin(np.concatenate([pts, pts]), np.concatenate([keep, keep]),
                          np.concatenate([mid, centroid]))
    m_mid, m_c = both[: len(com)], both[len(com):]
    want = slack * need + 0.5 * np.hypot(travel[:, 0], travel[:, 1])
    f = clamp((want - m_mid) / np.where(m_c > m_mid, m_c - m_mid, 1.0), 0.0, 1.0)
    f = np.where(m_c > m_mid, f, 1.0)
    return com + f[:, None] * (centroid - mid)
