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

__all__ = ["TouchMemory", "TouchTrigger"]


class TouchMemory:
    """The touch trigger's memory (``LocomotionWorld.touch``): the joints it saw at its last call, by limb entity.

    ``generation`` and ``tick``: the world's repack count and tick at the last
    call (-1: none); ``since``: the tick of the first call after the last
    repack; ``limbs`` ``(L,)`` int64 entity ids of the rows; ``seen``
    ``(L, Jmax, 3)`` m world joints at that call. A save keeps it by entity
    with the joints the next call will see (:meth:`state`, :meth:`restore`).
    """

    def __init__(self) -> None:
        self.generation = self.tick = self.since = -1
        self.limbs = np.zeros(0, np.int64)
        self.seen = np.zeros((0, 1, 3))

    def state(self, w: LocomotionWorld) -> dict[str, np.ndarray | int] | None:
        """What a save keeps, or None when there is nothing the next tick would use (no call yet, or a repack
        since): ``limbs`` ``(L,)`` int64 entity ids, ``tick`` and ``since`` ints, ``seen`` ``(L, Jmax, 3)`` and
        ``now`` ``(L, Jmax, 3)`` m, ``w.joints`` (the solved pose the next call sees: a restored world's
        joints are otherwise placed from root, mid and tip, which FABRIK's inner joints are not)."""
        if self.generation != w.generation or self.tick < 0:
            return None
        return {"limbs": self.limbs.astype(np.int64), "tick": int(self.tick), "since": int(self.since),
                "seen": self.seen.copy(), "now": np.array(w.joints, np.float64)}

    @classmethod
    def restore(cls, state: dict | None, entity: dict[int, int], w: LocomotionWorld) -> None:
        """Set ``w.touch`` and ``w.joints`` from what :meth:`state` gave (already checked) for ``w``'s rows as
        they are packed now, its entity ids renamed by ``entity`` (old id -> new). Without ``state``, or when
        it misses one of ``w``'s limbs or their joint count, ``w.touch`` is None (the trigger then waits two
        ticks, as after a repack) and ``w.joints`` stay as placed."""
        w.touch = None
        if state is None:
            return
        row = {entity[int(e)]: i for i, e in enumerate(state["limbs"]) if int(e) in entity}
        src = [row.get(int(e), -1) for e in w.limb_entities]
        if -1 in src or state["seen"].shape[1:] != w.joints.shape[1:]:
            return
        out = cls()
        out.generation, out.tick, out.since = w.generation, int(state["tick"]), int(state["since"])
        out.limbs = w.limb_entities.copy()
        out.seen = np.array(state["seen"][src], np.float64).reshape(w.joints.shape)
        w.joints = np.array(state["now"][src], np.float64).reshape(w.joints.shape)
        w.touch = out

    def remember(self, w: LocomotionWorld, joints: np.ndarray) -> tuple[np.ndarray | None, int]:
        """Keep ``joints`` as this tick's; returns the joints of the tick before (None: not seen, or before a
        repack) and the tick of the first call since the last repack."""
        last = self.seen if self.generation == w.generation and self.tick == w.tick - 1 else None
        if self.generation != w.generation:
            self.since = w.tick
        self.generation, self.tick = w.generation, w.tick
        self.limbs, self.seen = w.limb_entities.copy(), np.array(joints, copy=True)
        return last, self.since


class TouchTrigger:
    """Adds closing planted legs to the step trigger (one per Stepping); its memory is world state (``w.touch``)."""

    def __call__(self, w: LocomotionWorld, partners: np.ndarray, planted: np.ndarray, trigger: np.ndarray,
                 ratio: np.ndarray) -> np.ndarray:
        """``trigger`` ``(L,)`` bool plus the planted legs that should step out of a closing pair.

        ``partners`` ``(L, K)`` rows of the other limbs of each limb's
        creature (-1 padded), ``planted`` ``(L,)`` bool the feet down now,
        ``ratio`` ``(L,)`` each foot's distance from its target over its step
        size (which of a closing pair steps). The joints of the tick before
        are those seen at the last call (:class:`TouchMemory`). Nothing is
        added before two ticks have been solved since the last repack (the
        first moves the legs from where they were placed onto the ground: no
        pace to carry on).
        """
        if w.touch is None:
            w.touch = TouchMemory()
        joints = w.joints
        last, since = w.touch.remember(w, joints)
        tuning = w.tuning.clearance
        if (last is None or w.tick - since < 2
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
        rate = joints - last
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
