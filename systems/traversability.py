"""Traversability: may a limb step to its target? (thesis §3.6.4)

The segment from the body's centre of mass toward the target, trimmed to 98 %
of its length so an obstacle the target rests against does not count, must
not cross an untraversable obstacle, and the target itself must not lie
inside one. On a ground of meshes the segment must also not run into a wall
of a walkable mesh (:mod:`ecs_loco.systems.walls`; a climber may run into a
climbable one). The centre of mass is the one Gait computed last tick.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Target
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.walls import casts_rays, climbers, wall_hits

if TYPE_CHECKING:  # annotations only
    from ecs_loco.core.ground import Ground
    from ecs_loco.systems.resources import LocomotionWorld


class Traversability(LocomotionSystem):
    reads = ("Target.position", "LocomotionWorld.com (last tick's)", "Body.climb (on a ground of meshes)",
             "LocomotionWorld.tuning.traversability")
    writes = ("Target.traversable",)

    def run(self, w: LocomotionWorld) -> None:
        if w.L == 0:
            return
        tg = w.limb[Target]
        walls = casts_rays(w.terrain)
        if not w.terrain.can_block() and not walls:
            tg.traversable[:] = True
            return
        a = w.com[w.limb_body]
        knobs = w.tuning.traversability
        b = a + knobs.trim * (tg.position - a)
        ok = np.ones(w.L, bool)
        if w.terrain.can_block():
            ok = ~w.terrain.segment_blocked(a, b) & ~inside_obstacle(w.terrain, tg.position, knobs.foot_clearance)
        if walls:
            # The body's ground casts start a chain's length over it; a solid rising higher is a wall.
            over = a[:, 1] + w.max_chain[w.limb_body]
            ok &= ~wall_hits(w.terrain, a, b, over, climbers(w.body[Body], w.limb_body), knobs.wall_slope_deg)
        tg.traversable[:] = ok


def inside_obstacle(terrain: Ground, points: np.ndarray, clearance: float) -> np.ndarray:
    """True where a foothold ``(..., 3)`` lies inside an untraversable obstacle.

    The trimmed segment lets a target stand just past a wall's face when the
    segment is long (2 % of 2 m is 4 cm); a foot inside a wall is never fine.
    The point is lifted by ``clearance`` (m) so ground level under a box's base counts.
    """
    p = np.array(points, dtype=np.float64, copy=True)
    p[..., 1] += clearance
    return terrain.segment_blocked(p, p)
