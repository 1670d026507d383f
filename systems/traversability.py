"""Traversability: may a limb step to its target? (thesis §3.6.4)

The segment from the body's centre of mass toward the target, trimmed to 98 %
of its length so an obstacle the target rests against does not count, must
not cross an untraversable obstacle. The centre of mass is the one Gait
computed last tick.
"""

from __future__ import annotations

from components import Target
from systems.base import LocomotionSystem

#: Fraction of the centre-of-mass-to-target segment that is tested.
TRIM = 0.98


class Traversability(LocomotionSystem):
    reads = ("Target.position", "centre of mass (LocomotionWorld.com)")
    writes = ("Target.traversable",)

    def run(self, w) -> None:
        if w.L == 0:
            return
        tg = w.limb[Target]
        a = w.com[w.limb_body]
        b = a + TRIM * (tg.position - a)
        tg.traversable[:] = ~w.terrain.segment_blocked(a, b)
