"""Movement's compiled slide off a blocked arc (pass ``slide_off``) and shortened move (pass ``short_hips``).

Two copies of a walk in lock step (``tests/lockstep.py``), the pass off in the first, compared
every tick: the slide (``arclimit.slide_walls``, ``slide_kept``), the hips of a shortened move
(``short_move.hips_moved``) and the turn retry (``short_move.turn_kept``) leave the numpy path's
bits. Each walk counts the compiled calls that did the work, so a walk that never reaches them fails.
"""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from ecs_loco.bench import crowd
from ecs_loco.components import AwarenessCircle, MovementIntent
from ecs_loco.core import jit
from ecs_loco.systems import movement

pytest.importorskip("numba")

from lockstep import Lockstep  # noqa: E402

SLIDE = ("ecs_loco.core.arclimit.slide_walls", "ecs_loco.core.arclimit.slide_kept")
SHORT = ("ecs_loco.core.short_move.hips_moved", "ecs_loco.core.short_move.turn_kept")


def _counting(monkeypatch, names) -> dict[str, list]:
    """Each twin's compiled results, appended as it runs (the copy with the pass off never calls them)."""
    seen: dict[str, list] = {name: [] for name in names}
    for name in names:
        def twin(*args, _name=name, _compiled=jit.TWINS[name].compiled):
            out = _compiled(*args)
            seen[_name].append(out)
            return out
        monkeypatch.setattr(jit.TWINS[name], "compiled", twin)
    return seen


def _holding(intent):
    def hold(sim):
        if intent is not None:
            I = sim.world.body[MovementIntent]
            for k, v in intent.items():
                getattr(I, k)[:] = v
    return hold


@pytest.mark.parametrize(("n", "intent", "creature", "full_move"), [
    (3, None, "spider", True), (3, None, "spider", False), (1, {"turn": 1.0, "forward": 0.6}, "spider", True),
    (1, {"strafe": 1.0, "forward": 0.0}, "centipede", False)])
def test_the_slide_off_blocked_arcs_gives_the_same_bits_compiled(n, intent, creature, full_move, monkeypatch):
    """A sweep of blocked samples, set before Movement reads them (one, or two a quarter circle apart, so a
    slide along the first may be blocked too), on ticks the compiled move takes (``full_move`` on) or the
    numpy path's (off)."""
    run = movement.Movement.run
    ticks: dict[int, int] = {}

    def blocking(self, w):
        t = ticks[id(w)] = ticks.get(id(w), -1) + 1
        blocked = w.body[AwarenessCircle].blocked
        K = blocked.shape[1]
        if t % 5:  # every fifth tick as the ground leaves it
            k = (t // 3 + np.arange(w.B) * 5) % K
            blocked[:] = False
            blocked[np.arange(w.B), k] = True
            if t % 4 == 0:  # a wider wall: the slide along the first may be blocked too
                blocked[np.arange(w.B), (k + K // 4) % K] = True
        run(self, w)

    seen = _counting(monkeypatch, SLIDE)
    monkeypatch.setattr(movement.Movement, "run", blocking)
    with jit.use(True), (contextlib.nullcontext() if full_move else jit.without("full_move")):
        pair = Lockstep(lambda: crowd(n, seed=0, creature=creature), "slide_off")
        pair.step(100, before=_holding(intent))
        pair.close()
    walls, kept = seen[SLIDE[0]], seen[SLIDE[1]]
    assert sum(walls) > 0 and len(kept) == sum(walls), "some tick should slide a body off a blocked arc"


@pytest.mark.parametrize(("n", "intent", "creature"), [
    (3, {"turn": 1.0, "forward": 1.0}, "spider"), (4, None, "spider"),
    (1, {"forward": 0.3, "strafe": 0.0}, "mech_spider"), (1, {"strafe": 1.0, "forward": 0.0}, "centipede")])
def test_a_shortened_moves_hips_and_turn_retry_give_the_same_bits_compiled(n, intent, creature, monkeypatch):
    """Walks that shorten moves (the hills, a held turn, a crawl, a strafing chain): the hips placed again
    and the turn retried compiled, kept where every leg reaches, as the numpy path keeps them."""
    seen = _counting(monkeypatch, SHORT)
    with jit.use(True):
        pair = Lockstep(lambda: crowd(n, seed=0, creature=creature), "short_hips")
        pair.step(20)
        pair.step(130, before=_holding(intent))
        pair.close()
    assert seen[SHORT[0]], "some move should be shortened"
    if creature == "spider":  # a turning spider keeps its full turn on some shortened ticks, not on all
        assert any(seen[SHORT[1]]), seen[SHORT[1]]
        if intent is not None:
            assert not all(seen[SHORT[1]])
