"""The quadruped crawl's world-facing helpers (issue 7; kernels in :mod:`ecs_loco.core.crawl`).

Not a processor: Stepping decides whose turn it is and sways the body
(``Stepping._early_trigger``, ``Stepping._sway``), Movement paces a crawling
body (:func:`crawl_scale`, :func:`crawl_walk_on`). All read the same list of
crawling groups. ``Body.crawl`` switches it per body.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, TipConstraint
from ecs_loco.core import schedule
from ecs_loco.core.crawl import crawl_sequence
from ecs_loco.core.schedule import gate_strength
from ecs_loco.systems.gait import asked_speed, support_groups

#: A crawling body walks on while its waiting leg is planted at less than this share of its stretch
#: limit (walking on whatever the stretch cost the mech spider stable ticks on hills while tuning;
#: at 0.7 the crab once stood stuck turning at the course's cliff edge).
CRAWL_WALK_ON = 0.75

__all__ = ["crawl_pace", "crawl_scale", "crawl_walk_on", "crawlers", "crawling", "gated_share", "travel_sequence"]


def crawlers(w):
    """``(g, root, seq)`` of the world's four-legged groups, or None; cached until the next repack.

    Crawlers are single bodies of exactly four limbs (``SupportGroups.quad``),
    whatever their ``Body.crawl`` switch (:func:`crawling` reads it); ``g``
    ``(n,)`` group indices, ``root`` ``(n,)`` body rows, ``seq`` ``(n, 4)``
    limb rows in :data:`ecs_loco.core.crawl.CRAWL_ORDER` for walking forward.
    """
    found = getattr(w, "_crawlers", None)
    if found is not None and found[0] == w.generation:
        return found[1]
    groups = support_groups(w)
    value = None
    if groups.has_quad:
        limbs = np.bincount(groups.body_group[w.limb_body], minlength=groups.G)
        g = np.flatnonzero(groups.quad & (limbs == 4))
        if len(g):
            slots = groups.slots[g][:, :4]
            order = crawl_sequence(w.rest_tip[slots][..., [0, 2]])
            value = (g, groups.root[g], np.take_along_axis(slots, order, axis=1))
    w._crawlers = (w.generation, value)
    return value


def travel_sequence(w, root: np.ndarray, seq: np.ndarray) -> np.ndarray:
    """``(n, 4)`` limb rows of bodies ``root`` ``(n,)`` in crawl order for the way their intent points.

    ``seq`` ``(n, 4)`` is the order for walking forward. The crawl's order is
    read with the intent's direction on the ground plane as "forward"
    (strafing right, the right legs lead and take the fore legs' turns), so
    a sideways or backward crawl keeps the same statically stable sequence.
    Bodies asked to walk forward (or to stand) keep ``seq``.
    """
    I = w.body[MovementIntent]
    fwd, side = I.forward[root], I.strafe[root]
    other = (side != 0.0) | (fwd < 0.0)
    if not np.any(other):
        return seq
    k = np.flatnonzero(other)
    # Body frame: +X left, +Z forward; strafe +1 is to the right (-X).
    d = np.stack([-side[k], fwd[k]], axis=1)
    d /= np.hypot(d[:, 0], d[:, 1])[:, None]
    rest = w.rest_tip[seq[k]][..., [0, 2]]
    # Rest feet in a frame whose +Z is the direction of travel and +X its left.
    rx = rest[..., 0] * d[:, 1, None] - rest[..., 1] * d[:, 0, None]
    rz = rest[..., 0] * d[:, 0, None] + rest[..., 1] * d[:, 1, None]
    out = seq.copy()
    out[k] = np.take_along_axis(seq[k], crawl_sequence(np.stack([rx, rz], axis=-1)), axis=1)
    return out


def crawling(w):
    """``(g, root, seq, strength)`` of the groups crawling this tick, or None.

    A crawling group's body has ``crawl`` and ``stable_lift`` on, walks slowly
    enough for the stability gate (``gate_strength > 0``, from the speed its
    intent asks) and is not asked to turn (``SupportGroups.static``); ``seq``
    is in crawl order for the way it is asked to go (:func:`travel_sequence`).
    """
    found = crawlers(w)
    if found is None:
        return None
    # Not cached for the tick: a caller between ticks must not leave a stale answer for the
    # next tick when the intents change (a few numpy calls over the quadrupeds only).
    g, root, seq = found
    P = w.body[Body]
    strength = gate_strength(asked_speed(w, root), P.movement_speed[root] / w.body_weight()[root],
                             P.sprint_multiplier[root], P.speed_gait[root])
    on = P.stable_lift[root] & (strength > 0.0) & support_groups(w).static[g]
    if np.all(on):
        return g, root, travel_sequence(w, root, seq), strength
    if np.any(on):
        return g[on], root[on], travel_sequence(w, root[on], seq[on]), strength[on]
    return None


def crawl_walk_on(w, groups) -> np.ndarray:
    """``(G,)`` bool: crawling groups whose waiting leg has room to trail on (Movement lets them walk).

    A crawl's next leg may wait for the centre of mass to cross the diagonal
    of its support; the body walks on meanwhile (at ``CRAWL_HOLD_SCALE``, and
    only where the move brings it over) while that leg is planted at less
    than ``CRAWL_WALK_ON`` of its stretch limit, so the crossing does not
    stretch it to the end of its reach; past that the body stands while Gait
    sways it (as a held body outside a crawl).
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
    hips = w.hips()[rows]
    limit = P.stretch_limit[w.limb_body[rows]] * w.reach[rows]
    room = np.hypot(*(hips - tc.position[rows])[:, [0, 2]].T) < CRAWL_WALK_ON * limit
    out[groups.body_group[w.limb_body[rows[room]]]] = True
    return out


def crawl_scale(w, scale: np.ndarray) -> np.ndarray:
    """``scale`` ``(B,)`` (Movement's share of the move) capped at ``CRAWL_SCALE`` for crawling bodies.

    A crawling body walks at ``CRAWL_SCALE`` of its intent's speed (1.0 now:
    its short swings keep the pace), eased back to the full speed as the gate
    gives way (``gate_strength`` 1 gives the cap, 0 none). Movement's margin
    rule may slow it further while a leg is in the air or waits for support.
    """
    found = crawling(w)
    if found is None:
        return scale
    _, root, _, strength = found
    out = scale.copy()
    out[root] = np.minimum(out[root], crawl_pace(strength))
    return out


def crawl_pace(strength: np.ndarray) -> np.ndarray:
    """``(n,)`` share of the intent's speed a crawl walks at, for gate strengths ``strength`` ``(n,)``."""
    return 1.0 - strength * (1.0 - schedule.CRAWL_SCALE)


def gated_share(w, b: np.ndarray) -> np.ndarray:
    """``(n,)`` share of bodies ``b``'s motion the stability gate counts over a step (``Motion.speed_scale``).

    0 for a crawling body: Movement slows it during the swing so the feet
    left down keep holding it (``Movement._stability_scale``), so its lift
    needs only the margin it has now; a lift that also had to hold the
    whole step's travel would wait for ever at any pace (a fore leg's support
    is the diagonal the body walks toward).
    """
    share = w.body[Motion].speed_scale[b]
    found = crawling(w) if crawlers(w) is not None else None
    if found is None:
        return share
    mine = np.zeros(w.B, bool)
    mine[found[1]] = True
    return np.where(mine[b], 0.0, share)

