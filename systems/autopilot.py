"""AutopilotSystem: walk bodies along their waypoints by writing their MovementIntent.

Optional (not one of the seven): add it with
``esper.add_processor(AutopilotSystem(world), priority=AUTOPILOT_PRIORITY)`` or
``Simulation.autopilot(...)``. It runs before ArcLimit, so the intent it writes
is this tick's input, exactly as if a player had given it.

Steering, batched over every autopiloted body: the intent points straight at
the current waypoint in the body's yaw frame (forward and strafe, so a
many-legged creature walks the straight line between waypoints without
swinging wide), and ``turn`` turns the body to face it, at full rate when it is
``AutopilotTuning.full_turn_deg`` or more off. A waypoint is reached within its
``radius``; one the body has come no closer to (by ``progress_eps``) for
``give_up_seconds`` is skipped.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import esper
import numpy as np

from ecs_loco.components import MovementIntent, Transform
from ecs_loco.components.autopilot import Autopilot
from ecs_loco.core.columns import pack
from ecs_loco.systems.base import LocomotionSystem

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld


class AutopilotSystem(LocomotionSystem):
    reads = ("Autopilot.*", "Transform.position", "Transform.yaw", "LocomotionWorld.tuning.autopilot")
    writes = ("MovementIntent.*", "Autopilot.index/done/skipped/best/stalled")

    def __init__(self, world) -> None:
        super().__init__(world)
        self._seen = None
        self._key = None
        self._ids = None

    def _gather(self, w) -> None:
        """Pack the Autopilot components of live bodies and their waypoints into flat arrays."""
        query = esper.get_component(Autopilot)
        stamp = (w.generation, Autopilot.revision)
        if query is self._seen and stamp == self._key:
            return
        ids = tuple((e, id(a)) for e, a in query)
        if stamp == self._key and ids == self._ids:
            self._seen = query
            return
        self._ids = ids
        items = [(e, a) for e, a in sorted(query, key=lambda ea: ea[0]) if e in w.body_row]
        self.table = pack(Autopilot, [a for _, a in items])
        self.rows = np.array([w.body_row[e] for e, _ in items], np.int64)
        counts = np.array([len(a.waypoints) for _, a in items], np.int64)
        self.counts = counts
        self.start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64) if len(items) else counts
        self.points = np.concatenate([a.waypoints for _, a in items]) if items else np.zeros((0, 2))
        self._seen, self._key = query, stamp

    def run(self, w: LocomotionWorld) -> None:
        self._gather(w)
        n = len(self.rows)
        if n == 0:
            return
        ap = self.table.columns
        T, I = w.body[Transform], w.body[MovementIntent]
        rows = self.rows
        pos = T.position[rows][:, [0, 2]]
        active = ~ap["done"]

        def current():
            return self.points[self.start + np.minimum(ap["index"], self.counts - 1)]

        dist = np.hypot(*(current() - pos).T)
        knobs = w.tuning.autopilot
        closer = dist < ap["best"] - knobs.progress_eps
        ap["best"][:] = np.where(closer, dist, ap["best"])
        ap["stalled"][:] = np.where(closer, 0.0, ap["stalled"] + w.dt)
        arrived = active & (dist <= ap["radius"])
        stuck = active & ~arrived & (ap["give_up_seconds"] > 0) & (ap["stalled"] >= ap["give_up_seconds"])
        advance = arrived | stuck
        if np.any(advance):
            ap["skipped"][:] += stuck
            index = ap["index"] + advance
            wrap = index >= self.counts
            ap["index"][:] = np.where(wrap & ap["loop"], 0, np.minimum(index, self.counts))
            ap["done"][:] = wrap & ~ap["loop"]
            ap["best"][:] = np.where(advance, np.inf, ap["best"])
            ap["stalled"][:] = np.where(advance, 0.0, ap["stalled"])
            finished = advance & ap["done"]
            # Arriving at the last waypoint lets go of the controls, once; afterwards the
            # intent is the game's again.
            fr = rows[finished]
            I.forward[fr] = 0.0
            I.strafe[fr] = 0.0
            I.turn[fr] = 0.0
            I.sprint[fr] = False
        go = ~ap["done"]
        if not np.any(go):
            return
        d = current()[go] - pos[go]
        yaw = T.yaw[rows[go]]
        c, s = np.cos(yaw), np.sin(yaw)
        # The way to the waypoint in the body's yaw frame: +Z forward, +X its left.
        lx = d[:, 0] * c - d[:, 1] * s
        lz = d[:, 0] * s + d[:, 1] * c
        length = np.maximum(np.hypot(lx, lz), 1e-9)
        speed = ap["speed"][go]
        error = np.arctan2(lx, lz)
        r = rows[go]
        I.forward[r] = speed * lz / length
        I.strafe[r] = -speed * lx / length
        I.turn[r] = np.clip(-error / np.radians(knobs.full_turn_deg), -1.0, 1.0)
        I.sprint[r] = ap["sprint"][go]
