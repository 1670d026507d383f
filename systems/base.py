"""The contract every ecs-loco system follows.

A system is an ``esper.Processor`` bound to one :class:`LocomotionWorld`.
Each ``process()`` call advances exactly one fixed tick of ``world.dt``
(arguments passed to ``esper.process`` are ignored, so a game's variable frame
time never leaks into the simulation). It first calls ``world.sync()`` (a
cheap identity check that repacks only when entities changed), then runs on
whole columns. ``reads`` and ``writes`` name everything it touches, so a
custom system knows what is up to date at its point in the tick: each entry is
``Component.field`` (``Component.a/b`` for several, ``Component.*`` for all) or
``LocomotionWorld.field`` (``LocomotionWorld.tuning.section`` for a tuning
record), optionally followed by a note in parentheses. The world's fields fixed
between repacks (``LocomotionWorld.STRUCTURAL``: configuration and the packed
index arrays) are read freely and not listed. ``tests/test_declared_state.py``
checks every system's lists against what it touches.
"""

from __future__ import annotations

from typing import Any, ClassVar

import esper

from ecs_loco.systems.resources import LocomotionWorld


class LocomotionSystem(esper.Processor):
    """Base of the seven locomotion systems (and a template for yours)."""

    #: What the system reads (see the module docstring for the form of an entry).
    reads: ClassVar[tuple[str, ...]] = ()
    #: What the system writes (in place or by assignment).
    writes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, world: LocomotionWorld) -> None:
        if not isinstance(world, LocomotionWorld):
            raise TypeError(f"world must be a LocomotionWorld, got {type(world).__name__}")
        self.world = world

    def process(self, *args: Any, **kwargs: Any) -> None:
        w = self.world
        w.sync()
        self.run(w)

    def run(self, w: LocomotionWorld) -> None:  # pragma: no cover - abstract
        raise NotImplementedError
