"""The stride rhythm: when in its stride each leg of a walking body lifts (Stepping's trigger, biased).

Not a processor: :func:`rhythm_trigger` is called by Stepping on the step
trigger each tick; the kernels are in :mod:`ecs_loco.core.rhythm`, the numbers
in :class:`ecs_loco.systems.tuning.RhythmTuning`.

Each support group (a body, or a chain of sections) keeps a stride phase
(``Motion.rhythm`` of its root) that advances one stride per stride period:
the time its ground speed takes to carry a planted foot ``sweep`` (a chain:
``chain_sweep``) of a step back, plus the time a step is in the air (a leg is due for at most a swing's
share of the stride, ``window``, so it steps once a stride); a
quadruped's stride is Alexander's, ``2.3·Fr^0.3`` hip heights, but never so
short that a foot is down for less than ``min_duty`` of it. A leg is due once the phase passes
its lift-off offset (:func:`ecs_loco.core.rhythm.lift_offsets`), and then it
steps as soon as it is ``early`` of a step from its target: on each side the
lift-offs run as a wave from the hind leg to the front (six and eight legs;
a quadruped's fore leg after its hind leg by Hildebrand's phase) or from the
head to the tail (a centipede, five or more legs a side), the two legs of a
segment half a stride apart. A due leg still waits for its linked legs and the
stability gate; a leg that is not due keeps the ordinary trigger only when it
is urgent: stretched past the reach trigger, folded, its target gone, or
``late`` of a step behind (the rhythm biases the trigger, the reactive rules
keep the body safe).

Who walks to the rhythm (with ``RhythmTuning.enabled``): bodies with ``Body.speed_gait`` on whose legs are
mirror pairs (hips within ``mirror_tolerance`` of the footprint of each
other along the body: a creature that lost a leg steps reactively), walking
(not crawling, asked to move, turning at most ``max_turn`` and more forward
than sideways). The others keep the ordinary trigger, and their clocks hold.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent
from ecs_loco.core.rhythm import advance_phase, alexander_period, due, lift_offsets, quadruped_step, stride_period, wave_step
from ecs_loco.systems.crawl import crawling
from ecs_loco.systems.intent import asked_speed
from ecs_loco.systems.stepping.swing import step_duration
from ecs_loco.systems.support import support_groups

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld
    from ecs_loco.systems.tuning import RhythmTuning

__all__ = ["GRAVITY", "LegLayout", "LiftSchedule", "leg_layout", "lift_schedule", "rhythm_trigger", "stride_steps"]

#: Standard gravity (m/s²) of the Froude number that picks a quadruped's walk or trot.
GRAVITY = 9.81


@dataclass(slots=True, eq=False)
class LegLayout:
    """Where each limb stands along its side of its support group (from the world's rest geometry).

    ``front`` ``(L,)`` its place counted from the foremost leg of its side
    (0 foremost; sections of a chain by their place behind the root), ``hind``
    ``(L,)`` counted from the hindmost; ``per_side`` ``(G,)`` the most legs on
    one side of each group; ``hip_height`` ``(G,)`` m the mean rest height of
    the hips above the feet; ``generation`` the world generation it is of.
    """

    generation: int
    front: np.ndarray
    hind: np.ndarray
    per_side: np.ndarray
    hip_height: np.ndarray
    unpaired: np.ndarray


#: Each world's layout, dropped with the world.
_LAYOUTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def leg_layout(w: LocomotionWorld) -> LegLayout:
    """The world's :class:`LegLayout`, rebuilt after a repack."""
    found = _LAYOUTS.get(w)
    if found is not None and found.generation == w.generation:
        return found
    groups = support_groups(w)
    g = groups.body_group[w.limb_body]
    depth = np.zeros(w.B, np.int64)
    for level, rows in enumerate(w.follow_levels, start=1):
        depth[rows] = level
    # Along the group: sections by depth behind the root, then hips from front (+Z) to back.
    order = np.lexsort((-w.rest_root[:, 2], depth[w.limb_body], w.is_left, g))
    key = g * 2 + w.is_left
    sorted_key = key[order]
    start = np.flatnonzero(np.concatenate([[True], sorted_key[1:] != sorted_key[:-1]]))
    counts = np.diff(np.concatenate([start, [w.L]]))
    front = np.zeros(w.L, np.int64)
    front[order] = np.arange(w.L) - np.repeat(start, counts)
    side_count = np.bincount(key, minlength=2 * groups.G)
    hind = side_count[key] - 1 - front
    per_side = side_count.reshape(groups.G, 2).max(axis=1)
    height = np.bincount(g, weights=w.rest_root[:, 1] - w.rest_tip[:, 1], minlength=groups.G)
    height /= np.maximum(np.bincount(g, minlength=groups.G), 1)
    # How far each group's legs are from mirror pairs: an opposite that is not a mutual partner, or whose
    # hip stands elsewhere along the body (a leg lost and its partner paired with the nearest left).
    opp = w.opposite
    mutual = (opp >= 0) & (opp[np.maximum(opp, 0)] == np.arange(w.L))
    off = np.where(mutual, np.abs(w.rest_root[:, 2] - w.rest_root[np.maximum(opp, 0), 2]), np.inf)
    off /= np.maximum(w.footprint[w.limb_body], 1e-9)
    unpaired = np.full(groups.G, 0.0)
    np.maximum.at(unpaired, g, off)
    found = LegLayout(w.generation, front, hind, per_side, np.maximum(height, 1e-3), unpaired)
    _LAYOUTS[w] = found
    return found


def stride_steps(per_side: np.ndarray, quad: np.ndarray, speed_ratio: np.ndarray, froude: np.ndarray,
                 tuning: RhythmTuning) -> tuple[np.ndarray, np.ndarray]:
    """``(step, from_front)``, each ``(n,)``: strides between neighbouring legs of a side, and whether the wave
    runs head to tail (counted from the foremost leg) rather than back to front.

    ``per_side`` ``(n,)`` legs a side, ``quad`` ``(n,)`` four-legged single
    bodies, ``speed_ratio`` ``(n,)`` ground speed over walking speed,
    ``froude`` ``(n,)`` Froude number, ``tuning`` a
    :class:`ecs_loco.systems.tuning.RhythmTuning`.
    """
    many = per_side >= tuning.retrograde_from
    fast = np.where(many, tuning.retrograde_fast_step, tuning.wave_fast_step)
    walk = quadruped_step(froude, tuning.walk_froude, tuning.trot_froude, tuning.walk_phase, tuning.trot_phase)
    return np.where(quad, walk, wave_step(speed_ratio, per_side, fast)), many & ~quad


@dataclass(slots=True, eq=False)
class LiftSchedule:
    """When in its body's stride each limb lifts, this tick (from :func:`lift_schedule`).

    ``active`` ``(L,)`` bool: the limb's support group walks to the rhythm
    now; ``phase`` ``(L,)`` its group's stride phase (strides, 0..1);
    ``offset`` ``(L,)`` its lift-off phase in the stride; ``window`` ``(L,)``
    the share of a stride it is due for after it; ``period`` ``(L,)`` s its
    group's stride period (inf standing).
    """

    active: np.ndarray
    phase: np.ndarray
    offset: np.ndarray
    window: np.ndarray
    period: np.ndarray


def _periods(w: LocomotionWorld, groups, lay: LegLayout, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(period, swing)`` ``(G,)``: each group's stride period (s) at ground speed ``v`` ``(G,)`` and the mean
    time (s) its steps are in the air."""
    P = w.body[Body]
    tuning = w.tuning.rhythm
    root = groups.root
    lg = groups.body_group[w.limb_body]
    swing = np.bincount(lg, weights=step_duration(w, np.arange(w.L), w.limb_body), minlength=groups.G)
    swing /= np.maximum(np.bincount(lg, minlength=groups.G), 1)
    sweep = np.where(groups.single, tuning.sweep, tuning.chain_sweep) * P.step_size[root]
    period = np.where(groups.quad, alexander_period(v, lay.hip_height, swing, GRAVITY, tuning.min_duty),
                      stride_period(v, sweep, swing))
    return period, swing


def lift_schedule(w: LocomotionWorld) -> LiftSchedule | None:
    """This tick's :class:`LiftSchedule` (the clocks as they stand; nothing advances), or None where no body
    walks to the rhythm (``RhythmTuning.enabled`` off, no ``Body.speed_gait``, no limbs)."""
    P, M, I = w.body[Body], w.body[Motion], w.body[MovementIntent]
    tuning = w.tuning.rhythm
    if w.L == 0 or not tuning.enabled or not np.any(P.speed_gait):
        return None
    groups = support_groups(w)
    root = groups.root
    lay = leg_layout(w)
    v = np.hypot(M.velocity[root, 0], M.velocity[root, 2])
    walk = P.movement_speed[root] / w.body_weight()[root]
    lg = groups.body_group[w.limb_body]
    period, swing = _periods(w, groups, lay, v)
    active = P.speed_gait[root] & (asked_speed(w, root) > 0.0) & (np.abs(I.turn[root]) <= tuning.max_turn)
    active &= np.abs(I.strafe[root]) < np.abs(I.forward[root])
    active &= (lay.per_side >= 2) & (lay.unpaired <= tuning.mirror_tolerance)
    found = crawling(w)
    if found is not None:
        crawls = np.zeros(groups.G, bool)
        crawls[found[0]] = True
        active &= ~crawls
    ratio = np.where(walk > 0.0, v / np.where(walk > 0.0, walk, 1.0), 0.0)
    froude = v * v / (GRAVITY * lay.hip_height)
    step, from_front = stride_steps(lay.per_side.astype(np.float64), groups.quad, ratio, froude, tuning)
    place = np.where(from_front[lg], lay.front, lay.hind)
    # Walking backward the hind legs lead: the wave runs the other way along the body.
    back = (I.forward[root] < 0.0)[lg]
    place = np.where(back, np.where(from_front[lg], lay.hind, lay.front), place)
    offset = lift_offsets(place, ~w.is_left, step[lg])
    # No longer than a swing: a leg that lifts in its window lands after the window has closed, so
    # it steps once a stride.
    finite = np.isfinite(period)
    window = np.minimum(tuning.window, np.where(finite, swing / np.where(finite, period, 1.0), 0.0))
    return LiftSchedule(active[lg], M.rhythm[root][lg], offset, window[lg], period[lg])


def rhythm_trigger(w: LocomotionWorld, trigger: np.ndarray, dist: np.ndarray, stretch: np.ndarray,
                   step_size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(trigger, timed)``, each ``(L,)`` bool: ``trigger`` with the stride rhythm applied to the limbs of walking
    bodies, and the limbs the rhythm has due now (in their lift-off window); advances the clocks.

    ``dist``, ``stretch``, ``step_size`` ``(L,)``: each tip's distance from
    its target (m), its hip distance over its reach, its body's step size
    (m). Bodies outside the rhythm keep ``trigger`` as it is and have no
    timed limbs. A timed leg does not wait for the leg clearance where its
    step can keep out of contact: its neighbours are kept out of its way by
    the rhythm's phases (a segment's legs half a stride apart, the wave along
    a side), and a wait would carry it out of its window and break the tripods
    and tetrapods; it is still shortened, moved aside, lifted higher or swung
    on a leaning arc where that keeps it clear. Only a step that would put its
    bones into another leg's waits, while its leg is not strained
    (:meth:`~ecs_loco.systems.stepping.clearance.LegClearance.clear`).
    """
    P, M = w.body[Body], w.body[Motion]
    tuning = w.tuning.rhythm
    none = np.zeros(w.L, bool)
    if w.L == 0 or not tuning.enabled or not np.any(P.speed_gait):
        return trigger, none
    groups = support_groups(w)
    root = groups.root
    v = np.hypot(M.velocity[root, 0], M.velocity[root, 2])
    period, _swing = _periods(w, groups, leg_layout(w), v)
    M.rhythm[root] = advance_phase(M.rhythm[root], w.dt, period)
    sched = lift_schedule(w)
    if not np.any(sched.active):
        return trigger, none
    now = due(sched.phase, sched.offset, sched.window)
    urgent = trigger & ((dist > tuning.late * step_size) | (dist <= step_size)
                        | (stretch > w.tuning.stepping.reach_trigger))
    paced = urgent | (now & (dist > tuning.early * step_size))
    return np.where(sched.active, paced, trigger), sched.active & now
