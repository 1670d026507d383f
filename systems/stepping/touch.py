"""Planted legs that are closing on each other: the one further through its stance steps before they touch.

The clearance check (:mod:`~ecs_loco.systems.stepping.clearance`) foresees a
step until a little after it lands; two legs both planted may still close on
each other later in their stances as the body moves over them (the hip bones
of neighbouring legs swing toward each other as one foot falls behind its hip
and the next is placed ahead of its own). :class:`TouchTrigger` carries every
planted leg's joints on at the rate they moved over the last tick, for
``ClearanceTuning.touch_lead`` of the time a step of the leg would take now
(:func:`~ecs_loco.systems.stepping.swing.step_duration`); a pair of
planted legs of one creature whose bones would then overlap more than they do
now (:func:`~ecs_loco.core.clearance.excess_overlap`) is closing, and of the
two the leg whose foot trails its target further (its distance over its step
size) wants to step. Its step is then foreseen like any other. Only legs the
IK solves by FABRIK are watched (every bone of theirs moves with the pose, so
their hip bones close on each other in mid-stance; a two-bone leg's hip bones
keep to the body, and the lift-off check alone keeps the reference creatures'
legs apart, where this trigger on them made legs touch on the course's
steps). Bodies without ``Body.adaptive_steps``, or with the clearance check
off, are left as they are.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body
from ecs_loco.core.clearance import chain_depth, excess_overlap, partner_overlap
from ecs_loco.systems.stepping.swing import step_duration

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["TouchTrigger"]


class TouchTrigger:
    """Remembers the joints of the last tick and adds closing planted legs to the step trigger (one per Stepping)."""

    def __init__(self) -> None:
        #: ``(generation, tick, joints (L, J, 3))`` seen at the last call, or None.
        self._last: tuple[int, int, np.ndarray] | None = None
        #: ``(generation, tick)`` of the first call after the last repack.
        self._since: tuple[int, int] = (-1, 0)

    def __call__(self, w: LocomotionWorld, partners: np.ndarray, planted: np.ndarray, trigger: np.ndarray,
                 ratio: np.ndarray) -> np.ndarray:
        """``trigger`` ``(L,)`` bool plus the planted legs that should step out of a closing pair.

        ``partners`` ``(L, K)`` rows of the other limbs of each limb's
        creature (-1 padded), ``planted`` ``(L,)`` bool the feet down now,
        ``ratio`` ``(L,)`` each foot's distance from its target over its step
        size (which of a closing pair steps). The joints of the tick before
        are those seen at the last call. Nothing is added before two ticks
        have been solved since the last repack (the first moves the legs
        from where they were placed onto the ground: no pace to carry on).
        """
        last, joints = self._last, w.joints
        self._last = (w.generation, w.tick, joints.copy())
        if self._since[0] != w.generation:
            self._since = (w.generation, w.tick)
        tuning = w.tuning.clearance
        if (last is None or last[0] != w.generation or last[1] != w.tick - 1 or w.tick - self._since[1] < 2
                or not tuning.enabled or tuning.touch_lead <= 0.0 or partners.shape[1] == 0):
            return trigger
        adaptive = w.body[Body].adaptive_steps[w.limb_body]
        # Only legs the IK solves by FABRIK: their hip bones swing with the pose through the stance, where a
        # two-bone leg's stay fixed to the body and the lift-off check keeps them apart.
        rows = np.flatnonzero(planted & adaptive & w.use_fabrik)
        if len(rows) < 2:
            return trigger
        part = partners[rows]
        has = (part >= 0) & planted[np.maximum(part, 0)]
        keep = has.any(axis=1)
        rows, part, has = rows[keep], part[keep], has[keep]
        if len(rows) == 0:
            return trigger
        # Both legs of a pair carried on for the time the step of the first would take now.
        lead = tuning.touch_lead * step_duration(w, rows, w.limb_body[rows]) / w.dt              # (n,) ticks
        rate = joints - last[2]
        pr = np.where(has, part, rows[:, None])
        r = w.bone_radii
        now = chain_depth(joints[rows][:, None], r[rows][:, None], joints[pr], r[pr])
        allowed = np.where(has, np.maximum(now, 0.0), np.inf)                                # (n, K)
        a = (joints[rows] + rate[rows] * lead[:, None, None])[:, None]                       # (n, 1, J, 3)
        b = (joints[pr] + rate[pr] * lead[:, None, None, None])[:, :, None]                  # (n, K, 1, J, 3)
        closing = excess_overlap(a, r[rows], b, r[pr], allowed, np.arange(len(rows))) > 0.0
        if not closing.any():
            return trigger
        c = np.flatnonzero(closing)
        pair = partner_overlap(a[c], r[rows[c]], b[c], r[pr[c]], allowed[c]) > 0.0          # (m, K)
        # Of a closing pair, the leg further behind its target goes (a tie: the lower row).
        mine = ratio[rows[c]][:, None]
        theirs = ratio[pr[c]]
        ahead_of = (theirs > mine) | ((theirs == mine) & (pr[c] < rows[c][:, None]))
        goes = ~np.any(pair & ahead_of, axis=1)
        out = trigger.copy()
        out[rows[c[goes]]] = True
        return out
