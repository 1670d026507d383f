"""How a step travels: its duration, its arc over the ground, and the fall of a foot left in the air.

The tip follows the arc ``lerp(lift_off, destination, s) + up·4h·s(1−s)``
(:func:`ecs_loco.core.arc.arc_point`) and lands exactly on the destination
when ``s`` reaches 1 (:func:`advance`); ``h`` is the step height, raised at
lift-off where the ground between the ends would cut through the arc, a riser
or a crest (:func:`clearing_height`). A step lasts ``limb weight /
step_speed`` seconds, divided by ``sprint_multiplier`` while sprinting
(:func:`step_duration`; with ``Body.speed_gait`` the rate follows speed
instead). Steps advance by the fixed tick, so where a foot lands does not
depend on the frame rate. A planted tip left in the air (a creature teleported
above the ground) is let go and falls straight onto the ground under it,
whatever its links (:func:`drop_unsupported`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, TipConstraint, Transform
from ecs_loco.core.arc import UP, arc_point, clearing_lift, path_samples
from ecs_loco.core.footing import swing_over_walls
from ecs_loco.core.rhythm import stance_rate
from ecs_loco.core.vec import clamp
from ecs_loco.systems.stepping import quiet
from ecs_loco.systems.support import support_groups

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["DurationParts", "advance", "clearing_floor", "clearing_height", "drop_unsupported", "duration_parts",
           "durations_at", "lift", "step_duration"]


def step_duration(w: LocomotionWorld, idx: np.ndarray, b: np.ndarray, speed: np.ndarray | None = None) -> np.ndarray:
    """Seconds ``(n,)`` the steps of limbs ``idx`` (bodies ``b``) starting now will last, at least two ticks.

    ``speed`` ``(n,)`` m/s the ground speed to time them for (default: each
    body's own, ``Motion.velocity``; the stability gate asks at the speed the
    intent asks).

    Two ticks, not one: a step lifts and advances in the same tick, so a
    one-tick step would land before any tick saw its foot in the air and its
    foot would jump between two planted samples (a weightless limb, a steep
    sprint multiplier).

    Without ``Body.speed_gait`` (the thesis's rule): ``limb weight /
    step_speed``, divided by ``sprint_multiplier`` while sprinting. With it,
    the step follows the body's ground speed ``v`` (``Motion.velocity``)
    continuously instead of the sprint flag: divided by the stance's rate
    (:func:`ecs_loco.core.rhythm.stance_rate` of ``v / v_walk``: the speed
    ratio itself for a wave gait's fixed sweep, its 0.4th power for a
    quadruped's stride of Alexander's length) to the power
    ``StepTuning.rate_exponent`` (1 for the sections of a chain, which are
    dragged after their leader and cannot take longer strides without falling
    behind it), clipped to ``[1, sprint_multiplier]``, ``v_walk =
    movement_speed / body weight``. Up to walking speed steps keep their
    duration and the duty factor is high (a slow wave gait: the stance lasts
    as long as the body takes to cover a step); above it the swing shortens
    more slowly than the stance (as biology measures it: the swing time stays
    nearly constant while the stance shortens), so strides lengthen, the
    swing takes a growing share of the stride and the duty factor falls
    toward 0.5 at a sprint, for every kind of stride (a trot for a quadruped,
    alternating tripods/tetrapods for six or eight legs), while the stability
    gate gives way to dynamic support
    (:func:`ecs_loco.core.schedule.gate_strength`). Opposite and neighbour
    links still never let all of a body's legs be in the air at once.
    """
    return durations_at(w, duration_parts(w, idx, b), b, speed)


@dataclass(slots=True, eq=False)
class DurationParts:
    """What :func:`step_duration` takes from the state other than the ground speed, for limbs ``idx`` ``(n,)``.

    ``dt`` s the tick it was made for; ``today`` ``(n,)`` s the thesis's
    duration (sprint applied); ``follows`` ``(n,)`` bool the body has
    ``Body.speed_gait``; when some row does, ``base`` ``(n,)`` s the
    unsprinted duration, ``walk`` ``(n,)`` m/s the walking speed, ``quad``
    ``(n,)`` bool a quadruped's stride, ``power`` ``(n,)`` the rate's
    exponent and ``sprint`` ``(n,)`` the sprint multiplier (None otherwise).
    Valid while the bodies' switches and speeds, the weights, the intents,
    the support groups and the tuning stay as they were.
    """

    dt: float
    today: np.ndarray
    follows: np.ndarray
    base: np.ndarray | None = None
    walk: np.ndarray | None = None
    quad: np.ndarray | None = None
    power: np.ndarray | None = None
    sprint: np.ndarray | None = None


def duration_parts(w: LocomotionWorld, idx: np.ndarray, b: np.ndarray) -> DurationParts:
    """The :class:`DurationParts` of the steps of limbs ``idx`` ``(n,)`` (bodies ``b``) starting now."""
    P = w.body[Body]
    sprint = w.body[MovementIntent].sprint[b]
    base = w.limb_weight()[idx] / P.step_speed[b]
    today = base / np.where(sprint, P.sprint_multiplier[b], 1.0)
    follows = P.speed_gait[b]
    if not follows.any():
        return DurationParts(w.dt, today, follows)
    walk = P.movement_speed[b] / w.body_weight()[b]
    groups = support_groups(w)
    gb = groups.body_group[b]
    power = np.where(groups.single[gb], w.tuning.stepping.rate_exponent, 1.0)
    return DurationParts(w.dt, today, follows, base, walk, groups.quad[gb], power, P.sprint_multiplier[b])


def durations_at(w: LocomotionWorld, parts: DurationParts, b: np.ndarray,
                 speed: np.ndarray | None = None) -> np.ndarray:
    """Seconds ``(n,)`` of the steps ``parts`` describes (bodies ``b`` ``(n,)``), at the ground speeds ``speed``
    ``(n,)`` m/s (default: each body's own): :func:`step_duration` in two halves, the first kept while it holds."""
    if parts.base is None:
        return np.maximum(parts.today, 2.0 * parts.dt)
    if speed is None:
        M = w.body[Motion]
        speed = np.hypot(M.velocity[b, 0], M.velocity[b, 2])
    walk = parts.walk
    ratio = np.where(walk > 0.0, speed / np.where(walk > 0.0, walk, 1.0), 0.0)
    rate = clamp(stance_rate(ratio, parts.quad) ** parts.power, 1.0, parts.sprint)
    return np.maximum(np.where(parts.follows, parts.base / rate, parts.today), 2.0 * parts.dt)


def clearing_height(w: LocomotionWorld, lift_off: np.ndarray, dest: np.ndarray, step_height: np.ndarray,
                    idx: np.ndarray, walls: bool = True) -> np.ndarray:
    """Arc heights ``(n,)`` at least ``step_height`` that keep the arc above the ground between its ends.

    ``lift_off``, ``dest`` ``(n, 3)`` the ends of the steps of limbs ``idx``
    ``(n,)``. The arc is sampled at ``StepTuning.arc_samples`` progress values;
    where the walkable ground near a sample (a riser between two treads, a
    crest between two slopes, a rock) stands more than ``arc_clearance`` of
    the leg's reach above the straight path, the lift is raised to clear it by
    that much (by ``AdaptiveStepTuning.swing_clearance`` with adaptive steps,
    so a foot stepping down off a ledge does not skim its lip), up to twice
    the leg's chain length. With adaptive steps the swing is also lifted over
    untraversable obstacles in its way where it can be
    (:func:`ecs_loco.core.footing.swing_over_walls`). One batched ground query
    over every lifting limb. ``walls`` False: not lifted over walls (:func:`clearing_floor`).
    """
    tuning, adaptive = w.tuning.stepping, w.tuning.adaptive_steps
    samples = tuning.arc_samples
    s = np.arange(samples + 2) / (samples + 1)
    x, y, z = path_samples(lift_off, dest, s)
    top = 2.0 * w.chain_length[idx]
    # Ground the arc could meet: under the body's height, not a bridge above it.
    body_y = w.body[Transform].position[w.limb_body[idx], 1]
    g, hit = w.terrain.ground_at(x, z, below=np.maximum(body_y[:, None], y))
    adapt = w.body[Body].adaptive_steps[w.limb_body[idx]]
    h = clearing_lift(g, hit, y, s, w.reach[idx], adapt, step_height, top, tuning.arc_clearance,
                      adaptive.swing_clearance, adaptive.swing_floor, adaptive.swing_taper)
    if walls and w.terrain.can_block() and adapt.any():
        rows = np.flatnonzero(adapt)
        footing = w.tuning.footing
        raised, _ = swing_over_walls(w.terrain, lift_off[rows], dest[rows], h[rows], top[rows],
                                     pieces=footing.swing_pieces, raises=footing.swing_raises)
        h[rows] = raised
    return h


def clearing_floor(w: LocomotionWorld, lift_off: np.ndarray, dest: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``(n,)`` m: the lift the ground between the ends of each step asks for, at most ``top``: without walls,
    :func:`clearing_height` of any step height ``h`` ``(n,)`` is ``np.maximum(h, clearing_floor(...))``, the same
    bits, so one ground query serves a step swung at several heights. ``lift_off``, ``dest`` ``(n, 3)`` world
    frame, limbs ``idx`` ``(n,)``."""
    return clearing_height(w, lift_off, dest, np.full(len(idx), -np.inf), idx, walls=False)


def lift(w: LocomotionWorld, idx: np.ndarray, duration: np.ndarray, dest: np.ndarray,
         raise_by: np.ndarray | None = None, lean: np.ndarray | None = None) -> None:
    """Start the steps of limbs ``idx`` ``(n,)`` from where they stand: ``duration`` ``(n,)`` s to ``dest`` ``(n, 3)``.

    ``raise_by`` ``(n,)``: the factor on the body's step height each arc is
    lifted by at least (a step routed over another leg), 1 when None.
    ``lean`` ``(n, 3)`` world frame: each arc's sideways lean per metre of
    lift (``TipConstraint.arc_lean``; a step routed around another leg),
    none when None.
    """
    tc = w.limb[TipConstraint]
    tc.arc_lean[idx] = 0.0 if lean is None else lean
    tc.lift_off[idx] = tc.position[idx]
    tc.destination[idx] = dest
    tc.duration[idx] = duration
    tc.progress[idx] = 0.0
    tc.planted[idx] = False
    height = w.body[Body].step_height[w.limb_body[idx]]
    if raise_by is not None:
        height = height * raise_by
    tc.arc_height[idx] = clearing_height(w, tc.position[idx], dest, height, idx)


def advance(w: LocomotionWorld) -> np.ndarray:
    """Move every tip in the air one tick along its arc; ``(L,)`` bool: the tips that landed this tick."""
    tc = w.limb[TipConstraint]
    if quiet.fused():
        landed = np.empty(w.L, bool)
        quiet.passes().advance_pass(tc.planted, tc.progress, tc.duration, tc.lift_off, tc.destination, tc.arc_height,
                                    tc.arc_lean, tc.position, float(w.dt), landed)
        return landed
    moving = ~tc.planted
    landed = np.zeros(w.L, bool)
    if moving.any():
        idx = np.flatnonzero(moving)
        s = np.minimum(tc.progress[idx] + w.dt / tc.duration[idx], 1.0)
        tc.progress[idx] = s
        tc.position[idx] = arc_point(tc.lift_off[idx], tc.destination[idx], s, tc.arc_height[idx],
                                     UP + tc.arc_lean[idx])
        done = s >= 1.0
        tc.arc_lean[idx[done]] = 0.0
        tc.planted[idx[done]] = True
        landed[idx[done]] = True
    return landed


def drop_unsupported(w: LocomotionWorld) -> None:
    """Planted tips held in the air (a creature spawned or put above the ground) drop onto it.

    A planted tip more than ``StepTuning.drop_height`` of its leg's reach above
    the walkable ground under it holds nothing up: it is let go and falls
    straight down onto that ground over a step's duration, with no arc and
    without waiting for its linked limbs (a fall is not a chosen step).
    Once the feet are down, Gait brings the body to its ride height. A tip
    with no ground under it at all (off the terrain's edge) keeps its foothold.
    """
    tc = w.limb[TipConstraint]
    planted = tc.planted
    if not planted.any():
        return
    from_y = np.maximum(tc.position[:, 1], w.body[Transform].position[w.limb_body, 1])
    g, hit = w.terrain.ground_at(tc.position[:, 0], tc.position[:, 2], below=from_y)
    drop = planted & hit & (tc.position[:, 1] - np.where(hit, g, 0.0) > w.tuning.stepping.drop_height * w.reach)
    if not drop.any():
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
