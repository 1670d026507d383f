"""Stepping's quiet tick (:mod:`ecs_loco.systems.stepping.quiet`) against the full path: the same bits every tick.

Two worlds walk in lock step, one taking the shortcuts of a tick with no limb
to lift and one without, and are compared after every tick (the feet and
their steps, the queue's waits and held fronts, the stride clocks, the
lifts, landings and the gate's shift goal): spiders, a crawling quadruped, a
centipede, a body whose wide margin makes the gate refuse lifts, and both
kernel paths. Each walk has ticks of both kinds: quiet ones and ones with a
candidate, which keep the full path.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.bench import crowd
from ecs_loco.components import TipConstraint
from ecs_loco.core import jit
from ecs_loco.systems.crawl import crawling
from ecs_loco.systems.stepping import quiet

from lockstep import Lockstep

#: A quadruped crawls only when asked to walk slowly unless told otherwise (as tests/test_crawl.py holds it).
CRAWL_AT_WALKING_SPEED = {"crawl_below": 1.0}


PASS = "stepping_quiet"


class _Pair(Lockstep):
    """Two copies of one crowd in lock step, the second taking the quiet tick's shortcuts; counts the quiet
    ticks taken, the lifts and the crawling ticks."""

    def __init__(self, monkeypatch, creature: str, n: int, tuning: dict | None = None, **params) -> None:
        self.quiet = 0
        idle = quiet.idle_queue

        def counting(w, want):
            self.quiet += 1
            return idle(w, want)

        monkeypatch.setattr(quiet, "idle_queue", counting)

        def make():
            sim, ids = crowd(n, 0, creature=creature)
            if tuning:
                sim.set_tuning(**tuning)
            for b in ids:
                if params:
                    sim.set_params(b, **params)
            return sim, ids

        super().__init__(make, PASS)
        self.lifts = self.crawled = 0

    def step(self, ticks: int) -> None:
        for _ in range(ticks):
            super().step(1)
            w1 = self.on.world
            self.lifts += int(np.count_nonzero(w1.lifted))
            self.crawled += crawling(w1) is not None


@pytest.mark.parametrize(("creature", "n", "compiled"), [("spider", 2, True), ("spider", 1, False),
                                                         ("centipede", 1, True)])
def test_a_walk_gives_the_same_bits_with_the_quiet_tick_and_without(monkeypatch, creature, n, compiled):
    with jit.use(compiled):
        pair = _Pair(monkeypatch, creature, n)
        ticks = 90
        pair.step(ticks)
        # Both kinds of tick ran: quiet ones in the shortcut copy, and lifts on the full path.
        assert 0 < pair.quiet < ticks
        assert pair.lifts > 0
        pair.close()


def test_a_crawling_quadruped_gives_the_same_bits_with_the_quiet_tick_and_without(monkeypatch):
    with jit.use(True):
        pair = _Pair(monkeypatch, "mech_spider", 1, tuning={"rhythm": CRAWL_AT_WALKING_SPEED})
        ticks = 120
        pair.step(ticks)
        assert pair.crawled > 0
        assert 0 < pair.quiet < ticks and pair.lifts > 0
        pair.close()


def test_a_gate_that_holds_lifts_gives_the_same_bits_with_the_quiet_tick_and_without(monkeypatch):
    with jit.use(True):
        # A wide margin makes the gate refuse lift-offs: held fronts and shift goals on the full path's ticks.
        pair = _Pair(monkeypatch, "spider", 1, stability_margin=0.15)
        held = 0
        for _ in range(75):
            pair.step(1)
            held += int(np.count_nonzero(pair.on.world.limb[TipConstraint].held))
        assert held > 0
        assert 0 < pair.quiet < 75
        pair.close()
