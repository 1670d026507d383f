"""Traversability: may a limb step to its target? (thesis §3.6.4)

The segment from the body's centre of mass toward the target, trimmed to 98 %
of its length so an obstacle the target rests against does not count, must
not cross an untraversable obstacle, and the target itself must not lie
inside one. The centre of mass is the one Gait
computed last tick.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Target
from ecs_loco.systems.base import LocomotionSystem

if TYPE_CHECKING:  # annotations only
    from ecs_loco.core.ground import Ground
    from ecs_loco.systems.resources import LocomotionWorld


class Traversability(LocomotionSystem):
    reads = ("Target.position", "LocomotionWorld.com (last tick's)", "LocomotionWorld.tuning.traversability")
    writes = ("Target.traversable",)

    def run(self, w: LocomotionWorld) -> None:
        if w.L == 0:
            return
        tg = w.limb[Target]
        if not w.terrain.can_block():
            tg.traversable[:] = True
            return
        a = w.com[w.limb_body]
        knobs = w.tuning.traversability
        b = a + knobs.trim * (tg.position - a)
        tg.traversable[:] = ~w.terrain.segment_blocked(a, b) & ~inside_obstacle(w.terrain, tg.position, knobs.foot_clearance)


def inside_obstacle(terrain: Ground, points: np.ndarray, clearance: float) -> np.ndarray:
    """True where a foothold ``(..., 3)`` lies inside an untraversable obstacle.

    The trimmed segment lets a target stand just past a wall's face when the
    segment is long (2 % of 2 m is 4 cm); a foot inside a wall is never fine.
    The point is lifted by ``clearance`` (m) so ground level under a box's base counts.
    """
    p = np.array(points, dtype=np.float64, copy=True)
    p[..., 1] += clearance
    return terrain.segment_blocked(p, p)
