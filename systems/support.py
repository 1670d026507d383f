"""Support groups and their stability margins: what Stepping, Movement, Gait and the crawl share.

Not a processor. A support group is a set of bodies whose planted feet hold
each other up (:class:`SupportGroups`); its margin is the signed distance of
its centre of mass inside the ground-plane polygon of those feet
(:func:`ecs_loco.core.support.support_margin`). The stability gate measures
the margins a lift would leave, Movement the margins a move would leave, Gait
the margins a sway would leave, and :class:`MarginBound` remembers the last
measurements so a move that cannot fall short is not measured again.

The world keeps two caches here, both rebuilt after a repack:
``LocomotionWorld.support_groups`` (:func:`support_groups`) and
``LocomotionWorld.margin_bound`` (:meth:`MarginBound.of`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, MovementIntent, TipConstraint, Weight
from ecs_loco.core.crawl import crawl_admitted
from ecs_loco.core.schedule import asked_gate_strength
from ecs_loco.core.support import groups_intact, margin_floor, support_margin
from ecs_loco.core.vec import clamp
from ecs_loco.systems.intent import asked_speed

if TYPE_CHECKING:  # annotations only: resources imports this module (for the support margin)
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = [
    "FLOOR_MIN_ROWS",
    "MarginBound",
    "SupportGroups",
    "body_gate_strength",
    "group_com",
    "group_margin",
    "group_margin_floor",
    "measure_support_margin",
    "move_fraction",
    "support_groups",
]

#: Below this many rows :func:`group_margin_floor` runs the exact kernel alone: both
#: kernels cost mostly their fixed numpy-call overhead there, and the floor is then a
#: second call rather than a saving. A performance threshold: either way the answer
#: compares with the need exactly as the margin does.
FLOOR_MIN_ROWS = 64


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
    tick: at least ``GateTuning.static_min_limbs`` limbs (``many``; the value
    built with is ``min_limbs``), or a quadruped (``quad``: a single body of
    four limbs) whose ``Body.crawl`` is on and whose intent admits the crawl
    (:func:`ecs_loco.core.crawl.crawl_admitted`). ``static`` is checked against the
    intents whenever asked, so it follows from the state alone, like everything
    a snapshot restores; ``static_from`` is the tuning and the bits of the
    columns it was last worked out from (:func:`_static_inputs`): it is worked
    out again only when one of them changed.
    """

    generation: int
    min_limbs: int
    body_group: np.ndarray
    root: np.ndarray
    slots: np.ndarray
    single: np.ndarray
    footprint: np.ndarray
    static: np.ndarray
    many: np.ndarray
    quad: np.ndarray
    has_quad: bool
    static_from: tuple | None = None

    @property
    def G(self) -> int:
        """Number of groups."""
        return len(self.root)


def support_groups(w: LocomotionWorld) -> SupportGroups:
    """The world's :class:`SupportGroups` (``w.support_groups``), rebuilt after a repack or a tuning change."""
    found = w.support_groups
    min_limbs = w.tuning.gate.static_min_limbs
    if found is None or found.generation != w.generation or found.min_limbs != min_limbs:
        found = _build_support_groups(w, min_limbs)
        w.support_groups = found
    if found.has_quad:
        # Checked against the intents at every call, not once a tick: a caller between ticks (or a
        # game's system between ours) must not leave a stale answer when the intents change.
        inputs = _static_inputs(w)
        if found.static_from is None or found.static_from[0] is not w.tuning or found.static_from[1] != inputs:
            I = w.body[MovementIntent]
            root = found.root
            P = w.body[Body]
            slow = w.tuning.rhythm.crawl_below * P.movement_speed[root] / w.body_weight()[root]
            admitted = crawl_admitted(I.turn[root], I.strafe[root], I.forward[root], asked_speed(w, root),
                                      w.tuning.crawl.max_turn, np.where(P.speed_gait[root], slow, np.inf))
            found.static = found.many | (found.quad & w.body[Body].crawl[found.root] & admitted)
            found.static.setflags(write=False)  # handed to every caller until an input changes
            found.static_from = (w.tuning, inputs)
    return found


def _static_inputs(w: LocomotionWorld) -> bytes:
    """The bits of every column :attr:`SupportGroups.static` is worked out from (intents, speeds, switches, weights)."""
    P, I = w.body[Body], w.body[MovementIntent]
    columns = (I.turn, I.strafe, I.forward, I.sprint, P.movement_speed, P.sprint_multiplier, P.speed_gait, P.crawl,
               w.body[Weight].value)
    return b"".join([c.tobytes() for c in columns])


def _build_support_groups(w, min_limbs: int) -> SupportGroups:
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
    many = counts >= min_limbs
    quad = (counts == 4) & (sizes == 1)
    return SupportGroups(
        generation=w.generation,
        min_limbs=min_limbs,
        body_group=body_group,
        root=roots.astype(np.int64),
        slots=slots,
        single=sizes == 1,
        footprint=w.footprint[roots] if G else np.zeros(0),
        static=many.copy(),
        many=many,
        quad=quad,
        has_quad=bool(quad.any()),
    )


def body_gate_strength(w: LocomotionWorld, rows: np.ndarray) -> np.ndarray:
    """``(n,)`` in [0, 1]: the stability gate's strength for bodies ``rows`` at the speed their intent asks.

    :func:`ecs_loco.core.schedule.gate_strength` of :func:`asked_speed`, with
    walking speed ``movement_speed / body weight``, in one pass
    (:func:`ecs_loco.core.schedule.asked_gate_strength`).
    """
    P, I = w.body[Body], w.body[MovementIntent]
    return asked_gate_strength(np.asarray(rows), np.hypot(I.forward, I.strafe), I.sprint, P.movement_speed,
                               P.sprint_multiplier, w.body_weight(), P.speed_gait)


def group_com(w: LocomotionWorld, groups: SupportGroups) -> np.ndarray:
    """``(G, 3)`` centre of mass of each group: its bodies' ``w.com`` weighted by body plus limb weight."""
    if groups.G == w.B:  # every body its own group
        return w.com[groups.root]
    total = w.body[Weight].value + np.bincount(w.limb_body, weights=w.limb[Weight].value, minlength=w.B)
    total = np.maximum(total, 1e-12)
    num = np.zeros((groups.G, 3))
    np.add.at(num, groups.body_group, w.com * total[:, None])
    den = np.bincount(groups.body_group, weights=total, minlength=groups.G)
    return num / den[:, None]


def _feet(w, groups: SupportGroups, g: np.ndarray, planted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(pts, mask)``: the ground-plane tips ``(n, N, 2)`` of groups ``g`` and which of them count."""
    slots = groups.slots[g]
    valid = slots >= 0
    s = np.maximum(slots, 0)
    mask = valid & (planted[s] if planted.ndim == 1 else planted)
    return w.limb[TipConstraint].position[s][..., [0, 2]], mask


def group_margin(w: LocomotionWorld, groups: SupportGroups, g: np.ndarray, planted: np.ndarray,
                 com_xz: np.ndarray) -> np.ndarray:
    """Signed margins ``(n,)`` of centres of mass ``com_xz`` ``(n, 2)`` over the planted feet of groups ``g`` ``(n,)``.

    ``planted`` ``(L,)`` bool says which feet count (or ``(n, N)`` per row and slot).
    """
    pts, mask = _feet(w, groups, g, planted)
    return support_margin(pts, mask, com_xz)


def group_margin_floor(w: LocomotionWorld, groups: SupportGroups, g: np.ndarray, planted: np.ndarray,
                       com_xz: np.ndarray, need: np.ndarray) -> np.ndarray:
    """:func:`group_margin` where it falls short of ``need`` ``(n,)``, a lower bound that reaches it elsewhere.

    For callers that only compare the margin with ``need``: the cheap
    :func:`ecs_loco.core.support.margin_floor` settles the rows it can,
    and the exact kernel runs on the rest (on every row when there are fewer
    than ``FLOOR_MIN_ROWS``). ``result >= need`` exactly where the margin is.
    """
    pts, mask = _feet(w, groups, g, planted)
    if len(g) < FLOOR_MIN_ROWS:
        return support_margin(pts, mask, com_xz)
    out = margin_floor(pts, mask, com_xz)
    short = np.flatnonzero(out < need)
    if short.size:
        out[short] = support_margin(pts[short], mask[short], com_xz[short])
    return out


def move_fraction(w: LocomotionWorld, groups: SupportGroups, g: np.ndarray, planted: np.ndarray, com: np.ndarray,
                  moved: np.ndarray, need: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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


def measure_support_margin(w: LocomotionWorld) -> np.ndarray:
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
    world (``w.margin_bound``) until a repack. Movement stores what it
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
    def of(cls, w: LocomotionWorld, groups: SupportGroups) -> MarginBound:
        """The world's bounds (``w.margin_bound``), started afresh after a repack."""
        found = w.margin_bound
        if found is None or found.generation != w.generation or found.margin.shape[0] != groups.G:
            found = w.margin_bound = cls(w.generation, w, groups)
        return found

    def lower(self, w: LocomotionWorld, groups: SupportGroups, com: np.ndarray) -> np.ndarray:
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

    def remember(self, w: LocomotionWorld, groups: SupportGroups, g: np.ndarray, a: np.ndarray, m_a: np.ndarray,
                 b: np.ndarray, m_b: np.ndarray, stays: np.ndarray | None = None) -> None:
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
