"""Anchoring's two batched passes: where each limb's target goes, and how good a foothold it is.

:func:`place_targets` is the placement and the ground cast (rest offset, gait
displacement, heading, walk and turn leads, stagger fades, the cast under the
led target, the reach check); :func:`score_targets` the foothold score of the
placed targets (the edge-and-hole term of one limb in ``every``, the slope and
reach terms of all); :func:`settle_missed` the ticks where some target found no
foothold (those move in toward the hip, :func:`nearer_footholds`, and are scored
where they end up). Both fill arrays the caller made. Their numpy references
are the compositions of the kernels that hold each rule (:mod:`ecs_loco.core.footing`,
:mod:`ecs_loco.core.turning`, :mod:`ecs_loco.core.foothold_score`), so each rule
keeps one numpy source; the compiled twins
(:mod:`ecs_loco.core.compiled.anchor`) run each pass as one loop over the limbs
on a ground that is a bare heightfield (the ground's optional member
``bare_heightfield``, :mod:`ecs_loco.core.ground`), and any other ground takes
the references.

Batch contract: per-body arrays ``(B,)`` (points ``(B, 3)``), per-limb arrays
``(L,)`` (points ``(L, 3)``), world frame; ``limb_body`` ``(L,)`` int maps limbs
to bodies.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ecs_loco.core import jit, turning
from ecs_loco.core.foothold_score import DEFAULT_TERMS, ScoreTerms, edge_term, foothold_product, score_footholds
from ecs_loco.core.footing import fade_stagger, foothold, foothold_with_normal, led_targets, rest_targets, walk_leads
from ecs_loco.core.vec import any_set, where_rows

if TYPE_CHECKING:
    from ecs_loco.core.ground import Ground

__all__ = ["PlaceKnobs", "SIDEWAYS_EPS", "SIDEWAYS_FLOOR", "check_place_args", "check_score_args",
           "check_settle_args", "nearer_footholds", "place_targets", "score_targets", "settle_missed"]

#: A body whose sideways ground speed is at most this fraction of its speed moves straight ahead
#: (a round-off guard, not a behaviour knob).
SIDEWAYS_EPS = 1e-6
#: Metres/second of sideways speed that count as none whatever the speed (the same guard's floor).
SIDEWAYS_FLOOR = 1e-12


class PlaceKnobs(NamedTuple):
    """The numbers :func:`place_targets` reads (``AnchoringTuning`` and ``FootingTuning`` fields).

    ``lead_stretch``: the lead stops where a target would be farther than this fraction of the reach from
    the hip; ``turn_lead``: walking and turning, the lead is at most this fraction of a step;
    ``stagger_ahead``: the share of a foot's motion straight ahead from which the stagger is kept whole;
    ``max_slope_deg``: the steepest foothold (degrees from level).
    """

    lead_stretch: float
    turn_lead: float
    stagger_ahead: float
    max_slope_deg: float


_BODY = ("position", "cos_yaw", "sin_yaw", "ground_speed", "velocity", "speed_scale", "yaw_rate", "movement_speed",
         "weight", "sprint", "sprint_multiplier", "step_size")
_LIMB = ("rest_offset", "displacement", "height", "hips", "reach", "radius", "duration", "max_lead", "new", "hit",
         "normal_y")


def check_place_args(args: tuple) -> None:
    """Raise ValueError naming the first argument of :func:`place_targets` (positional ``args``, terrain
    first) whose leading length is not its bodies' or limbs' count, and IndexError for a limb of no body."""
    B, L = len(args[1]), len(args[13])
    for name, a in zip(_BODY, args[1:13]):
        if len(a) != B:
            raise ValueError(f"{name} must have one row per body ({B}), got shape {np.shape(a)}")
    per_limb = dict(zip(_LIMB, args[14:22] + args[24:27]))
    fade = args[22]
    if fade is not None:
        per_limb["rhythm_fade"] = fade
    for name, a in per_limb.items():
        if len(a) != L:
            raise ValueError(f"{name} must have one row per limb ({L}), got shape {np.shape(a)}")
    for name, a in (("position", args[1]), ("velocity", args[5]), ("rest_offset", args[14]),
                    ("displacement", args[15]), ("hips", args[17]), ("new", args[24])):
        if np.ndim(a) != 2 or np.shape(a)[1] != 3:
            raise ValueError(f"{name} must be points (n, 3), got shape {np.shape(a)}")
    for name, a in (("targets", args[27]), ("grounded", args[28]), ("edge", args[29]), ("score", args[30])):
        if len(a) != L:
            raise ValueError(f"{name} must have one row per limb ({L}), got shape {np.shape(a)}")
    check_score_args(args[27], args[17], args[18], args[26], args[28], args[31], args[32], args[29], args[30])
    lb = args[13]
    if L and (lb.min() < 0 or lb.max() >= B):
        raise IndexError(f"limb_body must index the {B} bodies, got values from {lb.min()} to {lb.max()}")


@jit.twinned
def place_targets(terrain: Ground, position: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray,
                  ground_speed: np.ndarray, velocity: np.ndarray, speed_scale: np.ndarray, yaw_rate: np.ndarray,
                  movement_speed: np.ndarray, weight: np.ndarray, sprint: np.ndarray, sprint_multiplier: np.ndarray,
                  step_size: np.ndarray, limb_body: np.ndarray, rest_offset: np.ndarray, displacement: np.ndarray,
                  height: np.ndarray, hips: np.ndarray, reach: np.ndarray, radius: np.ndarray, duration: np.ndarray,
                  max_lead: np.ndarray, rhythm_fade: np.ndarray | None, knobs: PlaceKnobs, new: np.ndarray,
                  hit: np.ndarray, normal_y: np.ndarray, targets: np.ndarray, grounded: np.ndarray, edge: np.ndarray,
                  score: np.ndarray, start: int, every: int, terms: ScoreTerms) -> tuple:
    """Place every limb's target, cast it onto the ground and, where all found a foothold, write and score them.

    Returns ``(new, hit, normal_y, targets, grounded, edge, score, missed)``, the arrays it filled.

    Bodies ``(B,)``: ``position`` ``(B, 3)``, the yaw's ``cos_yaw``/``sin_yaw``, ``ground_speed`` (m/s, the
    plan-view length of ``velocity`` ``(B, 3)``, before ``speed_scale``), ``yaw_rate`` (rad/s), and
    :func:`ecs_loco.core.footing.walk_leads`'s ``movement_speed``, ``weight``, ``sprint``,
    ``sprint_multiplier``, ``step_size``. Limbs ``(L,)``: ``rest_offset``, ``displacement`` ``(L, 3)`` body
    frame, the target's last ``height``, ``hips`` ``(L, 3)``, ``reach`` (m), the turn geometry's ``radius``,
    ``duration`` and ``max_lead`` (:func:`ecs_loco.core.turning.turn_lead_angle`), and ``rhythm_fade``, the
    share of the stagger the stride rhythm takes away (None: none).

    The target: rest plus displacement turned by the yaw (:func:`rest_targets`), less the share of the
    displacement the stagger fade takes away (the larger of :func:`ecs_loco.core.turning.stagger_fade`'s, for
    bodies that turn or move sideways, and ``rhythm_fade``), led by the walk lead (:func:`walk_leads`) and,
    while a body turns, the turn (:func:`ecs_loco.core.turning.turn_lead`, at most ``knobs.turn_lead`` of a
    step), no farther than ``knobs.lead_stretch`` of the reach from the hip (:func:`led_targets`), then cast
    from a reach over the hip (:func:`foothold_with_normal`); ground as far from the hip as the reach is no
    foothold. Into ``new`` ``(L, 3)`` the led target at the ground's height, ``hit`` ``(L,)`` bool whether it
    is a foothold, ``normal_y`` ``(L,)`` the up component of the ground's normal there (1 on a raised top);
    ``missed``: whether any target found no foothold. Where none missed (the common case), the targets
    are written too: ``targets`` ``(L, 3)`` (``Target.position``, whose y ``height`` may be a view of) the
    new targets, ``grounded`` ``(L,)`` all True, and ``edge``, ``score`` ``(L,)`` by :func:`score_targets`
    (rows ``start::every`` of the edge term refreshed, ``terms`` the score's). Where some missed, those four
    are left as they were, for the caller's fallback.

    Raises:
        ValueError: an array whose length is not its bodies' or limbs' count, points not ``(n, 3)``,
            ``every`` < 1 or ``start`` < 0.
        IndexError: a ``limb_body`` entry that is no body's.
    """
    check_place_args((terrain, position, cos_yaw, sin_yaw, ground_speed, velocity, speed_scale, yaw_rate,
                      movement_speed, weight, sprint, sprint_multiplier, step_size, limb_body, rest_offset,
                      displacement, height, hips, reach, radius, duration, max_lead, rhythm_fade, knobs, new, hit,
                      normal_y, targets, grounded, edge, score, start, every, terms))
    lb = limb_body
    lead = walk_leads(velocity, speed_scale, movement_speed, weight, sprint, sprint_multiplier, step_size, lb)
    base = rest_targets(position, cos_yaw, sin_yaw, lb, rest_offset, displacement, height)
    fade = _stagger_fade(cos_yaw, sin_yaw, ground_speed, velocity, yaw_rate, lb, radius, knobs.stagger_ahead)
    if rhythm_fade is not None:
        fade = rhythm_fade if fade is None else np.maximum(fade, rhythm_fade)
    if fade is not None:
        # The gait pattern's fore-aft stagger phases the steps of a walk ahead; turning or
        # strafing it only pushes neighbouring feet together on one side of the body.
        fade_stagger(base, fade, cos_yaw, sin_yaw, lb, displacement)
    if any_set(yaw_rate != 0.0):
        angle = turning.turn_lead_angle(yaw_rate * speed_scale, ground_speed * speed_scale, lb, radius, duration,
                                        max_lead)
        lead = turning.turn_lead(base, position, lb, lead, angle, step_size, knobs.turn_lead)
    # No further than keeps the target in easy reach of the hip (long steps on short legs).
    x, z = led_targets(base, lead, hips, knobs.lead_stretch * reach)
    # Cast from a leg's reach over the hip (no foot stands higher), not from the sky: a bridge or a
    # ceiling overhead is no foothold.
    hip_y = hips[:, 1]
    y, ok, ny = foothold_with_normal(terrain, x, z, max_slope_deg=knobs.max_slope_deg, below=hip_y + reach)
    # Ground farther below (or above) the hip than the leg reaches is no foothold.
    ok &= np.abs(hip_y - y) < reach
    new[:, 0], new[:, 1], new[:, 2] = x, y, z
    hit[:] = ok
    normal_y[:] = ny
    missed = not bool(ok.all())
    if not missed:
        targets[:] = new
        grounded[:] = True
        score_targets(terrain, targets, hips, reach, normal_y, grounded, start, every, edge, score, terms=terms)
    return new, hit, normal_y, targets, grounded, edge, score, missed


def _stagger_fade(cos_yaw, sin_yaw, speed, velocity, yaw_rate, limb_body, radius, stagger_ahead):
    """``(L,)`` share of the stagger to take away for turning or moving sideways, or None where there is none.

    Only bodies that turn or move sideways at all fade (so a walk straight ahead is unchanged to the bit); of
    the motion asked for (before Movement's slow-down, so a body held back for a tick keeps its stagger).
    """
    v = velocity
    ahead = sin_yaw * v[:, 0] + cos_yaw * v[:, 2]
    side = cos_yaw * v[:, 0] - sin_yaw * v[:, 2]
    touched = (yaw_rate != 0.0) | (np.abs(side) > SIDEWAYS_EPS * speed + SIDEWAYS_FLOOR)
    if not any_set(touched):
        return None
    fade, some = turning.stagger_fade(yaw_rate, ahead, speed, touched, limb_body, radius, stagger_ahead)
    return fade if some else None


def check_score_args(position: np.ndarray, hips: np.ndarray, reach: np.ndarray, normal_y: np.ndarray,
                     grounded: np.ndarray, start: int, every: int, edge: np.ndarray, score: np.ndarray) -> None:
    """Raise ValueError naming the first argument of :func:`score_targets` that does not fit (see there)."""
    L = len(position)
    for name, a in (("hips", hips), ("reach", reach), ("normal_y", normal_y), ("grounded", grounded),
                    ("edge", edge), ("score", score)):
        if len(a) != L:
            raise ValueError(f"{name} must have one row per target ({L}), got shape {np.shape(a)}")
    for name, a in (("position", position), ("hips", hips)):
        if np.ndim(a) != 2 or np.shape(a)[1] != 3:
            raise ValueError(f"{name} must be points (n, 3), got shape {np.shape(a)}")
    if every < 1 or start < 0:
        raise ValueError(f"start must be at least 0 and every at least 1, got start={start!r}, every={every!r}")


@jit.twinned
def score_targets(terrain: Ground, position: np.ndarray, hips: np.ndarray, reach: np.ndarray, normal_y: np.ndarray,
                  grounded: np.ndarray, start: int, every: int, edge: np.ndarray, score: np.ndarray, *,
                  terms: ScoreTerms = DEFAULT_TERMS) -> tuple[np.ndarray, np.ndarray]:
    """The foothold scores ``score`` ``(L,)`` of targets at ``position`` ``(L, 3)``, refreshing ``edge``; returns
    ``(edge, score)``.

    ``edge`` ``(L,)`` is each target's edge-and-hole term (:func:`edge_term`); the rows ``start``,
    ``start + every``, ... are refreshed from the ground here, the others kept. ``score`` is the slope
    term of ``normal_y`` times the reach term of the target for ``hips`` ``(L, 3)`` and ``reach`` times
    ``edge`` (:func:`foothold_product`), 0 where not ``grounded``.

    Raises:
        ValueError: an array whose length is not the targets' count, ``every`` < 1 or ``start`` < 0.
    """
    check_score_args(position, hips, reach, normal_y, grounded, start, every, edge, score)
    L = len(position)
    rows = np.arange(start, L, every)
    p = position
    edge[rows] = edge_term(terrain, p[rows, 0], p[rows, 2], p[rows, 1], reach[rows], terms=terms)
    s = foothold_product(normal_y, p, hips, reach, edge, terms=terms)
    score[:] = np.where(grounded, s, 0.0)
    return edge, score


def nearer_footholds(terrain: Ground, hips: np.ndarray, reach: np.ndarray, x: np.ndarray, y: np.ndarray,
                     z: np.ndarray, hit: np.ndarray, samples: int,
                     max_slope_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Targets with no foothold moved to the farthest foothold on the way in toward their hip.

    Targets ``(x, y, z)`` ``(L,)`` (world frame), ``hit`` ``(L,)`` whether each is a foothold; ``hips``
    ``(L, 3)``, ``reach`` ``(L,)`` m. Each target not ``hit`` tries ``samples`` points from the target in
    toward the point under its hip (the first ``(samples - 1) / samples`` of the way out, the last under the
    hip), and takes the first that is a foothold (:func:`ecs_loco.core.footing.foothold`, no steeper than
    ``max_slope_deg``) within ``reach`` of the hip's height. A leg at a cliff edge or a hole then still has
    somewhere to step on the near side (a creature walks along an edge instead of standing on a leg it may
    not lift); where even that fails, the target stays put. Returns new ``(x, y, z, hit)``, the inputs
    untouched. One batched query over the missing rows times ``samples`` points.
    """
    rows = np.flatnonzero(~hit)
    t = np.linspace(1.0, 0.0, samples + 1)[1:][None, :]
    hx, hz = hips[rows, 0:1], hips[rows, 2:3]
    cx = hx + (x[rows, None] - hx) * t
    cz = hz + (z[rows, None] - hz) * t
    cy, ok = foothold(terrain, cx, cz, max_slope_deg=max_slope_deg, below=(hips[rows, 1] + reach[rows])[:, None])
    ok &= np.abs(hips[rows, 1:2] - cy) < reach[rows, None]
    first = np.argmax(ok, axis=1)
    found = ok[np.arange(len(rows)), first]
    r, k = rows[found], first[found]
    x, y, z, hit = x.copy(), y.copy(), z.copy(), hit.copy()
    x[r], y[r], z[r] = cx[found, k], cy[found, k], cz[found, k]
    hit[r] = True
    return x, y, z, hit


def check_settle_args(hips: np.ndarray, reach: np.ndarray, new: np.ndarray, hit: np.ndarray, normal_y: np.ndarray,
                      targets: np.ndarray, grounded: np.ndarray, edge: np.ndarray, score: np.ndarray, start: int,
                      every: int, samples: int) -> None:
    """Raise ValueError naming the first argument of :func:`settle_missed` that does not fit (see there)."""
    L = len(targets)
    for name, a in (("new", new), ("hit", hit)):
        if len(a) != L:
            raise ValueError(f"{name} must have one row per target ({L}), got shape {np.shape(a)}")
    if np.ndim(new) != 2 or np.shape(new)[1] != 3:
        raise ValueError(f"new must be points (n, 3), got shape {np.shape(new)}")
    if samples < 1:
        raise ValueError(f"samples must be at least 1, got {samples!r}")
    check_score_args(targets, hips, reach, normal_y, grounded, start, every, edge, score)


@jit.twinned
def settle_missed(terrain: Ground, hips: np.ndarray, reach: np.ndarray, new: np.ndarray, hit: np.ndarray,
                  normal_y: np.ndarray, targets: np.ndarray, grounded: np.ndarray, edge: np.ndarray,
                  score: np.ndarray, start: int, every: int, samples: int, max_slope_deg: float,
                  terms: ScoreTerms) -> tuple:
    """The rest of a tick where :func:`place_targets` left some target without a foothold.

    ``new``, ``hit``, ``normal_y`` ``(L,)`` (``new`` ``(L, 3)``, world frame) are :func:`place_targets`'s
    cast; ``hips`` ``(L, 3)``, ``reach`` ``(L,)`` m as there. The targets not ``hit`` move in toward their
    hip (:func:`nearer_footholds`, ``samples`` points, footholds no steeper than ``max_slope_deg``): ``new``
    and ``hit`` are updated in place to where they end up. Then ``targets`` ``(L, 3)`` become ``new`` where
    ``hit`` (the rest keep their place), ``grounded`` ``(L,)`` is ``hit``, and ``edge``, ``score`` ``(L,)``
    are :func:`score_targets`'s (rows ``start::every`` of the edge term refreshed, ``terms`` the score's);
    the score of each target that missed its cast is then taken afresh where it stands
    (:func:`ecs_loco.core.foothold_score.score_footholds`: the normal it was scored with was read where
    the cast missed), 0 where it found no foothold. Returns ``(new, hit, targets, grounded, edge, score)``.

    Raises:
        ValueError: an array whose length is not the targets' count, ``new`` not ``(L, 3)``, ``samples`` < 1,
            ``every`` < 1 or ``start`` < 0.
    """
    check_settle_args(hips, reach, new, hit, normal_y, targets, grounded, edge, score, start, every, samples)
    fallback = ~hit
    x, y, z, found = nearer_footholds(terrain, hips, reach, new[:, 0], new[:, 1], new[:, 2], hit, samples,
                                      max_slope_deg)
    new[:, 0], new[:, 1], new[:, 2] = x, y, z
    hit[:] = found
    grounded[:] = found
    targets[:] = where_rows(found, new, targets)
    score_targets(terrain, targets, hips, reach, normal_y, grounded, start, every, edge, score, terms=terms)
    r = np.flatnonzero(fallback)
    p = targets
    s, _, _ = score_footholds(terrain, p[r, 0], p[r, 2], hips[r], reach[r], terms=terms)
    score[r] = np.where(grounded[r], s, 0.0)
    return new, hit, targets, grounded, edge, score
