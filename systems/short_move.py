"""Movement's shortened move: how much of it the support margin allows (:func:`stability_scale`).

Not a processor. A tick whose move Movement shortens (a leg's reach, the crawl, a turn kept)
runs Movement's numpy path, which asks here what share of the move keeps each body's centre of
mass over its planted feet. Most such ticks have no margin to measure: every support group's
last measured margin, less the move, still keeps the need, or no rule applies. The compiled
screen (:func:`ecs_loco.core.full_move.margin_screen_clear`, the one Movement's compiled pass
asks) says so in one call where it is sure; only otherwise does the exact rule run
(:func:`exact_stability_scale`). The screen is switched as the pass ``short_move``: off, every
tick runs the exact rule, with the same bits.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, MovementIntent, TipConstraint
from ecs_loco.core import jit
from ecs_loco.core.full_move import margin_screen_clear
from ecs_loco.core.schedule import move_screen
from ecs_loco.core.vec import any_set, filled
from ecs_loco.systems.crawl import hold_share
from ecs_loco.systems.support import MarginBound, body_gate_strength, group_com, move_fraction, support_groups

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["SCREEN", "exact_stability_scale", "margin_clear", "stability_scale"]

SCREEN = jit.register_pass("short_move", "Movement: a shortened move's support-margin screen, in one compiled call")
_CLEAR = jit.TWINS["ecs_loco.core.full_move.margin_screen_clear"]


def margin_clear(w: LocomotionWorld, vel: np.ndarray, dt: float, wb: np.ndarray) -> bool:
    """No support group's move ``vel * dt`` needs its margin measured (:func:`stability_scale` is then all 1).

    ``vel`` ``(B, 3)``: the velocities, world frame (a chain's group moves as its root); ``wb`` ``(B,)``:
    the body weights (``w.body_weight()``). Decided by
    :func:`ecs_loco.core.full_move.margin_screen_clear` only where it is sure; False otherwise.
    """
    groups = support_groups(w)
    P, I, tc = w.body[Body], w.body[MovementIntent], w.limb[TipConstraint]
    bound = MarginBound.of(w, groups)
    cols = (vel, np.hypot(I.forward, I.strafe), I.sprint, P.movement_speed, P.sprint_multiplier, wb, P.speed_gait,
            P.stability_margin)
    com, lift = w.com, P.stable_lift
    if groups.G != w.B:  # a chain is one group, moved as its root
        root = groups.root
        cols, com, lift = tuple(c[root] for c in cols), group_com(w, groups), lift[root]
    return margin_screen_clear(bound.limb_group, tc.planted, tc.held, bound.planted, bound.points, tc.position,
                               bound.margin, bound.com, com, cols[0], dt, *cols[1:], groups.footprint, lift,
                               groups.static)


def stability_scale(w: LocomotionWorld, d: np.ndarray) -> np.ndarray:
    """Per-body fraction ``(B,)`` of this tick's move ``d`` ``(B, 3)`` (world frame, m) that keeps the COM over the
    planted feet: all 1 where the compiled screen is sure no group needs measuring, else
    :func:`exact_stability_scale`.

    The screen is given the move itself as the velocity, over a tick of 1 (``d * 1.0`` is ``d``
    to the bit), so it judges the very move the exact rule does. It changes no state the exact
    rule would not (both fetch the same caches, ``w.support_groups`` and ``w.margin_bound``), and
    the exact rule with no group to check returns all 1 and remembers nothing.
    """
    if w.L and SCREEN.runs() and _CLEAR.on and margin_clear(w, d, 1.0, w.body_weight()):
        return filled(w.B, 1.0)
    return exact_stability_scale(w, d)


def exact_stability_scale(w: LocomotionWorld, d: np.ndarray) -> np.ndarray:
    """Per-body fraction ``(B,)`` of this tick's move ``d`` ``(B, 3)`` that keeps the COM over the planted feet.

    Only for ``stable_lift`` bodies with a foot of their support group in
    the air (the polygon grows again when it lands; a body on all its feet
    is the stability gate's business), and only as strictly as the gate
    is at this speed. The margin after the move must stay at least half the
    gate's required margin; a body whose queue front the gate refused last
    tick (``TipConstraint.held``) stands still while Gait sways it over the
    feet that will carry that step (a crawling one whose waiting leg has
    room walks on at ``CRAWL_HOLD_SCALE`` where the move brings it over,
    :func:`ecs_loco.systems.crawl.crawl_walk_on`). The margin is 1-Lipschitz in the centre of mass,
    and planting a foot never lowers it, so a group whose last measured
    margin, less how far its centre of mass has moved since, exceeds the
    threshold by the length of the move is not measured, as long as none
    of the feet planted then has lifted or moved (:class:`MarginBound`);
    for the rest, the
    margin of the moved COM is measured, and being concave along the move
    (the polygon is convex), the linear interpolation between before and
    after gives a safe fraction. A body already below the threshold may
    only move where the margin grows. Uniform over a chain (one group).
    """
    out = filled(w.B, 1.0)
    if w.L == 0:
        return out
    P = w.body[Body]
    tc = w.limb[TipConstraint]
    groups = support_groups(w)
    root = groups.root
    # A limb at the front of its queue that the gate refused last tick counts as lifted.
    planted = tc.planted & ~tc.held
    bound = MarginBound.of(w, groups)
    com_all = group_com(w, groups)[:, [0, 2]]
    m0 = bound.lower(w, groups, com_all)
    strength = body_gate_strength(w, root)
    step = np.hypot(d[root, 0], d[root, 2])
    check, waits, m0, need = move_screen(groups.body_group[w.limb_body], planted, tc.held, m0, strength,
                                         P.stability_margin[root], groups.footprint, step, P.stable_lift[root],
                                         groups.static)
    if not any_set(check):
        return out
    g = np.flatnonzero(check)
    com = com_all[g]
    moved = com + d[root[g]][:, [0, 2]]
    t, m0, m1, measured = move_fraction(w, groups, g, planted, com, moved, need[g])
    # Each bound is a margin (or a floor of it) where it was measured: the COM now
    # where it was measured, else the moved one twice.
    plain = ~waits[g]
    a = np.where(measured[:, None], com, moved)
    bound.remember(w, groups, g[plain], a[plain], m0[plain], moved[plain], m1[plain])
    # A body whose queue front waits for support stands still while Gait sways it over;
    # a crawling one walks on where its move brings the centre of mass over that support
    # (``t`` above: the move only as far as the margin without the waiting leg grows or holds).
    t = np.where(waits[g], np.minimum(t, hold_share(w, groups)[g]), t)
    scale = filled(groups.G, 1.0)
    scale[g] = t
    return scale[groups.body_group]
