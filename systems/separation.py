"""Separation: creatures in a crowd keep their bodies apart by adjusting their movement intent.

Optional (not one of the seven): add it with
``esper.add_processor(Separation(world), priority=SEPARATION_PRIORITY)``
(:data:`ecs_loco.systems.order.SEPARATION_PRIORITY`, between ArcLimit and
Movement), so it bends this tick's intent, a player's or the autopilot's,
before Movement reads it.

Every body is a disc on the ground plane around its position, of radius its
footprint (how far its rest feet spread) times ``1 + SeparationTuning.margin``,
so a body's disc covers its feet. Two discs of different creatures that overlap
push each other apart, each by ``overlap · strength`` (overlap 0 where the discs
touch, 1 where the bodies coincide), along the line between them; a creature's
pushes (over all its sections) are summed on the body that leads it and turned
into its yaw frame as forward and strafe, added to its intent, and the sum
clipped back to length 1. A push against the way ahead also steps the creature
to its right (``sidestep``), so two meeting head-on pass each other, as people
keep to one side. Turning is left alone.

The pairs are found on a uniform grid of cells as wide as the largest disc
(each body against the bodies of its own and the eight neighbouring cells),
batched over the whole world: ``O(B)`` work for a crowd of ``B`` bodies that
do not all stand in one place.

The intent is the game's input and stays its own: what the system wrote is
remembered, and on the next tick an intent nobody changed since is put back to
what was asked before it is bent again, so the bend never accumulates.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ecs_loco.components import MovementIntent, Transform
from ecs_loco.core.tuning import TuningRecord, knob
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["Separation", "SeparationTuning", "neighbour_pairs"]


@dataclasses.dataclass(frozen=True, slots=True)
class SeparationTuning(TuningRecord):
    """How :class:`Separation` keeps creatures apart."""

    section = "separation"
    margin: float = knob(0.25, 0.0, None, doc="a body's disc is its footprint times 1 plus this")
    strength: float = knob(
        3.0, 0.0, None, doc="intent added away from a neighbour per unit of overlap (1 where the bodies coincide)"
    )
    sidestep: float = knob(
        1.0, 0.0, None,
        doc="a push against a creature's way forward also steps it this many times as much to its right, so two "
            "meeting head-on pass each other instead of standing nose to nose",
    )


def neighbour_pairs(xz: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(i, j)`` int arrays ``(P,)`` with ``i < j``: every pair of discs that overlap.

    ``xz`` ``(N, 2)`` disc centres on the ground plane (world metres), ``radius`` ``(N,)`` metres (> 0).
    Found on a uniform grid of cells as wide as the largest diameter, so only discs in the same or
    neighbouring cells are compared.
    """
    n = len(xz)
    if n < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    cell = 2.0 * float(radius.max())
    ij = np.floor((xz - xz.min(axis=0)) / cell).astype(np.int64)
    width = int(ij[:, 1].max()) + 3
    code = (ij[:, 0] + 1) * width + (ij[:, 1] + 1)
    order = np.argsort(code, kind="stable")
    sorted_code = code[order]
    firsts, seconds = [], []
    for dx in (-1, 0, 1):
        for dz in (-1, 0, 1):
            target = code + dx * width + dz
            lo = np.searchsorted(sorted_code, target, "left")
            hi = np.searchsorted(sorted_code, target, "right")
            count = hi - lo
            if not count.any():
                continue
            i = np.repeat(np.arange(n), count)
            # Position of each candidate within its cell's run of the sorted order.
            within = np.arange(len(i)) - np.repeat(np.add.accumulate(count) - count, count)
            j = order[np.repeat(lo, count) + within]
            keep = i < j
            firsts.append(i[keep])
            seconds.append(j[keep])
    i = np.concatenate(firsts) if firsts else np.zeros(0, np.int64)
    j = np.concatenate(seconds) if seconds else np.zeros(0, np.int64)
    d = np.hypot(*(xz[i] - xz[j]).T)
    close = d < radius[i] + radius[j]
    return i[close], j[close]


class Separation(LocomotionSystem):
    """Bends the movement intent of creatures whose bodies come too close, once a tick (see the module)."""

    reads = ("Transform.position", "Transform.yaw", "MovementIntent.forward", "MovementIntent.strafe")
    writes = ("MovementIntent.forward", "MovementIntent.strafe")

    def __init__(self, world: LocomotionWorld, tuning: SeparationTuning | None = None) -> None:
        super().__init__(world)
        if tuning is not None and not isinstance(tuning, SeparationTuning):
            raise TypeError(f"tuning must be a SeparationTuning, got {type(tuning).__name__}")
        self.tuning = tuning or SeparationTuning()
        #: ``(generation, asked (B, 2), written (B, 2))`` of the last tick, or None.
        self._last: tuple[int, np.ndarray, np.ndarray] | None = None

    def run(self, w: LocomotionWorld) -> None:
        if w.B == 0:
            return
        T, intent = w.body[Transform], w.body[MovementIntent]
        now = np.stack([intent.forward, intent.strafe], axis=1)
        if self._last is not None and self._last[0] == w.generation:
            _, asked, written = self._last
            untouched = np.all(now == written, axis=1)
            now[untouched] = asked[untouched]
        asked = now.copy()
        xz = T.position[:, [0, 2]]
        radius = np.maximum(w.footprint, 1e-3) * (1.0 + self.tuning.margin)
        i, j = neighbour_pairs(xz, radius)
        root = w.chain_root
        other = root[i] != root[j]
        i, j = i[other], j[other]
        if len(i):
            d = xz[i] - xz[j]
            dist = np.hypot(d[:, 0], d[:, 1])
            # Bodies on one spot part along x (the lower row to -x), any direction serves.
            away = np.where((dist > 1e-9)[:, None], d / np.maximum(dist, 1e-9)[:, None], [1.0, 0.0])
            overlap = np.clip(1.0 - dist / (radius[i] + radius[j]), 0.0, 1.0)
            push = np.zeros((w.B, 2))
            np.add.at(push, root[i], away * overlap[:, None])
            np.add.at(push, root[j], -away * overlap[:, None])
            s, c = np.sin(T.yaw), np.cos(T.yaw)
            # Forward is (sin yaw, cos yaw) on (x, z); the creature's right is (-cos yaw, sin yaw).
            ahead = push[:, 0] * s + push[:, 1] * c
            right = -push[:, 0] * c + push[:, 1] * s
            right = right + self.tuning.sidestep * np.maximum(-ahead, 0.0)
            bend = self.tuning.strength * np.stack([ahead, right], axis=1)
            now = now + bend
            length = np.hypot(now[:, 0], now[:, 1])
            now /= np.maximum(length, 1.0)[:, None]
        intent.forward[:] = now[:, 0]
        intent.strafe[:] = now[:, 1]
        self._last = (w.generation, asked, now.copy())
