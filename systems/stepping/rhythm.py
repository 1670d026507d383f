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

from ecs_loco.components import Body, Motion, MovementIntent, Weight
from ecs_loco.core.rhythm import WaveKnobs, advance_phase, alexander_period, due, lift_plan, stride_period
from ecs_loco.core.vec import any_set
from ecs_loco.systems.crawl import crawling
from ecs_loco.systems.intent import asked_speed
from ecs_loco.systems.stepping import quiet
from ecs_loco.systems.stepping.swing import DurationParts, duration_parts, durations_at
from ecs_loco.systems.support import support_groups

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld
    from ecs_loco.systems.tuning import RhythmTuning

__all__ = ["GRAVITY", "LegLayout", "LiftSchedule", "StridePlan", "leg_layout", "lift_schedule", "rhythm_trigger"]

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


def _either(pick: np.ndarray, first, second) -> np.ndarray:
    """``np.where(pick, first(), second())`` for ``pick`` ``(n,)`` bool, working out only a side some row takes
    (a world of spiders has no quadruped, and each side is several numpy calls)."""
    if not pick.any():
        return np.asarray(second(), np.float64)
    if pick.all():
        return np.asarray(first(), np.float64)
    return np.where(pick, first(), second())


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


def _periods(w: LocomotionWorld, base: PlanBase, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(period, swing)`` ``(G,)``: each group's stride period (s) at ground speed ``v`` ``(G,)`` and the mean
    time (s) its steps are in the air."""
    tuning = w.tuning.rhythm
    parts = base.durations
    if parts.dt != w.dt:
        parts = base.durations = duration_parts(w, np.arange(w.L), w.limb_body)
    swing = np.bincount(base.limb_group, weights=durations_at(w, parts, w.limb_body), minlength=len(v))
    swing /= base.legs
    period = _either(base.quad, lambda: alexander_period(v, base.hip_height, swing, GRAVITY, tuning.min_duty),
                     lambda: stride_period(v, base.sweep, swing))
    return period, swing


@dataclass(slots=True, eq=False)
class PlanBase:
    """What a :class:`StridePlan` takes from the state other than the ground velocities (read-only arrays).

    Made from ``generation``, ``tuning`` and the columns whose bits are
    ``inputs`` (:func:`_plan_inputs`); per support group ``(G,)``: ``root``
    its root body row, ``quad`` four-legged, ``walk`` m/s its walking speed,
    ``sweep`` m how far a planted foot is carried back in a stride,
    ``legs`` its limb count (at least 1), ``hip_height``, ``per_side`` as in
    :class:`LegLayout`, ``backward`` asked to walk backward, ``active`` it
    walks to the rhythm; ``limb_group`` ``(L,)`` each limb's group;
    ``durations`` what every limb's step duration takes from these inputs
    (:func:`~ecs_loco.systems.stepping.swing.duration_parts`), its ground
    speed apart.
    """

    generation: int
    tuning: object
    inputs: bytes
    root: np.ndarray
    quad: np.ndarray
    walk: np.ndarray
    sweep: np.ndarray
    legs: np.ndarray
    hip_height: np.ndarray
    per_side: np.ndarray
    backward: np.ndarray
    active: np.ndarray
    limb_group: np.ndarray
    knobs: WaveKnobs
    durations: DurationParts


@dataclass(slots=True, eq=False)
class StridePlan:
    """What :func:`lift_schedule` works out from the state other than the clocks (read-only arrays).

    Made from ``base`` (its :class:`PlanBase`: every input but the ground
    velocities) and the ground velocities whose bits are ``velocity``;
    ``limb_root`` ``(L,)`` the root body row of each limb's group;
    ``group_period`` ``(G,)`` s each group's stride period; ``active``,
    ``offset``, ``window``, ``period`` ``(L,)`` as in :class:`LiftSchedule`.
    """

    base: PlanBase
    velocity: bytes
    limb_root: np.ndarray
    group_period: np.ndarray
    active: np.ndarray
    offset: np.ndarray
    window: np.ndarray
    period: np.ndarray


def _plan_inputs(w: LocomotionWorld) -> tuple[bytes, bytes]:
    """``(inputs, velocity)``: the bits of every column a :class:`StridePlan` is made from, the ground velocities
    apart (they change at almost every tick, the rest seldom); equal exactly when each input is.

    The plan reads the bodies' switches and speeds, the weights, the ground
    velocities and the intents (directly, through the step durations and
    through who crawls). A game's system between ours may change any of them
    (the generation and the tuning, whose records are frozen, and the tick
    length, which the step durations' floor reads, are compared apart).
    """
    P, I = w.body[Body], w.body[MovementIntent]
    columns = (P.speed_gait, P.movement_speed, P.step_size, P.step_speed, P.sprint_multiplier, P.stable_lift,
               P.crawl, w.body[Weight].value, w.limb[Weight].value, I.forward, I.strafe, I.turn, I.sprint)
    return b"".join([c.tobytes() for c in columns]), w.body[Motion].velocity.tobytes()


def _stride_plan(w: LocomotionWorld) -> StridePlan:
    """The world's :class:`StridePlan` (``w.stride_plan``), made again only when an input changed (its
    :class:`PlanBase` only when an input other than the ground velocities did)."""
    inputs, velocity = _plan_inputs(w)
    found = w.stride_plan
    base = None if found is None else found.base
    if base is None or base.generation != w.generation or base.tuning is not w.tuning or base.inputs != inputs:
        base = _plan_base(w, inputs)
    elif found.velocity == velocity and base.durations.dt == w.dt:
        return found
    found = _make_plan(w, base, velocity)
    w.stride_plan = found
    return found


def _plan_base(w: LocomotionWorld, inputs: bytes) -> PlanBase:
    """A :class:`PlanBase` made from the state now (``inputs``: its part of :func:`_plan_inputs`)."""
    P, I = w.body[Body], w.body[MovementIntent]
    tuning = w.tuning.rhythm
    groups = support_groups(w)
    root = groups.root
    lay = leg_layout(w)
    walk = P.movement_speed[root] / w.body_weight()[root]
    lg = groups.body_group[w.limb_body]
    legs = np.maximum(np.bincount(lg, minlength=groups.G), 1)
    sweep = np.where(groups.single, tuning.sweep, tuning.chain_sweep) * P.step_size[root]
    active = P.speed_gait[root] & (asked_speed(w, root) > 0.0) & (np.abs(I.turn[root]) <= tuning.max_turn)
    active &= np.abs(I.strafe[root]) < np.abs(I.forward[root])
    active &= (lay.per_side >= 2) & (lay.unpaired <= tuning.mirror_tolerance)
    found = crawling(w)
    if found is not None:
        crawls = np.zeros(groups.G, bool)
        crawls[found[0]] = True
        active &= ~crawls
    knobs = WaveKnobs(tuning.retrograde_from, tuning.retrograde_fast_step, tuning.wave_fast_step, tuning.walk_froude,
                      tuning.trot_froude, tuning.walk_phase, tuning.trot_phase, tuning.window, GRAVITY)
    base = PlanBase(w.generation, w.tuning, inputs, root, groups.quad, walk, sweep, legs, lay.hip_height,
                    lay.per_side.astype(np.float64), I.forward[root] < 0.0, active, lg, knobs,
                    duration_parts(w, np.arange(w.L), w.limb_body))
    for a in (base.walk, base.sweep, base.legs, base.per_side, base.backward, base.active):
        a.setflags(write=False)  # shared by every plan made from it
    return base


def _make_plan(w: LocomotionWorld, base: PlanBase, velocity: bytes) -> StridePlan:
    """A :class:`StridePlan` made from ``base`` and the ground velocities now (``velocity``: their bits)."""
    M = w.body[Motion]
    root, lg = base.root, base.limb_group
    v = np.hypot(M.velocity[root, 0], M.velocity[root, 2])
    period, swing = _periods(w, base, v)
    lay = leg_layout(w)
    offset, window = lift_plan(v, base.walk, base.hip_height, base.per_side, base.quad, base.backward, period,
                               swing, lg, lay.front, lay.hind, ~w.is_left, base.knobs)
    plan = StridePlan(base, velocity, root[lg], period, base.active[lg], offset, window, period[lg])
    for a in (plan.limb_root, plan.group_period, plan.active, plan.offset, plan.window, plan.period):
        a.setflags(write=False)  # shared by every caller until an input changes
    return plan


def lift_schedule(w: LocomotionWorld) -> LiftSchedule | None:
    """This tick's :class:`LiftSchedule` (the clocks as they stand; nothing advances), or None where no body
    walks to the rhythm (``RhythmTuning.enabled`` off, no ``Body.speed_gait``, no limbs).

    All but the phase come from the world's :class:`StridePlan`, made once
    for as long as its inputs stay the same; the phase is read from the
    clocks at every call. The arrays are read-only.
    """
    P = w.body[Body]
    if w.L == 0 or not w.tuning.rhythm.enabled or not P.speed_gait.any():
        return None
    plan = _stride_plan(w)
    return LiftSchedule(plan.active, w.body[Motion].rhythm[plan.limb_root], plan.offset, plan.window, plan.period)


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
    if w.L == 0 or not tuning.enabled or not any_set(P.speed_gait):
        return trigger, none
    root = support_groups(w).root
    # The plan does not read the clocks: the one made here is the one lift_schedule would find after the advance.
    plan = _stride_plan(w)
    if quiet.fused():
        out, timed = np.empty(w.L, bool), np.empty(w.L, bool)
        quiet.passes().rhythm_pass(M.rhythm, root, plan.group_period, float(w.dt), plan.limb_root, plan.offset,
                                   plan.window, plan.active, trigger, dist, stretch, step_size, float(tuning.late),
                                   float(tuning.early), float(w.tuning.stepping.reach_trigger), out, timed)
        return out, timed
    M.rhythm[root] = advance_phase(M.rhythm[root], w.dt, plan.group_period)
    if not any_set(plan.active):
        return trigger, none
    sched = LiftSchedule(plan.active, M.rhythm[plan.limb_root], plan.offset, plan.window, plan.period)
    now = due(sched.phase, sched.offset, sched.window)
    urgent = trigger & ((dist > tuning.late * step_size) | (dist <= step_size)
                        | (stretch > w.tuning.stepping.reach_trigger))
    paced = urgent | (now & (dist > tuning.early * step_size))
    return np.where(sched.active, paced, trigger), sched.active & now
