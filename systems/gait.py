"""Gait: centre of mass, body tilt and body height (thesis §3.6.1-3.6.2).

- Centre of mass: weighted mean of every weighted part, the body at its origin
  and each limb at the mean of its solved root, mid and tip, recomputed every
  tick from the current weights (the original froze the total at start and
  counted only some joints).
- Pitch comes only from front-hind pairs (same-side neighbours), roll only
  from left-right pairs (a limb and its opposite), measured between the feet's
  ground contacts (a stepping foot counts at its destination), each pair's angle measured
  in the body's yaw frame with its sign from body-frame coordinates, averaged
  with the pair's mean limb weight; a pair whose height difference is under
  ``realignment_threshold`` counts as level. Roll is measured with the pitch
  taken out, so feet out of step on a slope do not read as roll. No 45° cap,
  no rounding.
- The tilt eases toward that target only while all of the body's limbs are
  planted (thesis §3.6.2; ``Body.realign_mid_step`` lifts the rule), at rate
  ``realignment_speed / body weight``; the
  height eases toward ``ride_height`` above the ground under the centre of
  mass at the same rate, every tick.
- Neither change may stretch a planted leg past ``stretch_limit`` of its reach:
  where it would, the change is shortened for that body.

Beyond the thesis (issue 7, ``Body.stable_lift``):

- Body realignment between steps (thesis §5.2): when the front of a body's
  lift-off queue is refused by the stability gate (Stepping writes the goal),
  the body is shifted on the ground plane so its centre of mass eases toward
  the centroid of the feet that will stay planted, less half the distance it
  travels over the coming swing; at rate ``realignment_speed / body weight``,
  at most the body's walking speed, and shortened with the tilt and height
  change so no planted leg is over-stretched. Only bodies that are a support
  group by themselves are shifted (not the sections of a chain).
- ``LocomotionWorld.support_margin`` ``(B,)`` metres: the signed stability
  margin of each body's support group after this tick's steps (see
  :func:`support_groups`), measured by :func:`measure_support_margin` when
  first read after this tick (Gait marks it stale every tick).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecs_loco.components import (
    Body,
    Limb,
    Motion,
    MovementIntent,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.core.gait import centre_of_mass, tilt_by_body
from ecs_loco.core.reach import max_fraction_in_annulus
from ecs_loco.core.schedule import gate_strength, required_margin
from ecs_loco.core.support import groups_intact, margin_floor, support_margin
from ecs_loco.core.vec import clamp
from ecs_loco.systems.base import LocomotionSystem

#: A pair whose tips are closer than this along the tilt axis says nothing about it (m).
MIN_SPREAD = 1e-3
#: A sway over the coming support moves the body at most this many times its walking speed.
SWAY_SPEED = 2.0
#: The stability gate holds bodies whose support group has at least this many limbs: eight
#: legs (or a chain) leave enough feet down that it rarely waits. With six (a hexapod on
#: gentle hills: stable ticks 0.921 -> 0.996) it costs 15 % of the distance, so six-legged
#: bodies are not gated by default; lower this to gate them.
STATIC_MIN_LIMBS = 7
#: Quadruped crawl (issue 7, ``Body.crawl``): single bodies of exactly four limbs whose
#: ``crawl`` switch is on are gated too, and walk a statically stable crawl (ecs_loco.systems.crawl,
#: Stepping._early_trigger/_sway).
#: A quadruped asked to turn harder than this (|MovementIntent.turn|) does not crawl: the crawl's
#: stops would make the turn stutter (a steering correction, as an autopilot's, is fine). Nor does
#: one asked to strafe as much as or more than to walk forward or back: sideways its sway runs along
#: the body's short axis (the crab's sway then doubled its path: 10.3 m walked for 5.0 m strafed),
#: and walking diagonally the mech spider's crawl crossed legs (4 ticks of 360 back and right). Nor does
#: one asked to stand: crawling, its feet settled only within 0.3 of a step of their rest.
CRAWL_MAX_TURN = 0.5


@dataclass(slots=True, eq=False)
class SupportGroups:
    """The bodies whose planted feet hold each other up, rebuilt when the world repacks.

    A creature of one body is one group. A chain of sections (a centipede:
    ``Follow``) is ONE group: its sections are joined, so every planted foot of
    the chain supports the chain's centre of mass (each section with its own
    two feet would only ever stand on a line). ``body_group`` ``(B,)`` group of
    each body; ``root`` ``(G,)`` the chain root's body row; ``slots`` ``(G, N)``
    limb rows, -1 padded (by rest angle round the body in single-body groups); ``single``
    ``(G,)`` one-body groups; ``footprint`` ``(G,)`` metres, the root's footprint;
    ``static`` ``(G,)`` groups the stability gate holds to static balance this
    tick: at least ``STATIC_MIN_LIMBS`` limbs (``many``), or a quadruped
    (``quad``: a single body of four limbs) whose ``Body.crawl`` is on and that is
    not asked to turn harder than ``CRAWL_MAX_TURN`` (a crawl's stops would
    make a turn stutter; a turning quadruped steps as without the gate). Read
    from the intents whenever asked (``tick``: when last), so it follows from
    the state alone, like everything a snapshot restores.
    """

    generation: int
    body_group: np.ndarray
    root: np.ndarray
    slots: np.ndarray
    single: np.ndarray
    footprint: np.ndarray
    static: np.ndarray
    many: np.ndarray
    quad: np.ndarray
    has_quad: bool
    tick: int

    @property
    def G(self) -> int:
        return len(self.root)


def support_groups(w) -> SupportGroups:
    """The world's :class:`SupportGroups`, cached until the next repack."""
    found = getattr(w, "_support_groups", None)
    if found is None or found.generation != w.generation:
        found = _build_support_groups(w)
        w._support_groups = found
    if found.has_quad:
        # Read from the intents at every call, not once a tick: a caller between ticks
        # must not leave the next tick a stale answer when the intents change.
        I = w.body[MovementIntent]
        root = found.root
        turning = np.abs(I.turn[root]) > CRAWL_MAX_TURN
        # Sideways the crawl would sway along the body's short axis (a crab's: twice its path);
        # and it is a walk: a quadruped asked to stand settles its feet as without it.
        turning |= (np.abs(I.strafe[root]) >= np.abs(I.forward[root])) | (asked_speed(w, root) <= 0.0)
        found.static = found.many | (found.quad & w.body[Body].crawl[found.root] & ~turning)
        found.tick = w.tick
    return found


def _build_support_groups(w) -> SupportGroups:
    roots, body_group = np.unique(w.chain_root, return_inverse=True)
    body_group = body_group.reshape(w.B)
    G = len(roots)
    sizes = np.bincount(body_group, minlength=G)
    lg = body_group[w.limb_body]
    counts = np.bincount(lg, minlength=G)
    N = int(counts.max(initial=0))
    # Limbs of a group by rest angle round their body (the body first, for chains).
    angle = np.arctan2(w.rest_tip[:, 2], w.rest_tip[:, 0]) if w.L else np.zeros(0)
    order = np.lexsort((angle, w.limb_body, lg))
    start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    slot = np.arange(w.L) - start[lg[order]]
    slots = np.full((G, N), -1, np.int64)
    slots[lg[order], slot] = order
    many = counts >= STATIC_MIN_LIMBS
    quad = (counts == 4) & (sizes == 1)
    return SupportGroups(
        generation=w.generation,
        body_group=body_group,
        root=roots.astype(np.int64),
        slots=slots,
        single=sizes == 1,
        footprint=w.footprint[roots] if G else np.zeros(0),
        static=many.copy(),
        many=many,
        quad=quad,
        has_quad=bool(np.any(quad)),
        tick=-1,
    )


def asked_speed(w, rows: np.ndarray) -> np.ndarray:
    """Ground speed ``(n,)`` m/s the intent of bodies ``rows`` asks for (what the stability gate follows).

    ``movement_speed / body weight``, times ``sprint_multiplier`` while
    sprinting, times the intent's length (at most 1). The intent, not the
    velocity: a body held back to keep its balance still means to run.
    """
    P, I = w.body[Body], w.body[MovementIntent]
    sprint = np.where(I.sprint[rows], P.sprint_multiplier[rows], 1.0)
    return P.movement_speed[rows] / w.body_weight()[rows] * sprint * np.minimum(np.hypot(I.forward[rows], I.strafe[rows]), 1.0)


def group_com(w, groups: SupportGroups) -> np.ndarray:
    """``(G, 3)`` centre of mass of each group: its bodies' ``w.com`` weighted by body plus limb weight."""
    if groups.G == w.B:  # every body its own group
        return w.com[groups.root]
    total = w.body[Weight].value + np.bincount(w.limb_body, weights=w.limb[Weight].value, minlength=w.B)
    total = np.maximum(total, 1e-12)
    num = np.zeros((groups.G, 3))
    np.add.at(num, groups.body_group, w.com * total[:, None])
    den = np.bincount(groups.body_group, weights=total, minlength=groups.G)
    return num / den[:, None]


def group_margin(w, groups: SupportGroups, g: np.ndarray, planted: np.ndarray, com_xz: np.ndarray) -> np.ndarray:
    """Signed margins ``(n,)`` of centres of mass ``com_xz`` ``(n, 2)`` over the planted feet of groups ``g`` ``(n,)``.

    ``planted`` ``(L,)`` bool says which feet count (or ``(n, N)`` per row and slot).
    """
    slots = groups.slots[g]
    valid = slots >= 0
    s = np.maximum(slots, 0)
    mask = valid & (planted[s] if planted.ndim == 1 else planted)
    pts = w.limb[TipConstraint].position[s][..., [0, 2]]
    return support_margin(pts, mask, com_xz)


#: Below this many rows :func:`group_margin_floor` runs the exact kernel alone: both
#: kernels cost mostly their fixed numpy-call overhead there, and the floor is then a
#: second call rather than a saving.
FLOOR_MIN_ROWS = 64


def group_margin_floor(w, groups: SupportGroups, g: np.ndarray, planted: np.ndarray, com_xz: np.ndarray,
                       need: np.ndarray) -> np.ndarray:
    """:func:`group_margin` where it falls short of ``need`` ``(n,)``, a lower bound that reaches it elsewhere.

    For callers that only compare the margin with ``need``: the cheap
    :func:`ecs_loco.core.support.margin_floor` settles the rows it can,
    and the exact kernel runs on the rest (on every row when there are fewer
    than ``FLOOR_MIN_ROWS``). ``result >= need`` exactly where the margin is.
    """
    slots = groups.slots[g]
    valid = slots >= 0
    s = np.maximum(slots, 0)
    mask = valid & (planted[s] if planted.ndim == 1 else planted)
    pts = w.limb[TipConstraint].position[s][..., [0, 2]]
    if len(g) < FLOOR_MIN_ROWS:
        return support_margin(pts, mask, com_xz)
    out = margin_floor(pts, mask, com_xz)
    short = np.flatnonzero(out < need)
    if short.size:
        out[short] = support_margin(pts[short], mask[short], com_xz[short])
    return out


def move_fraction(w, groups: SupportGroups, g: np.ndarray, planted: np.ndarray, com: np.ndarray,
                  moved: np.ndarray, need: np.ndarray):
    """Fraction ``(n,)`` of each move ``com -> moved`` ``(n, 2)`` of groups ``g`` that keeps the margin at ``need``.

    The margin is concave along the move (the polygon is convex), so
    interpolating between its ends is safe: 1 where the moved margin keeps the
    need, else the share of the way to where it falls to it, and a body already
    below the need may only move where the margin grows. Returns ``(t, m0, m1,
    exact0)``: ``m1`` the moved margins (a floor of them where they keep the
    need, :func:`group_margin_floor`), ``m0`` the margins now where ``exact0``
    ``(n,)`` (where the moved one falls short; elsewhere a copy of ``m1``, not a
    margin). ``planted`` as in :func:`group_margin`.
    """
    m1 = group_margin_floor(w, groups, g, planted, moved, need)
    exact0 = m1 < need
    m0 = m1.copy()
    short = np.flatnonzero(exact0)
    if short.size:
        m0[short] = group_margin(w, groups, g[short], planted, com[short])
    part = clamp((m0 - need) / np.where(m0 > m1, m0 - m1, 1.0), 0.0, 1.0)
    t = np.where(m1 >= need, 1.0, np.where(m0 > need, part, (m1 >= m0).astype(float)))
    return t, m0, m1, exact0


def measure_support_margin(w) -> np.ndarray:
    """``(B,)`` each body's group margin (m) over the feet planted now, round ``w.com``; -1e9 with no limbs."""
    if w.L == 0:
        return np.full(w.B, -1e9)
    groups = support_groups(w)
    g = np.arange(groups.G)
    m = group_margin(w, groups, g, w.limb[TipConstraint].planted, group_com(w, groups)[:, [0, 2]])
    return m[groups.body_group]


class MarginBound:
    """Lower bounds ``(G,)`` on each support group's margin, from its last two measurements.

    The margin is 1-Lipschitz in the centre of mass and never falls when a
    foot is planted, so while every foot planted at the measurement stays
    planted where it was, a margin ``m`` measured with the centre of mass at
    ``a`` bounds it from below by ``m - |COM - a|``. Two points are kept per
    group (where the centre of mass was, and where a move or a step was to
    take it), the better bound counting. Groups never measured, or whose
    feet then planted have lifted or moved since, get ``-inf``. Kept on the
    world (``w._margin_bound``) until a repack. Movement stores what it
    measures, and the stability gate the margins it let each group's last
    lift through with.
    """

    __slots__ = ("com", "generation", "limb_group", "margin", "planted", "points")

    def __init__(self, generation: int, w, groups: SupportGroups) -> None:
        self.generation = generation
        self.margin = np.full((groups.G, 2), -np.inf)
        self.com = np.zeros((groups.G, 2, 2))
        # Per limb (the check is then a few passes over (L,) columns): was it planted in
        # its group's last measurement, and where.
        self.limb_group = groups.body_group[w.limb_body]
        self.planted = np.zeros(w.L, bool)
        self.points = np.zeros((w.L, 2))

    @classmethod
    def of(cls, w, groups: SupportGroups) -> MarginBound:
        """The world's bounds, started afresh after a repack."""
        found = getattr(w, "_margin_bound", None)
        if found is None or found.generation != w.generation or found.margin.shape[0] != groups.G:
            found = w._margin_bound = cls(w.generation, w, groups)
        return found

    def lower(self, w, groups: SupportGroups, com: np.ndarray) -> np.ndarray:
        """``(G,)`` lower bounds on the margins of centres of mass ``com`` ``(G, 2)`` over the feet planted now."""
        known = np.isfinite(self.margin[:, 0])
        if not known.any():
            return np.full(groups.G, -np.inf)
        tc = w.limb[TipConstraint]
        p = tc.position
        intact = groups_intact(self.planted, tc.planted, p[:, 0], p[:, 2], self.points[:, 0], self.points[:, 1],
                               self.limb_group, groups.G)
        # Two columns, not a reduction: numpy reduces a length-2 axis slowly.
        m, c = self.margin, self.com
        bound = np.maximum(m[:, 0] - np.hypot(com[:, 0] - c[:, 0, 0], com[:, 1] - c[:, 0, 1]),
                           m[:, 1] - np.hypot(com[:, 0] - c[:, 1, 0], com[:, 1] - c[:, 1, 1]))
        return np.where(known & intact, bound, -np.inf)

    def remember(self, w, groups: SupportGroups, g: np.ndarray, a: np.ndarray, m_a: np.ndarray, b: np.ndarray,
                 m_b: np.ndarray, stays: np.ndarray | None = None) -> None:
        """Store margins ``m_a``, ``m_b`` ``(n,)`` measured at ``a``, ``b`` ``(n, 2)`` for groups ``g`` ``(n,)``.

        Over the feet planted now, or over the slots ``stays`` ``(n, N)``
        (the feet that stay planted after this tick's lifts).
        """
        if len(g) == 0:
            return
        slots = groups.slots[g]
        tc = w.limb[TipConstraint]
        limbs = slots[slots >= 0]
        self.margin[g] = np.stack([m_a, m_b], axis=1)
        self.com[g] = np.stack([a, b], axis=1)
        self.planted[limbs] = tc.planted[limbs] if stays is None else stays[slots >= 0]
        self.points[limbs] = tc.position[limbs][:, [0, 2]]


class Gait(LocomotionSystem):
    reads = (
        "Transform.*",
        "TipConstraint.position",
        "TipConstraint.planted",
        "Limb.root/mid/tip (last tick)",
        "Weight.value",
        "Body.realignment_speed",
        "Body.realignment_threshold",
        "Body.ride_height",
        "Body.stretch_limit",
        "Body.realign_mid_step",
    )
    writes = (
        "Transform.position (y; x, z when shifted over its support)",
        "Transform.pitch",
        "Transform.roll",
        "Transform.rotation",
        "LocomotionWorld.com",
        "LocomotionWorld.support_margin (marked stale: measured when read)",
    )

    def run(self, w) -> None:
        w.support_margin_stale()
        if w.B == 0:
            return
        T, P = w.body[Transform], w.body[Body]
        pos, yaw = T.position, T.yaw
        w.com = self._centre_of_mass(w)

        # Ground contacts only: a foot in the air counts where it will land.
        anchors = w.anchors() if w.L else np.zeros((0, 3))
        # Sines of each body's angles once, gathered per pair (a spider has ten pairs).
        yaw_cs = (np.cos(yaw), np.sin(yaw))
        pitch_t = self._tilt(w, anchors, yaw_cs, w.pitch_pairs, "pitch")
        roll_t = self._tilt(w, anchors, yaw_cs, w.roll_pairs, "roll", (np.cos(pitch_t), np.sin(pitch_t)))
        tc = w.limb[TipConstraint]
        lb = w.limb_body
        in_air = np.bincount(lb, weights=(~tc.planted).astype(float), minlength=w.B)
        alpha = 1.0 - np.exp(-w.dt * P.realignment_speed / w.body_weight())
        settle = np.where((in_air == 0) | P.realign_mid_step, alpha, 0.0)
        pitch1 = T.pitch + (pitch_t - T.pitch) * settle
        roll1 = T.roll + (roll_t - T.roll) * settle

        ground, hit = w.terrain.ground_at(w.com[:, 0], w.com[:, 2])
        y1 = np.where(hit, pos[:, 1] + (ground + P.ride_height - pos[:, 1]) * alpha, pos[:, 1])

        scale = np.ones(w.B)
        p1 = pos.copy()
        p1[:, 1] = y1
        shift = self._shift(w, alpha)
        if shift is not None:
            p1[:, 0] += shift[:, 0]
            p1[:, 2] += shift[:, 1]
        R1 = w.body_rotation(yaw, pitch1, roll1)
        if w.L:
            R0 = w.body_rotation(yaw, T.pitch, T.roll)
            r_min, r_max = w.reach_band(P.stretch_limit[lb])
            t = max_fraction_in_annulus(w.hips(pos, R0), w.hips(p1, R1), anchors, r_min, r_max)
            np.minimum.at(scale, lb, t)
        # A change not shortened lands exactly on its target values (and on the
        # rotation and hips already computed for them).
        whole = scale >= 1.0
        T.pitch[:] = np.where(whole, pitch1, T.pitch + (pitch1 - T.pitch) * scale)
        T.roll[:] = np.where(whole, roll1, T.roll + (roll1 - T.roll) * scale)
        pos[:, 1] = np.where(whole, y1, pos[:, 1] + (y1 - pos[:, 1]) * scale)
        T.rotation[:] = R1 if whole.all() else w.body_rotation(yaw, T.pitch, T.roll)
        if shift is not None:
            moved = np.where(whole[:, None], shift, shift * scale[:, None])
            pos[:, 0] = np.where(whole, p1[:, 0], pos[:, 0] + moved[:, 0])
            pos[:, 2] = np.where(whole, p1[:, 2], pos[:, 2] + moved[:, 1])
            # The body part of the centre of mass moved with it (the legs follow in IK).
            share = w.body[Weight].value / np.maximum(
                w.body[Weight].value + np.bincount(lb, weights=w.limb[Weight].value, minlength=w.B), 1e-12
            )
            w.com[:, 0] += moved[:, 0] * share
            w.com[:, 2] += moved[:, 1] * share
        w.support_margin_stale()

    @staticmethod
    def _shift(w, alpha: np.ndarray) -> np.ndarray | None:
        """``(B, 2)`` ground-plane shift of bodies swayed over their coming support, or None.

        Stepping leaves ``w.shift_goal`` ``(B, 2)``: where the centre of mass
        should be for the next limb of the queue to lift (NaN for bodies with
        nothing to do). The shift eases toward it, at most the body's walking
        speed, and is shortened where it would take the centre of mass below
        half the required margin of the feet planted now (unless it raises
        that margin): the margin is concave along the shift, so interpolating
        between its ends is safe.
        """
        goal = getattr(w, "shift_goal", None)
        w.shift_goal = None  # this tick's request only
        if goal is None or goal.shape != (w.B, 2):
            return None
        active = np.isfinite(goal[:, 0])
        if not np.any(active):
            return None
        P, M = w.body[Body], w.body[Motion]
        rows = np.flatnonzero(active)
        delta = goal[rows] - w.com[rows][:, [0, 2]]
        # Never back against this tick's motion: holding the body back is Movement's
        # business (it stops a body whose queue front the gate refused, and then the
        # shift may go back), and a shift that undid every move would stall the legs.
        v = M.velocity[rows][:, [0, 2]] * M.speed_scale[rows][:, None]
        vv = np.maximum((v * v).sum(1), 1e-12)
        back = np.minimum((delta * v).sum(1), 0.0) / vv
        # A crawl leans back over its hind feet before a fore leg lifts while it walks on
        # (Movement slows it; its feet land ahead at its pace, so the legs do not stall).
        crawls = _crawling_rows(w, rows)
        back = np.where(crawls, 0.0, back)
        delta = delta - back[:, None] * v
        step = delta * alpha[rows, None]
        n = np.hypot(step[:, 0], step[:, 1])
        cap = SWAY_SPEED * P.movement_speed[rows] / w.body_weight()[rows] * w.dt
        step *= np.minimum(1.0, cap / np.maximum(n, 1e-12))[:, None]
        if np.any(crawls):
            # A walking crawl never goes faster over the ground than its intent asks (this tick's
            # move plus the sway): the sway is shortened to the root t of |move + t sway| = the
            # asked speed times dt. A body asked to stand sways as fast as SWAY_SPEED allows.
            a = v * w.dt
            asked = asked_speed(w, rows) * w.dt
            bb = np.maximum((step * step).sum(1), 1e-24)
            ab = (a * step).sum(1)
            disc = np.maximum(ab * ab - bb * ((a * a).sum(1) - asked * asked), 0.0)
            t = clamp((np.sqrt(disc) - ab) / bb, 0.0, 1.0)
            step = np.where((crawls & (asked > 0.0))[:, None], step * t[:, None], step)
        groups = support_groups(w)
        g = groups.body_group[rows]
        root = groups.root[g]
        speed = asked_speed(w, root)
        strength = gate_strength(speed, P.movement_speed[root] / w.body_weight()[root], P.sprint_multiplier[root],
                                 P.speed_gait[root])
        need = 0.5 * required_margin(strength, P.stability_margin[root], groups.footprint[g])
        com = group_com(w, groups)[g][:, [0, 2]]
        planted = w.limb[TipConstraint].planted
        t, _m0, _m1, _exact = move_fraction(w, groups, g, planted, com, com + step, need)
        out = np.zeros((w.B, 2))
        out[rows] = step * t[:, None]
        return out

    @staticmethod
    def _centre_of_mass(w) -> np.ndarray:
        limb = w.limb[Limb]
        return centre_of_mass(limb.root, limb.mid, limb.tip, w.limb[Weight].value, w.limb_body, w.body[Weight].value,
                              w.body[Transform].position)

    @staticmethod
    def _tilt(w, anchors: np.ndarray, yaw_cs, pairs: np.ndarray, axis: str, pitch_cs=None) -> np.ndarray:
        """Weighted mean pair angle per body; 0 for bodies with no informative pair.

        ``yaw_cs``, ``pitch_cs``: ``(cos, sin)`` of each body's yaw and (for roll) target pitch.
        """
        if len(pairs) == 0:
            return np.zeros(w.B)
        # (A centipede section's pairs reach into the next section, whose feet may be mid-step.)
        return tilt_by_body(anchors, pairs, yaw_cs[0], yaw_cs[1], axis, w.body[Body].realignment_threshold,
                            w.limb[Weight].value, MIN_SPREAD, pitch_cs)


def _crawling_rows(w, rows: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: bodies ``rows`` that crawl this tick (see :mod:`ecs_loco.systems.crawl`)."""
    from ecs_loco.systems.crawl import crawling

    found = crawling(w)
    out = np.zeros(w.B, bool)
    if found is not None:
        out[found[1]] = True
    return out[rows]
