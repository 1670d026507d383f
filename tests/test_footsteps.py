"""Footstep events: the library system, its esper event and the facade callbacks."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from ecs_loco.components import MovementIntent, TipConstraint
from ecs_loco import Simulation, Terrain, reference_creature, spawn_creature
from ecs_loco.systems import (
    IK,
    PRIORITY,
    SYSTEM_ORDER,
    FootstepBatch,
    Footsteps,
    KeyframePlayback,
    LocomotionWorld,
    install,
)


class Listener:
    def __init__(self) -> None:
        self.batches: list[FootstepBatch] = []

    def __call__(self, batch) -> None:
        self.batches.append(batch)

    def on_footstep(self, batch) -> None:
        self.batches.append(batch)


def _walking_world(creature="spider"):
    terrain = Terrain.hills(40, amplitude=0.6, wavelength=10, seed=4)
    loco = LocomotionWorld(terrain)
    install(loco)
    made = spawn_creature(reference_creature(creature), terrain, rng=loco.rng)
    esper.component_for_entity(made.head, MovementIntent).forward = 1.0
    return loco, terrain, made


def test_footsteps_is_installed_after_ik_and_before_keyframe_playback(ecs):
    assert PRIORITY[IK] > PRIORITY[Footsteps] == 900 > PRIORITY[KeyframePlayback]
    assert SYSTEM_ORDER.index(Footsteps) == SYSTEM_ORDER.index(IK) + 1
    loco = LocomotionWorld(Terrain.flat(20.0))
    install(loco)
    assert esper.get_processor(Footsteps).priority == 900


@pytest.mark.slow
def test_every_landing_produces_exactly_one_event_on_the_ground_and_planted_feet_none(ecs):
    loco, terrain, made = _walking_world()
    listener = Listener()
    esper.set_handler("footstep", listener.on_footstep)
    tc = loco.limb[TipConstraint]
    total = 0
    for _ in range(240):
        before = len(listener.batches)
        planted_before = tc.planted.copy() if loco.L else None
        esper.process()
        tc = loco.limb[TipConstraint]
        landed = np.flatnonzero(loco.landed)
        new = listener.batches[before:]
        if len(landed) == 0:
            assert new == []
            continue
        assert len(new) == 1, "one dispatch per tick, with every landing of the tick"
        batch = new[0]
        assert batch.tick == loco.tick
        assert sorted(batch.limbs.tolist()) == sorted(loco.limb_entities[landed].tolist())
        assert len(set(batch.limbs.tolist())) == len(batch)
        rows = np.array([loco.limb_row[e] for e in batch.limbs.tolist()])
        # A landing ends a step: the foot was in the air before this tick (or lifted in it).
        assert np.all(tc.planted[rows])
        assert np.all(~planted_before[rows] | loco.lifted[rows])
        assert batch.bodies.tolist() == loco.body_entities[loco.limb_body[rows]].tolist()
        ground = terrain.height_at(batch.positions[:, 0], batch.positions[:, 2])
        np.testing.assert_allclose(batch.positions[:, 1], ground, atol=1e-9)
        np.testing.assert_allclose(batch.positions, tc.position[rows])
        assert np.all(batch.speeds >= 0.0) and np.all(np.isfinite(batch.speeds))
        assert not batch.positions.flags.writeable
        total += len(batch)
    # Feet planted the whole time produced nothing: the count is exactly the landings.
    assert total > 8
    assert len({e for b in listener.batches for e in b.limbs.tolist()}) == len(made.limbs)


def test_a_creature_standing_still_hears_no_footsteps(ecs):
    terrain = Terrain.flat(20.0)
    loco = LocomotionWorld(terrain)
    install(loco)
    spawn_creature(reference_creature("spider"), terrain, rng=loco.rng)
    for _ in range(60):  # let the starting pattern settle
        esper.process()
    listener = Listener()
    esper.set_handler("footstep", listener.on_footstep)
    for _ in range(120):
        esper.process()
        assert not loco.landed.any()
    assert listener.batches == []


def test_a_removed_handler_stops_receiving(ecs):
    _walking_world()
    kept, removed = Listener(), Listener()
    # Callable objects, not bound methods: esper 3.9's remove_handler cannot find a bound method.
    esper.set_handler("footstep", kept)
    esper.set_handler("footstep", removed)
    for _ in range(120):
        esper.process()
    assert len(removed.batches) > 0
    esper.remove_handler("footstep", removed)
    heard = len(removed.batches)
    kept_before = len(kept.batches)
    for _ in range(120):
        esper.process()
    assert len(removed.batches) == heard
    assert len(kept.batches) > kept_before


@pytest.mark.slow
def test_simulation_on_footstep_gives_creature_ids_limb_names_and_stops_after_off_footstep():
    sim = Simulation(Terrain.flat(60.0), record_metrics=False)
    a = sim.spawn("mech_spider", x=-3.0)
    b = sim.spawn("spider", x=3.0)
    sim.drive(a, forward=1.0)
    sim.drive(b, forward=1.0, sprint=True)
    calls = []
    sim.on_footstep(calls.append)
    sim.step(180)
    assert calls, "walking creatures land feet"
    names = {a: {l.name for l in sim.limbs(a)}, b: {l.name for l in sim.limbs(b)}}
    ticks = [steps[0].tick for steps in calls]
    assert ticks == sorted(set(ticks)), "at most one call per tick"
    for steps in calls:
        assert len({s.tick for s in steps}) == 1
        for s in steps:
            assert s.creature in (a, b)
            assert s.limb in names[s.creature]
            assert len(s.position) == 3 and all(isinstance(v, float) for v in s.position)
            assert s.speed >= 0.0
    assert {s.creature for steps in calls for s in steps} == {a, b}
    sprinter = [s.speed for steps in calls for s in steps if s.creature == b]
    walker = [s.speed for steps in calls for s in steps if s.creature == a]
    assert np.median(sprinter) > np.median(walker)
    sim.off_footstep(calls.append)
    heard = len(calls)
    sim.step(120)
    assert len(calls) == heard
    with pytest.raises(ValueError, match="callback"):
        sim.off_footstep(calls.append)
    with pytest.raises(TypeError, match="callback"):
        sim.on_footstep(42)
    sim.close()
