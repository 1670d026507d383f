"""Anchoring's compiled passes (core.anchor's twins) leave every tick's targets and scores as the numpy path's.

Walks on ground whose pits' walls and whose edge leave some targets with no
foothold (the nearer-foothold fallback runs), turning while walking fast (the
turn lead near its cap asks numpy for its length) and strafing (the stagger
fades), in lock step with the pass (the two twins) on and off: every tick's
whole state must be the same bytes.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco import Terrain  # noqa: E402
from ecs_loco.core import jit  # noqa: E402
from ecs_loco.core.compiled import anchor as anchor_twins  # noqa: E402
from ecs_loco.simulation import Simulation  # noqa: E402

from lockstep import Lockstep  # noqa: E402

PASS = "anchor"
TWINS = ("ecs_loco.core.anchor.place_targets", "ecs_loco.core.anchor.score_targets")


def _pits(extent=6.0, cell=0.125):
    """Flat ground ``2 * extent`` wide with square pits 0.5 m wide and 0.8 m deep every 1.25 m (steep walls)."""
    n = round(2 * extent / cell) + 1
    axis = np.linspace(-extent, extent, n)
    X, Z = np.meshgrid(axis, axis)
    inside = (Z >= 1.0) & (np.mod(X + 100.0, 1.25) < 0.5) & (np.mod(Z, 1.25) < 0.5)
    return Terrain.from_heights(np.where(inside, -0.8, 0.0), cell, origin=(-extent, -extent))


#: The walkers' intents in turn, each held 60 ticks: turning while sprinting (the turn lead near its cap),
#: strafing (the stagger fades), straight on, and backing off sideways while turning.
INTENTS = [{"forward": 1.0, "turn": 1.0, "sprint": True}, {"strafe": 1.0}, {"forward": 1.0},
           {"forward": -0.7, "strafe": 0.7, "turn": -1.0}]


def _logging(monkeypatch, module, name: str) -> dict[bool, list]:
    """Patch ``module.name`` to log what each call returns under whether the pass was on; the log."""
    log: dict[bool, list] = {True: [], False: []}
    original = getattr(module, name)

    def logged(*args):
        got = original(*args)
        log[jit.PASSES[PASS].enabled].append(got)
        return got

    monkeypatch.setattr(module, name, logged)
    return log


def _walk_among_pits(creature: str, ticks: int = 360) -> None:
    """Two ``creature`` walk the pits taking :data:`INTENTS` in turn, in lock step with the pass on and off."""
    terrain = _pits()

    def make():
        sim = Simulation(terrain, seed=3)
        return sim, [sim.spawn(creature, x=x, z=z, heading_deg=h) for x, z, h in ((0.3, -2.0, 0.0), (-2.0, 0.0, 70.0))]

    with jit.use(True):
        pair = Lockstep(make, PASS)

        def drive(sim):
            t = pair.ticks
            if t % 60 == 0:
                for i, c in enumerate(pair.ids[pair.sims.index(sim)]):
                    sim.drive(c, **INTENTS[(t // 60 + i) % len(INTENTS)])

        pair.step(ticks, before=drive)
        pair.close()


@pytest.mark.parametrize("creature", ["spider", "alien_crab"])
def test_the_compiled_anchoring_passes_give_the_numpy_bits_tick_by_tick(creature, monkeypatch):
    statuses = _logging(monkeypatch, anchor_twins, "place_into")
    _walk_among_pits(creature)
    ran = statuses[True]
    assert len(ran) >= 360  # the compiled pass took every tick (a bare heightfield)
    assert not statuses[False]  # and none with the pass off
    assert ran.count(1) > 0, "no tick left a target without a foothold (the fallback untested)"
    assert ran.count(2) > 0, "no lead came near its cap (numpy's length untested)"


def test_a_ground_with_a_walkable_top_keeps_the_numpy_passes():
    rocky = _pits()
    rocky.add_box((0.0, 0.2, 0.0), (1.0, 0.4, 1.0), untraversable=False)
    assert rocky.bare_heightfield() is None
    field, footprint = _pits().bare_heightfield()
    assert footprint == (-6.0, 6.0, -6.0, 6.0) and field.nx == 97
    twin = jit.TWINS[TWINS[0]]
    args = [None] * 33
    args[12] = np.zeros(3, np.int64)  # limb_body
    args[30:32] = [0, 12]  # start, every
    assert not twin.applies(rocky, *args)
    assert twin.applies(_pits(), *args)
    # A crowd past the parallel threshold keeps the reference (its kernels have parallel builds).
    args[12] = np.zeros(jit.PARALLEL_ROWS, np.int64)
    assert not twin.applies(_pits(), *args)


def test_the_passes_name_the_argument_of_a_wrong_length_on_either_kernels():
    from ecs_loco.core import anchor

    rng = np.random.default_rng(0)
    B, L = 2, 6
    lb = np.repeat(np.arange(B), 3)
    body = [np.zeros((B, 3)), np.ones(B), np.zeros(B), np.zeros(B), np.zeros((B, 3)), np.ones(B), np.zeros(B),
            np.ones(B), np.ones(B), np.zeros(B, bool), np.ones(B), np.full(B, 0.3)]
    limb = [rng.normal(size=(L, 3)), np.zeros((L, 3)), np.zeros(L), np.zeros((L, 3)) + [0, 0.4, 0], np.ones(L),
            np.ones(L), np.full(L, 0.3), np.full(L, 0.2)]
    knobs = anchor.PlaceKnobs(0.85, 0.75, 0.5, 55.0)
    terrain = Terrain.flat(10.0)
    from ecs_loco.core.foothold_score import DEFAULT_TERMS

    def outputs(every=12):
        return (np.zeros((L, 3)), np.zeros(L, bool), np.zeros(L), np.zeros((L, 3)), np.zeros(L, bool), np.ones(L),
                np.zeros(L), 0, every, DEFAULT_TERMS)

    for flag in (False, True):
        with jit.use(flag):
            short = list(limb)
            short[4] = np.ones(L - 1)
            with pytest.raises(ValueError, match="reach must have one row per limb"):
                anchor.place_targets(terrain, *body, lb, *short, None, knobs, *outputs())
            bad = lb.copy()
            bad[2] = 5
            with pytest.raises(IndexError, match="limb_body must index the 2 bodies"):
                anchor.place_targets(terrain, *body, bad, *limb, None, knobs, *outputs())
            with pytest.raises(ValueError, match="every at least 1"):
                anchor.place_targets(terrain, *body, lb, *limb, None, knobs, *outputs(every=0))
            with pytest.raises(ValueError, match="every"):
                anchor.score_targets(terrain, np.zeros((L, 3)), np.zeros((L, 3)), np.ones(L), np.ones(L),
                                     np.ones(L, bool), 0, 0, np.ones(L), np.zeros(L))


def test_the_compiled_missed_foothold_pass_gives_the_numpy_bits_tick_by_tick(monkeypatch):
    """Ticks where some target found no foothold stay in the compiled passes (``settle_missed``), bit for bit."""
    from ecs_loco.core.compiled import anchor_miss

    settled = _logging(monkeypatch, anchor_miss, "settle_into")
    statuses = _logging(monkeypatch, anchor_twins, "place_into")
    _walk_among_pits("spider")
    missed = statuses[True].count(1)
    assert missed > 0, "no tick left a target without a foothold (the missed-foothold pass untested)"
    # Every such tick took the compiled pass, and only with the pass on.
    assert len(settled[True]) == missed and all(settled[True]) and not settled[False]
