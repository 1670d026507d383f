"""Body sway: a walking or trotting quadruped leans toward the feet that carry it (Gait calls it).

Not a processor: :func:`support_sway` is called by :class:`ecs_loco.systems.gait.Gait`
each tick, its kernels are in :mod:`ecs_loco.core.sway`, its numbers in
:class:`ecs_loco.systems.tuning.SwayTuning`.

Below a duty factor of 0.75 a quadruped's walk has phases in which the feet
down cannot hold it statically (two feet down, or three with the centre of
mass on the edge of their triangle). An animal then leans toward the feet that
carry it, and back as the swinging feet land. Each foot carries its share
(:func:`ecs_loco.core.sway.support_weight`), phase-locked to the stride: a
planted foot gives up its load over the last ``SwayTuning.lead`` of a stride
before the rhythm lifts it (:func:`ecs_loco.systems.stepping.rhythm.lift_schedule`)
and takes it back over the end of its swing. The centre of
mass eases toward :func:`ecs_loco.core.sway.lean_goal` across the body (never
along it: the pace is the intent's) at Gait's realignment rate, at most
``GaitTuning.sway_speed`` times the walking speed; Gait shortens the lean with
the tilt so no planted leg over-stretches.

Who sways: single four-legged bodies with ``Body.speed_gait`` and
``SwayTuning.enabled`` that walk to the stride rhythm (asked to move, more
forward than sideways, not turning hard, not crawling: the crawl leans over
its three feet by its own rule, :func:`ecs_loco.systems.crawl.crawl_sway`) and
that the stability gate does not shift this tick.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.components import Body, TipConstraint, Transform
from ecs_loco.core.rhythm import due
from ecs_loco.core.sway import support_goal
from ecs_loco.systems.intent import asked_speed
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.stepping.rhythm import LiftSchedule, lift_schedule
from ecs_loco.systems.support import group_com, support_groups

__all__ = ["support_sway", "swaying"]


def swaying(w: LocomotionWorld, sched: LiftSchedule | None, skip: np.ndarray | None = None) -> np.ndarray:
    """``(n,)`` the support groups that sway this tick (see the module docstring).

    ``sched`` this tick's :func:`ecs_loco.systems.stepping.rhythm.lift_schedule`;
    ``skip`` ``(B,)`` bool bodies already shifted this tick, or None.
    """
    if not w.tuning.sway.enabled or w.L == 0 or sched is None:
        return np.zeros(0, np.int64)
    groups = support_groups(w)
    if not groups.has_quad:
        return np.zeros(0, np.int64)
    root = groups.root
    P = w.body[Body]
    on = groups.quad & P.speed_gait[root] & (asked_speed(w, root) > 0.0)
    # Walking to the rhythm: forward more than sideways and not turning hard (a lean across the body would
    # fight a strafe), and not crawling.
    on &= np.bincount(groups.body_group[w.limb_body], weights=sched.active, minlength=groups.G) > 0
    if skip is not None:
        on &= ~skip[root]
    return np.flatnonzero(on)


def support_sway(w: LocomotionWorld, alpha: np.ndarray, skip: np.ndarray | None = None) -> np.ndarray | None:
    """``(B, 2)`` this tick's ground-plane lean of every swaying body (zero for the others), or None if none sways.

    ``alpha`` ``(B,)`` the share of the way to its goal each body eases this
    tick (Gait's realignment rate); ``skip`` as in :func:`swaying`.
    """
    if not w.tuning.sway.enabled or w.L == 0 or not support_groups(w).has_quad:
        return None  # nothing can sway: the stride's schedule is not needed
    sched = lift_schedule(w)
    g = swaying(w, sched, skip)
    if len(g) == 0:
        return None
    tuning = w.tuning.sway
    groups = support_groups(w)
    P = w.body[Body]
    tc = w.limb[TipConstraint]
    root = groups.root[g]
    until = np.where(sched.active, np.mod(sched.offset - sched.phase, 1.0), np.inf)
    now = sched.active & due(sched.phase, sched.offset, sched.window)
    yaw = w.body[Transform].yaw[root]
    across = np.column_stack([-np.cos(yaw), np.sin(yaw)])
    com = group_com(w, groups)[g][:, [0, 2]]
    goal = support_goal(groups.slots[g], tc.planted, tc.progress, tc.position, tc.lift_off, tc.destination, until,
                        now, w.limb_weight(), com, across, float(tuning.lead), float(tuning.air), float(tuning.land),
                        float(tuning.share), float(tuning.max_lean))
    step = (goal - com) * alpha[root, None]
    n = np.hypot(step[:, 0], step[:, 1])
    cap = w.tuning.gait.sway_speed * P.movement_speed[root] / w.body_weight()[root] * w.dt
    step *= np.minimum(1.0, cap / np.maximum(n, 1e-12))[:, None]
    out = np.zeros((w.B, 2))
    out[root] = step
    return out
