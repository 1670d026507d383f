"""The quadruped crawl: a four-legged body's statically stable walk (``Body.crawl``, on by default).

Not a processor: every rule of the crawl is here, and the systems call it at
their point of the tick (the kernels are in :mod:`ecs_loco.core.crawl`; the
numbers in :class:`ecs_loco.systems.tuning.CrawlTuning`).

Who crawls. A single body of exactly four limbs (:func:`crawlers`) with
``stable_lift`` and ``crawl`` on, whose intent admits the crawl (walking, not
turning harder than ``CrawlTuning.max_turn`` nor mostly strafing:
:func:`ecs_loco.core.crawl.crawl_admitted`) and that walks slowly enough for
the stability gate (``gate_strength > 0``): :func:`crawling`. The crawl gives
way with the gate's strength as the body speeds up. These two, with
:func:`travel_sequence`, are in :mod:`ecs_loco.systems.crawlers`.

How it steps (Stepping). One leg in the air at a time in the order left hind,
left fore, right hind, right fore, read with the direction of travel as
forward (:func:`travel_sequence`), so at least three feet always carry the
body; whose turn it is is read from the feet (:func:`crawl_turns`). Only that
leg may lift, with all four feet down, and it wants to once it is
``early_step`` of ``step_size`` from its target. Its swing lasts
``swing_share`` of a step (:func:`crawl_duration`), so the crawl keeps its
intent's pace at a duty factor of 0.75 or more; it lands with the lead of the
crawl's pace, hind legs ``hind_lead`` of a step farther ahead
(:func:`crawl_landing`); a waiting leg planted at ``stuck_stretch`` of its
stretch limit lifts without waiting for the gate (:func:`crawl_stuck`); a
standing leg's progress keeps counting (:func:`count_standing`), which is how
the next turn is found.

How the body moves. Stepping sets the sway goal over the next step's support
triangle during the preceding swing (:func:`crawl_sway`); Gait eases toward it
without outrunning the intent (:func:`sway_within_pace`); Movement walks the
body at ``pace`` of its intent (:func:`crawl_scale`) and, while the next leg
waits for the centre of mass to cross the diagonal of its support, on at
``hold_pace`` where its waiting leg has room (:func:`hold_share`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, TipConstraint
from ecs_loco.core.crawl import lean_goal, next_in_sequence
from ecs_loco.core.footing import foothold
from ecs_loco.core.landing import within_reach
from ecs_loco.core.schedule import required_margin
from ecs_loco.core.support import support_margin
from ecs_loco.core.vec import clamp, distance
from ecs_loco.systems.crawlers import crawlers, crawling, crawling_rows, travel_sequence
from ecs_loco.systems.intent import asked_speed
from ecs_loco.systems.support import SupportGroups, support_groups

if TYPE_CHECKING:  # annotations only: this module is imported below resources (by the support margin)
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["CRAWL_PROGRESS_CAP", "CrawlTurn", "count_standing", "crawl_duration", "crawl_landing", "crawl_pace",
    "crawl_scale", "crawl_stuck", "crawl_sway", "crawl_turns", "crawl_walk_on", "crawl_want", "crawlers", "crawling",
    "crawling_rows", "gated_share", "hold_share", "sway_within_pace", "travel_sequence"]

#: Seconds a standing crawling leg's progress counts on to at most: only its order among the
#: four legs is read, and the cap keeps the column finite on a body that stands for ever.
CRAWL_PROGRESS_CAP = 1e3
#: Speeds below this (m/s) have no direction to lead a hind leg along.
_STILL = 1e-9


@dataclass(slots=True, eq=False)
class CrawlTurn:
    """This tick's turns in the crawling bodies (``n`` of them), from :func:`crawl_turns`.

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


# ------------------------------------------------------------------ Stepping


def crawl_turns(w: LocomotionWorld, dist: np.ndarray, step_size: np.ndarray, trigger: np.ndarray) -> CrawlTurn | None:
    """Whose turn it is in each crawling body this tick (see :mod:`ecs_loco.core.crawl`), or None.

    ``dist``, ``step_size`` ``(L,)`` each tip's distance from its target and
    its body's step size (m); ``trigger`` ``(L,)`` the limbs that want to step
    by the usual rules. Of a crawling body only the leg whose turn it is may
    lift (``allowed``), and only while its other three feet are down: one leg
    in the air at a time, so the duty factor is at least 0.75. That leg wants
    to step once it is ``CrawlTuning.early_step`` of ``step_size`` from its
    target (``early``), well before the usual trigger: its turn comes round in
    a fixed order, and the sooner it goes once the centre of mass is over the
    other three feet, the less the body waits. It also goes when any leg of
    its body wants a step (one stretched or far behind holds the whole body
    back until its turn comes). The gate still decides whether it may lift.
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
    early = np.zeros(w.L, bool)
    early[nxt] = (dist[nxt] > w.tuning.crawl.early_step * step_size[nxt]) | trigger[seq].any(axis=1)
    return CrawlTurn(g, root, seq, nxt, down, strength, allowed, early)


def crawl_want(crawl: CrawlTurn | None, want: np.ndarray, ready: np.ndarray) -> np.ndarray:
    """``want`` ``(L,)`` with the crawl's turns applied: the next legs that are ``ready`` ``(L,)`` and early join,
    and a crawling body's other legs drop out."""
    if crawl is None:
        return want
    return (want | (ready & crawl.early)) & crawl.allowed


def _mine(w, crawl: CrawlTurn) -> np.ndarray:
    """``(B,)`` bool: the crawling bodies."""
    mine = np.zeros(w.B, bool)
    mine[crawl.root] = True
    return mine


def crawl_duration(w: LocomotionWorld, crawl: CrawlTurn | None, b: np.ndarray, duration: np.ndarray) -> np.ndarray:
    """``duration`` ``(n,)`` s with the steps of crawling bodies (of ``b`` ``(n,)``) shortened to ``swing_share``.

    At least two ticks: a step that lifted and landed in one tick (weightless limbs) would
    look like a planted foot jumping.
    """
    if crawl is None:
        return duration
    return np.where(_mine(w, crawl)[b], np.maximum(w.tuning.crawl.swing_share * duration, 2.0 * w.dt), duration)


def crawl_landing(w: LocomotionWorld, crawl: CrawlTurn | None, idx: np.ndarray, b: np.ndarray, duration: np.ndarray,
                  hip_now: np.ndarray, predicted: np.ndarray, dest: np.ndarray,
                  hit: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(predicted, dest, hit)`` of crawling legs moved to where the crawl's own pace puts them.

    ``idx``, ``b`` ``(n,)`` the lifting limbs and their bodies, ``duration``
    ``(n,)`` s their steps, ``hip_now``, ``predicted``, ``dest`` ``(n, 3)``
    their hips now, predicted targets and destinations, ``hit`` ``(n,)``
    whether each has a foothold. A crawling body is often held back for a
    moment (a fore leg waits for the centre of mass to come back over its
    support), and a step lifting then would be aimed as for a body standing
    still: no lead, landing beside the hip, so the next fore leg's support
    would never hold. A crawling leg lands as far ahead as at the crawl's pace
    (:func:`crawl_pace`): the target's lead and the travel over the step that
    the held-back speed left out are added. A hind leg lands ``hind_lead`` of
    ``step_size`` farther ahead still: the fore leg after it lifts over the
    diagonal the new hind foot makes, with the centre of mass behind it, and
    the hind leg has room to trail before its next turn. Then within reach of
    the hip now and of the hip at that pace, cast onto the ground. Other rows
    are returned as they are.
    """
    if crawl is None:
        return predicted, dest, hit
    rows = np.flatnonzero(_mine(w, crawl)[b])
    if len(rows) == 0:
        return predicted, dest, hit
    P, M = w.body[Body], w.body[Motion]
    tuning = w.tuning.crawl
    bb = b[rows]
    pace = np.zeros(w.B)
    pace[crawl.root] = crawl_pace(crawl.strength, tuning.pace)
    full = P.movement_speed[bb] / w.body_weight()[bb]
    missing = M.velocity[bb] * np.maximum(pace[bb] - M.speed_scale[bb], 0.0)[:, None]
    missing[:, 1] = 0.0
    ahead = duration[rows] + 0.5 * P.step_size[bb] / np.maximum(full, 1e-9)
    shift = missing * ahead[:, None]
    i = idx[rows]
    hind = np.zeros(w.L, bool)
    hind[crawl.seq[:, [0, 2]].ravel()] = True  # CRAWL_ORDER: left hind, left fore, right hind, right fore
    v = M.velocity[bb]
    vn = np.hypot(v[:, 0], v[:, 2])
    extra = np.where(hind[i] & (vn > _STILL), tuning.hind_lead * P.step_size[bb] / np.maximum(vn, _STILL), 0.0)
    shift[:, 0] += v[:, 0] * extra
    shift[:, 2] += v[:, 2] * extra
    moved = within_reach(dest[rows] + shift, hip_now[rows] + missing * duration[rows, None],
                         w.tuning.stepping.landing_stretch * w.reach[i])
    moved = within_reach(moved, hip_now[rows], P.stretch_limit[bb] * w.reach[i])
    y, ok = foothold(w.terrain, moved[:, 0], moved[:, 2], max_slope_deg=w.tuning.footing.max_slope_deg)
    moved[:, 1] = y
    take = ok & hit[rows]
    dest, predicted = dest.copy(), predicted.copy()
    dest[rows[take]] = moved[take]
    predicted[rows[take]] += shift[take]
    return predicted, dest, hit


def crawl_stuck(w: LocomotionWorld, crawl: CrawlTurn | None, hips: np.ndarray) -> np.ndarray | None:
    """``(L,)`` bool: crawling legs planted at ``stuck_stretch`` of their stretch limit, or None without a crawl.

    Such a leg stops its body (Movement may not stretch it further), so no
    sway can bring the centre of mass over its support: waiting would only
    burn the gate's starve time, so it lifts now. ``hips`` ``(L, 3)``.
    """
    if crawl is None:
        return None
    tc = w.limb[TipConstraint]
    stuck = np.zeros(w.L, bool)
    feet = crawl.seq.ravel()
    hip_dist = distance(hips[feet], tc.position[feet])
    stretch = w.body[Body].stretch_limit[w.limb_body[feet]]
    stuck[feet] = hip_dist >= w.tuning.crawl.stuck_stretch * stretch * w.reach[feet]
    return stuck


def count_standing(w: LocomotionWorld, crawl: CrawlTurn | None, landed: np.ndarray) -> None:
    """Count on the progress of crawling legs standing since before this tick (``landed`` ``(L,)``).

    Whose turn comes next is read from it (the leg that landed last has the
    least): 1 plus the seconds since it landed, up to ``CRAWL_PROGRESS_CAP``.
    In seconds, the same for every leg, not in each leg's own step duration:
    legs of unequal durations would overtake each other and the turn flip
    between two legs every tick.
    """
    if crawl is None:
        return
    tc = w.limb[TipConstraint]
    feet = crawl.seq.ravel()
    stand = feet[tc.planted[feet] & ~landed[feet]]
    tc.progress[stand] = np.minimum(np.maximum(tc.progress[stand], 1.0) + w.dt, CRAWL_PROGRESS_CAP)


def crawl_sway(w: LocomotionWorld, crawl: CrawlTurn | None, nominal: np.ndarray) -> None:
    """Sway crawling bodies ahead of time over the three feet that will carry the next step (``w.shift_goal``).

    ``nominal`` ``(L,)`` s each limb's nominal step duration. The next leg is
    the one whose turn it is (``crawl.next``), even while the leg before it
    is still in the air: the body starts moving over the coming support
    during the preceding swing, so the next lift finds the centre of mass
    already inside. Its three supporting feet count where they are held or
    will land; the path the centre of mass will take over that step starts
    where the body will be when the leg in the air lands (ground velocity
    times the rest of its swing) and lasts a nominal step. Where their
    triangle would not hold that path by the required margin, the goal is
    the least sway that makes it (:func:`ecs_loco.core.crawl.lean_goal` for
    the path's middle, ``GateTuning.sway_slack`` times the margin plus half
    the path clear). Keeping the support it stands on comes first: while a
    leg is in the air and the three planted feet hold the centre of mass by
    less than the margin, the goal is the least sway back inside them. Gait
    eases toward the goal without leaving the support of the feet planted
    now. Replaces a goal the gate set for the same leg this tick. A body
    asked to stand still is not swayed unless a leg of it must step (or is
    in the air).
    """
    if crawl is None:
        return
    P, M = w.body[Body], w.body[Motion]
    tc = w.limb[TipConstraint]
    busy = (asked_speed(w, crawl.root) > 0.0) | crawl.early[crawl.next] | ~crawl.down
    if not busy.any():
        return
    root, seq, nxt, g, strength = crawl.root, crawl.seq, crawl.next, crawl.group, crawl.strength
    if not busy.all():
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
    if not short.any():
        return
    k = np.flatnonzero(short)
    feet = np.where(keep[k, None], planted[k], stays[k])
    path = np.where(keep[k, None], ahead[k], travel[k])
    mid = com[k] + 0.5 * path + np.where(keep[k, None], 0.0, ahead[k])
    tri = pts[k][feet].reshape(len(k), 3, 2)
    clear = w.tuning.gate.sway_slack * need[k] + 0.5 * np.hypot(path[:, 0], path[:, 1])
    goal = w.shift_goal
    if goal is None:
        goal = np.full((w.B, 2), np.nan)
    goal[root[k]] = com[k] + lean_goal(tri, mid, clear) - mid
    w.shift_goal = goal


def gated_share(w: LocomotionWorld, b: np.ndarray) -> np.ndarray:
    """``(n,)`` share of bodies ``b``'s motion the stability gate counts over a step (``Motion.speed_scale``).

    0 for a crawling body: Movement slows it during the swing so the feet
    left down keep holding it, so its lift needs only the margin it has now;
    a lift that also had to hold the whole step's travel would wait for ever
    at any pace (a fore leg's support is the diagonal the body walks toward).
    """
    share = w.body[Motion].speed_scale[b]
    found = crawling(w) if crawlers(w) is not None else None
    if found is None:
        return share
    mine = np.zeros(w.B, bool)
    mine[found[1]] = True
    return np.where(mine[b], 0.0, share)


# ------------------------------------------------------------------ Gait


def sway_within_pace(w: LocomotionWorld, rows: np.ndarray, crawls: np.ndarray, v: np.ndarray,
                     step: np.ndarray) -> np.ndarray:
    """Sways ``step`` ``(n, 2)`` (m this tick) of bodies ``rows`` shortened so a walking crawl keeps its pace.

    ``crawls`` ``(n,)`` the rows that crawl (:func:`crawling_rows`), ``v``
    ``(n, 2)`` m/s their ground velocity this tick. A walking crawl never goes
    faster over the ground than its intent asks (this tick's move plus the
    sway): the sway is shortened to the root ``t`` of ``|move + t sway| =``
    the asked speed times ``dt``. A body asked to stand sways as fast as
    ``GaitTuning.sway_speed`` allows; other rows are returned as they are.
    """
    if not crawls.any():
        return step
    a = v * w.dt
    asked = asked_speed(w, rows) * w.dt
    bb = np.maximum((step * step).sum(1), 1e-24)
    ab = (a * step).sum(1)
    disc = np.maximum(ab * ab - bb * ((a * a).sum(1) - asked * asked), 0.0)
    t = clamp((np.sqrt(disc) - ab) / bb, 0.0, 1.0)
    return np.where((crawls & (asked > 0.0))[:, None], step * t[:, None], step)


# ------------------------------------------------------------------ Movement


def crawl_pace(strength: np.ndarray, pace: float) -> np.ndarray:
    """``(n,)`` share of the intent's speed a crawl walks at, for gate strengths ``strength`` ``(n,)``.

    ``pace`` (``CrawlTuning.pace``) at full strength, growing back to 1 as the gate gives way.
    """
    return 1.0 - strength * (1.0 - pace)


def crawl_scale(w: LocomotionWorld, scale: np.ndarray) -> np.ndarray:
    """``scale`` ``(B,)`` (Movement's share of the move) capped at :func:`crawl_pace` for crawling bodies.

    Movement's margin rule may slow a crawling body further while a leg is in
    the air or waits for support.
    """
    found = crawling(w)
    if found is None:
        return scale
    _, root, _, strength = found
    out = scale.copy()
    out[root] = np.minimum(out[root], crawl_pace(strength, w.tuning.crawl.pace))
    return out


def crawl_walk_on(w: LocomotionWorld, groups: SupportGroups) -> np.ndarray:
    """``(G,)`` bool: crawling groups whose waiting leg has room to trail on (Movement lets them walk).

    A crawl's next leg may wait for the centre of mass to cross the diagonal
    of its support; the body walks on meanwhile (at ``hold_pace``, and only
    where the move brings it over) while that leg is planted at less than
    ``walk_on_stretch`` of its stretch limit, so the crossing does not stretch
    it to the end of its reach; past that the body stands while Gait sways it
    (as a held body outside a crawl).
    """
    out = np.zeros(groups.G, bool)
    found = crawling(w)
    if found is None:
        return out
    tc = w.limb[TipConstraint]
    rows = found[2].ravel()
    rows = rows[tc.held[rows]]
    if len(rows) == 0:
        return out
    P = w.body[Body]
    hips = w.poses.hips()[rows]
    limit = P.stretch_limit[w.limb_body[rows]] * w.reach[rows]
    room = np.hypot(*(hips - tc.position[rows])[:, [0, 2]].T) < w.tuning.crawl.walk_on_stretch * limit
    out[groups.body_group[w.limb_body[rows[room]]]] = True
    return out


def hold_share(w: LocomotionWorld, groups: SupportGroups) -> np.ndarray:
    """``(G,)`` share of its speed a group keeps while the front of its lift-off queue waits for support.

    ``CrawlTuning.hold_pace`` for a crawling group whose waiting leg has room
    (:func:`crawl_walk_on`), ``GateTuning.hold_scale`` for every other group.
    """
    return np.where(crawl_walk_on(w, groups), w.tuning.crawl.hold_pace, w.tuning.gate.hold_scale)
