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
from ecs_loco.components import Motion, TipConstraint, Transform
from ecs_loco.core import jit
from ecs_loco.systems.crawl import crawling
from ecs_loco.systems.stepping import quiet

#: A quadruped crawls only when asked to walk slowly unless told otherwise (as tests/test_crawl.py holds it).
CRAWL_AT_WALKING_SPEED = {"crawl_below": 1.0}


def _state(w) -> list[bytes]:
    tc, T = w.limb[TipConstraint], w.body[Transform]
    columns = [tc.position, tc.planted, tc.progress, tc.duration, tc.lift_off, tc.destination, tc.arc_height,
               tc.arc_lean, tc.waiting, tc.held, tc.blocking, w.body[Motion].rhythm, T.position, T.rotation,
               w.lifted, w.landed]
    goal = b"none" if w.shift_goal is None else np.asarray(w.shift_goal).tobytes()
    return [np.asarray(a).tobytes() for a in columns] + [goal]


class _Pair:
    """Two copies of one crowd, the second taking the quiet tick's shortcuts; counts the quiet ticks taken."""

    def __init__(self, monkeypatch, creature: str, n: int, tuning: dict | None = None, **params) -> None:
        self.quiet = 0
        idle = quiet.idle_queue

        def counting(w, want):
            self.quiet += 1
            return idle(w, want)

        monkeypatch.setattr(quiet, "idle_queue", counting)
        self.monkeypatch = monkeypatch
        self.sims = []
        for _ in range(2):
            sim, ids = crowd(n, 0, creature=creature)
            if tuning:
                sim.set_tuning(**tuning)
            for b in ids:
                if params:
                    sim.set_params(b, **params)
            self.sims.append(sim)
        self.lifts = self.crawled = 0

    def step(self, ticks: int) -> None:
        for _ in range(ticks):
            for on, sim in zip((False, True), self.sims):
                self.monkeypatch.setattr(quiet, "ENABLED", on)
                sim.step(1)
            w0, w1 = self.sims[0].world, self.sims[1].world
            assert _state(w0) == _state(w1)
            self.lifts += int(np.count_nonzero(w1.lifted))
            self.crawled += crawling(w1) is not None

    def close(self) -> None:
        for sim in self.sims:
            sim.close()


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
            held += int(np.count_nonzero(pair.sims[1].world.limb[TipConstraint].held))
        assert held > 0
        assert 0 < pair.quiet < 75
        pair.close()
