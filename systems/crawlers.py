"""Who crawls: the four-legged bodies (:func:`crawlers`) and which of them crawl this tick (:func:`crawling`).

The quadruped crawl's rules (:mod:`ecs_loco.systems.crawl`) start from here:
a single body of exactly four limbs, its legs in crawl order for the way its
intent points (:func:`travel_sequence`), crawling while ``Body.crawl`` and
``stable_lift`` are on, the stability gate holds it (``gate_strength > 0``)
and its intent admits the crawl. Every name here is importable from
:mod:`ecs_loco.systems.crawl` too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, MovementIntent
from ecs_loco.core.crawl import crawl_sequence
from ecs_loco.systems.support import body_gate_strength, support_groups

if TYPE_CHECKING:  # annotations only: this module is imported below resources (by the support margin)
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["crawlers", "crawling", "crawling_rows", "travel_sequence"]


def crawlers(w: LocomotionWorld) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(g, root, seq)`` of the world's four-legged groups, or None; cached (``w.crawlers``) until a repack.

    Crawlers are single bodies of exactly four limbs (``SupportGroups.quad``),
    whatever their ``Body.crawl`` switch (:func:`crawling` reads it); ``g``
    ``(n,)`` group indices, ``root`` ``(n,)`` body rows, ``seq`` ``(n, 4)``
    limb rows in :data:`ecs_loco.core.crawl.CRAWL_ORDER` for walking forward.
    """
    found = w.crawlers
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
    w.crawlers = (w.generation, value)
    return value


def travel_sequence(w: LocomotionWorld, root: np.ndarray, seq: np.ndarray) -> np.ndarray:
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
    if not other.any():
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


def crawling(w: LocomotionWorld) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """``(g, root, seq, strength)`` of the groups crawling this tick, or None.

    A crawling group's body has ``crawl`` and ``stable_lift`` on, walks slowly
    enough for the stability gate (``gate_strength > 0``, from the speed its
    intent asks) and its intent admits the crawl (``SupportGroups.static``);
    ``seq`` is in crawl order for the way it is asked to go
    (:func:`travel_sequence`).
    """
    found = crawlers(w)
    if found is None:
        return None
    # Not cached for the tick: a caller between ticks must not leave a stale answer for the
    # next tick when the intents change (a few numpy calls over the quadrupeds only).
    g, root, seq = found
    P = w.body[Body]
    strength = body_gate_strength(w, root)
    on = P.stable_lift[root] & (strength > 0.0) & support_groups(w).static[g]
    if on.all():
        return g, root, travel_sequence(w, root, seq), strength
    if on.any():
        return g[on], root[on], travel_sequence(w, root[on], seq[on]), strength[on]
    return None


def crawling_rows(w: LocomotionWorld, rows: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: bodies ``rows`` that crawl this tick."""
    found = crawling(w)
    out = np.zeros(w.B, bool)
    if found is not None:
        out[found[1]] = True
    return out[rows]
