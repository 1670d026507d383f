"""Anchoring: keep each limb's target under the body, on walkable ground (thesis §3.1.1).

A target sits at its rest offset plus its gait-pattern displacement, turned by
the body's heading only (so tilting the body never drags targets about), led
by up to half a step size in the direction of travel (in proportion to speed,
and no farther than keeps it within ``LEAD_STRETCH`` of the leg's reach), and
is cast straight down onto the walkable ground there. Where no foothold is found
(off the terrain's edge, a face steeper than ``MAX_FOOTHOLD_SLOPE_DEG``, ground
beyond the leg's reach below or above the hip) the target keeps its last position and is
marked not grounded, so the leg keeps its last foothold instead of reaching
into nothing.

While the body turns, the lead includes the turn: the target is also turned
about the body's origin (the pivot Movement turns it about) ahead by an angle,
:func:`landing_lead` times the turn's share of the target's motion
(:func:`turn_share`: 1 turning in place at any rate). That angle is half the
turn over a nominal step, at most ``TURN_LAND_SPACING`` of the angle to the
foot's nearest neighbour: a turning foot's stance lasts about one step (see
``Stepping._turn_trigger``), so its range about the pivot is centred on its
rest and as narrow as the rate allows, and the closely set legs of a spider,
whose neighbours step in anti-phase, never reach into each other's room.
Walking and turning at once, the two leads add up, capped at ``TURN_LEAD`` of
a step. The gait pattern's fore-aft stagger, which phases a walk's steps, fades
out once less than half of a foot's motion is straight ahead
(:func:`stagger_fade`): turning or strafing it would only push one side's
neighbouring feet together.

Each target's foothold score (``Target.score``, ``core.foothold_score``) is
written too: the slope and reach terms every tick from the query that
anchors it, the edge-and-hole term (a ring of ground queries) refreshed for
one limb in EDGE_EVERY each tick, in turn.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, Target, Transform
from ecs_loco.core import turning
from ecs_loco.core.foothold_score import (
    edge_term,
    foothold_product,
    score_footholds,
)
from ecs_loco.core.footing import (
    foothold,
    foothold_with_normal,
    led_targets,
    rest_targets,
)
from ecs_loco.systems.base import LocomotionSystem

#: Points tried, from a target with no foothold in toward the point under its hip.
FALLBACK_SAMPLES = 8

#: The lead stops where a target would be farther than this fraction of the leg's reach from the hip.
LEAD_STRETCH = 0.85

#: Walking and turning at once, the lead is at most this fraction of a step (of arc, for the turn's part).
TURN_LEAD = 0.75
#: A turning foot lands at most this fraction of the angle to its nearest neighbour ahead of its rest...
TURN_LAND_SPACING = 0.3
#: ...and at most this fraction of a step of arc ahead (the only bound for legs with no neighbour on their body).
TURN_LAND_ARC = 0.25

#: The gait stagger is kept whole while at least this share of a foot's motion is straight ahead.
STAGGER_AHEAD = 0.5
#: A body whose sideways ground speed is at most this fraction of its speed moves straight ahead.
SIDEWAYS_EPS = 1e-6

#: A chain whose root moves across its heading by at least this share of its ground speed mostly strafes.
STRAFE_SHARE = 0.5

#: The edge term of one limb in this many is refreshed each tick.
EDGE_EVERY = 12


class Anchoring(LocomotionSystem):
    reads = (
        "Transform.position",
        "Transform.yaw",
        "Target.rest_offset",
        "Target.displacement",
        "Motion.velocity",
        "Body.step_size",
        "Body.movement_speed",
    )
    writes = ("Target.position", "Target.grounded", "Target.score", "Target.edge")

    def run(self, w) -> None:
        if w.L == 0:
            return
        T, P = w.body[Transform], w.body[Body]
        tg = w.limb[Target]
        lb = w.limb_body
        cy, sy = np.cos(T.yaw), np.sin(T.yaw)
        # Lead the targets by half a step in the direction of travel, in
        # proportion to speed, so a planted foot's range (from landing ahead
        # to a step size behind) is centred on its rest position.
        full = P.movement_speed / w.body_weight() * np.where(w.body[MovementIntent].sprint, P.sprint_multiplier, 1.0)
        M = w.body[Motion]
        velocity = M.velocity * M.speed_scale[:, None]
        lead = velocity / np.maximum(full, 1e-9)[:, None] * (0.5 * P.step_size)[:, None]
        lead = np.where((full > 1e-9)[:, None], lead, 0.0)[lb]
        hips = w.hips()
        base = rest_targets(T.position, cy, sy, lb, tg.rest_offset, tg.displacement, tg.position[:, 1])
        turns = np.any(M.yaw_rate != 0.0)
        fade = stagger_fade(w)
        if fade is not None:
            # The gait pattern's fore-aft stagger phases the steps of a walk ahead; turning or
            # strafing it only pushes neighbouring feet together on one side of the body.
            d = tg.displacement
            c, s = cy[lb], sy[lb]
            base[:, 0] -= fade * (c * d[:, 0] + s * d[:, 2])
            base[:, 2] -= fade * (-s * d[:, 0] + c * d[:, 2])
        if turns:
            lead = self._turn_lead(w, base, lead, turn_share(w))
        # No further than keeps the target in easy reach of the hip (long steps on short legs).
        x, z = led_targets(base, lead, hips, LEAD_STRETCH * w.reach)
        y, hit, normal_y = foothold_with_normal(w.terrain, x, z)
        # Ground farther below (or above) the hip than the leg reaches is no foothold.
        hip_y = hips[:, 1]
        hit &= np.abs(hip_y - y) < w.reach
        fallback = ~hit
        if np.any(fallback):
            x, y, z, hit = self._nearer_foothold(w, hips, x, y, z, hit)
        tg.grounded[:] = hit
        new = np.stack([x, y, z], axis=-1)
        tg.position[:] = np.where(hit[:, None], new, tg.position)
        self._score(w, tg, hips, normal_y, fallback)

    @staticmethod
    def _turn_lead(w, base, lead, share):
        """Leads ``(L, 3)`` with the turn added: targets turned ahead about the body origin (see the module doc).

        ``share`` ``(L,)`` is :func:`turn_share`; the turn's part of the lead is
        ``share`` times :func:`landing_lead` of angle about the pivot.
        """
        T, P = w.body[Transform], w.body[Body]
        return turning.turn_lead(base, T.position, w.limb_body, lead, share * landing_lead(w), P.step_size, TURN_LEAD)

    @staticmethod
    def _score(w, tg, hips, normal_y, fallback) -> None:
        """Write ``Target.score`` (and refresh ``Target.edge`` for this tick's share of limbs)."""
        rows = np.arange(w.tick % EDGE_EVERY, w.L, EDGE_EVERY)
        p = tg.position
        tg.edge[rows] = edge_term(w.terrain, p[rows, 0], p[rows, 2], p[rows, 1], w.reach[rows])
        score = foothold_product(normal_y, p, hips, w.reach, tg.edge)
        if np.any(fallback):
            # Targets moved in toward the hip (or kept) were not where the normal was read: score them afresh.
            r = np.flatnonzero(fallback)
            score[r], _, _ = score_footholds(w.terrain, p[r, 0], p[r, 2], hips[r], w.reach[r])
        tg.score[:] = np.where(tg.grounded, score, 0.0)

    @staticmethod
    def _nearer_foothold(w, hips, x, y, z, hit):
        """Targets with no foothold move to the farthest foothold on the way in toward their hip.

        A leg at a cliff edge or a hole then still has somewhere to step on the
        near side (so a creature can walk along an edge instead of standing on
        a leg it may not lift); where even that fails, the target stays put.
        One batched query over the missing rows times FALLBACK_SAMPLES points.
        """
        rows = np.flatnonzero(~hit)
        t = np.linspace(1.0, 0.0, FALLBACK_SAMPLES + 1)[1:][None, :]
        hx, hz = hips[rows, 0:1], hips[rows, 2:3]
        cx = hx + (x[rows, None] - hx) * t
        cz = hz + (z[rows, None] - hz) * t
        cy, ok = foothold(w.terrain, cx, cz)
        ok &= np.abs(hips[rows, 1:2] - cy) < w.reach[rows, None]
        first = np.argmax(ok, axis=1)
        found = ok[np.arange(len(rows)), first]
        r, k = rows[found], first[found]
        x, y, z, hit = x.copy(), y.copy(), z.copy(), hit.copy()
        x[r], y[r], z[r] = cx[found, k], cy[found, k], cz[found, k]
        hit[r] = True
        return x, y, z, hit


class TurnGeometry(NamedTuple):
    """Per-limb rest layout about each body's pivot, for turning (see :func:`turn_geometry`).

    ``radius`` ``(L,)`` m: the rest tip's distance from the body origin on the
    ground plane; ``spacing`` ``(L,)`` rad: the angle about the body origin from
    the rest tip to the nearest same-body neighbour's (inf without one);
    ``duration`` ``(L,)`` s: the nominal step duration (limb weight /
    step_speed); ``body_spacing`` ``(B,)``: the tightest ``spacing`` of each
    body; ``max_lead`` ``(L,)`` rad: the most :func:`landing_lead` gives;
    ``body_radius`` ``(B,)`` m: each body's largest ``radius``.
    """

    radius: np.ndarray
    spacing: np.ndarray
    duration: np.ndarray
    body_spacing: np.ndarray
    max_lead: np.ndarray
    body_radius: np.ndarray


def turn_geometry(w) -> TurnGeometry:
    """The :class:`TurnGeometry` of the world's limbs, cached until it is repacked (or the parameters change)."""
    P = w.body[Body]
    key = (w.generation, P.step_speed.tobytes(), P.step_size.tobytes(), w.limb_weight().tobytes())
    cached = getattr(w, "_turn_geometry", None)
    if cached is not None and cached[0] == key:
        return cached[1]
    rest = w.rest_tip
    angle = np.arctan2(rest[:, 0], rest[:, 2])
    nb = w.neighbours
    o = np.maximum(nb, 0)
    same = (nb >= 0) & (w.limb_body[o] == w.limb_body[:, None])
    gap = np.abs(np.angle(np.exp(1j * (angle[:, None] - angle[o]))))
    spacing = np.where(same, gap, np.inf).min(axis=1, initial=np.inf)
    body_spacing = np.full(w.B, np.inf)
    np.minimum.at(body_spacing, w.limb_body, spacing)
    radius = np.hypot(rest[:, 0], rest[:, 2])
    step = P.step_size[w.limb_body]
    max_lead = np.minimum(TURN_LAND_SPACING * spacing, TURN_LAND_ARC * step / np.maximum(radius, step))
    body_radius = np.zeros(w.B)
    np.maximum.at(body_radius, w.limb_body, radius)
    geo = TurnGeometry(radius, spacing, w.limb_weight() / P.step_speed[w.limb_body], body_spacing, max_lead,
                       body_radius)
    w._turn_geometry = (key, geo)
    return geo


def landing_lead(w) -> np.ndarray:
    """``(L,)`` angle (rad, unsigned) about the pivot by which a foot turning in place lands ahead of its rest.

    Half the turn over a nominal step (a foot's stance while turning lasts
    about a step: its neighbours, which may not be in the air with it, take
    theirs meanwhile, so its range is centred on its rest), and at most
    TURN_LAND_SPACING of the angle to its nearest neighbour and TURN_LAND_ARC
    of a step of arc (which alone bounds legs with no neighbour on their body,
    a centipede's).
    """
    M = w.body[Motion]
    geo = turn_geometry(w)
    omega = np.abs(M.yaw_rate * M.speed_scale)[w.limb_body]
    return np.minimum(0.5 * omega * geo.duration, geo.max_lead)


def strafing_chains(w) -> np.ndarray | None:
    """``(B,)`` bodies of a chain of several sections that mostly strafes, or None where there are none.

    Mostly: its root is asked to strafe, and at least STRAFE_SHARE of the
    root's ground velocity is across its heading (an autopilot's small
    steering corrections do not count). Such a chain's steps land where
    ``Stepping._landing`` keeps them clear of folding under the hip and short
    of stretching past the reach trigger (``Movement._sideways`` carries any
    strafing chain sideways, in proportion to its sideways motion).
    """
    if len(w.follow_levels) == 0:
        return None
    root = w.chain_root
    strafe = w.body[MovementIntent].strafe[root] != 0.0
    if not np.any(strafe):
        return None
    v, yaw = w.body[Motion].velocity[root], w.body[Transform].yaw[root]
    side = np.abs(np.cos(yaw) * v[:, 0] - np.sin(yaw) * v[:, 2])
    out = strafe & (side >= STRAFE_SHARE * np.hypot(v[:, 0], v[:, 2])) & (side > 0.0)
    out &= np.bincount(root, minlength=w.B)[root] > 1
    return out if np.any(out) else None


def stagger_fade(w) -> np.ndarray | None:
    """``(L,)`` fraction of each limb's gait-pattern displacement to take away, or None where none is.

    From the share of the foot's motion that is straight ahead of its body
    (the ground speed ahead over the ground speed plus the foot's speed about
    the pivot at its rest radius, as Movement asks them: before its slow-down,
    so a body held back for a tick keeps its stagger): 0 while that share is at
    least STAGGER_AHEAD, rising linearly to 1 where it is 0 (turning in place
    or strafing). Only bodies that turn or move sideways at all are touched
    (0 elsewhere, so a walk straight ahead is unchanged to the bit).
    """
    M, T = w.body[Motion], w.body[Transform]
    v = M.velocity
    ahead = np.sin(T.yaw) * v[:, 0] + np.cos(T.yaw) * v[:, 2]
    side = np.cos(T.yaw) * v[:, 0] - np.sin(T.yaw) * v[:, 2]
    speed = np.hypot(v[:, 0], v[:, 2])
    touched = (M.yaw_rate != 0.0) | (np.abs(side) > SIDEWAYS_EPS * speed + 1e-12)
    if not np.any(touched):
        return None
    # Of the motion asked for (a body held back for a tick keeps its stagger). Whole while at least
    # STAGGER_AHEAD of the motion is ahead (a walk turning gently keeps its wave), fading to none
    # turning in place or strafing.
    fade, some = turning.stagger_fade(M.yaw_rate, ahead, speed, touched, w.limb_body, turn_geometry(w).radius,
                                      STAGGER_AHEAD)
    return fade if some else None


def turn_share(w, radius=None) -> np.ndarray:
    """``(L,)`` signed share of the turn in the motion of every limb's rest foot.

    The foot's speed about the pivot (at ``radius`` ``(L,)``, by default its
    rest radius) over that speed plus the body's ground speed: 1 turning in
    place at any rate, 0 walking straight; signed as the yaw rate. Rates are
    after Movement's slow-down; the per-body terms are formed once per body.
    """
    M = w.body[Motion]
    lb = w.limb_body
    omega = M.yaw_rate * M.speed_scale
    v = np.hypot(M.velocity[:, 0], M.velocity[:, 2]) * M.speed_scale
    r = turn_geometry(w).radius if radius is None else radius
    return turning.turn_share(omega, v, lb, np.asarray(r, np.float64))
