"""Same seed and inputs, same bits: across spawns and despawns, through a save game, and in a replay."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import Simulation, Terrain
from ecs_loco.replay import Recording, replay
from ecs_loco.snapshot import dumps, loads


def state(sim: Simulation) -> dict:
    """Every packed column, the drawn joints, the centre of mass, the clock and every creature's metrics."""
    w = sim.world
    out = {"tick": np.array(w.tick), "joints": w.joints.copy(), "com": w.com.copy()}
    for group, tables in (("body", w.body), ("limb", w.limb)):
        for cls, table in tables.items():
            for name, col in table.columns.items():
                out[f"{group}.{cls.__name__}.{name}"] = col.copy()
    for n, cid in enumerate(sim.creatures()):
        for k, v in sim.metrics(cid).items():
            out[f"metrics.{n}.{k}"] = np.array(v)
    return out


def assert_same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k, v in a.items():
        assert v.shape == b[k].shape and np.array_equal(v, b[k]), k


def terrain() -> Terrain:
    t = Terrain.hills(60.0, amplitude=1.0, wavelength=10.0, seed=5)
    t.add_box((6.0, 1.0, 8.0), (4.0, 2.0, 0.4), yaw_deg=30.0)
    t.add_sphere((-4.0, -0.2, 6.0), 0.5)
    return t


def first_half(sim: Simulation) -> list[int]:
    a = sim.spawn("spider", x=-3.0, z=0.0)
    b = sim.spawn("centipede", x=4.0, z=0.0, heading_deg=30.0)
    sim.drive(a, forward=1.0, turn=0.3)
    sim.autopilot(b, [(4.0, 10.0), (-6.0, 12.0)], radius=0.8)
    sim.run(0.75)
    c = sim.spawn("mech_spider", x=0.0, z=-12.0)
    sim.drive(c, strafe=0.5, sprint=True)
    sim.run(0.5)
    sim.despawn(a)
    sim.set_params(c, step_size_scale=0.8, body_weight=3.0)
    d = sim.spawn("alien_crab", x=-8.0, z=-8.0, heading_deg=-45.0)  # spawned, then the snapshot below
    sim.drive(d, forward=0.7)
    return [b, c, d]


def second_half(sim: Simulation, ids: list[int]) -> None:
    _, c, d = ids
    sim.run(0.5)
    sim.remove_limb(d, "R2")
    sim.drive(c, forward=1.0, turn=-0.5)
    sim.run(0.5)
    e = sim.spawn("spider", x=10.0, z=-10.0)  # its starting pattern draws from the world's generator
    sim.drive(e, forward=1.0)
    sim.run(0.25)


@pytest.mark.slow
def test_the_same_seed_and_inputs_give_bit_identical_states_across_spawns_and_despawns():
    runs = []
    for _ in range(2):
        sim = Simulation(terrain(), seed=7)
        second_half(sim, first_half(sim))
        runs.append(state(sim))
    assert_same(*runs)
    other = Simulation(terrain(), seed=8)
    second_half(other, first_half(other))
    # A different seed changes the starting-pattern jitter, hence the walk.
    assert not np.array_equal(runs[0]["limb.TipConstraint.position"], state(other)["limb.TipConstraint.position"])


@pytest.mark.slow
@pytest.mark.parametrize("as_bytes", [False, True])
def test_a_restored_snapshot_continues_exactly_as_if_never_interrupted(as_bytes):
    sim = Simulation(terrain(), seed=3)
    ids = first_half(sim)
    snap = sim.snapshot()
    if as_bytes:
        snap = loads(dumps(snap))
    second_half(sim, ids)
    uninterrupted = state(sim)

    restored = Simulation.from_snapshot(snap)
    assert restored.creatures() == ids  # a save game keeps its creature ids
    second_half(restored, ids)
    assert_same(uninterrupted, state(restored))


@pytest.mark.slow
def test_restoring_into_the_same_simulation_rewinds_it():
    sim = Simulation(terrain(), seed=3)
    ids = first_half(sim)
    sim.run(0.5)
    snap = sim.snapshot()
    second_half(sim, ids)
    once = state(sim)
    sim.restore(snap)
    second_half(sim, ids)
    assert_same(once, state(sim))


@pytest.mark.slow
def test_a_snapshot_is_a_copy_the_run_does_not_change():
    sim = Simulation(terrain(), seed=3)
    ids = first_half(sim)
    snap = sim.snapshot()
    frozen = dumps(snap)
    second_half(sim, ids)
    assert dumps(snap) == frozen


@pytest.mark.slow
def test_a_recorded_run_replays_to_the_same_bits():
    sim = Simulation(terrain(), seed=11)
    ids = first_half(sim)
    rec = sim.record_inputs()
    second_half(sim, ids)
    sim.stop_recording()
    sim.run(0.25)  # after the recording stopped: not part of it
    assert isinstance(rec, Recording) and rec.ticks == 75
    played = replay(rec)
    sim_again = Simulation.from_snapshot(rec.start)
    second_half(sim_again, ids)
    assert_same(state(sim_again), state(played.sim))
    # Ids of creatures spawned during the recording map to the replay's ids.
    spawned = [result for name, _, _, result in rec.events if name == "spawn"]
    assert len(spawned) == 1 and played.ids[spawned[0]] in played.sim.creatures()


@pytest.mark.slow
def test_a_recording_from_the_first_tick_replays_a_whole_game():
    sim = Simulation(Terrain.flat(40.0), seed=2)
    rec = sim.record_inputs()
    a = sim.spawn("spider")
    sim.drive(a, forward=1.0)
    sim.run(1.0)
    b = sim.spawn("alien_crab", x=5.0, z=0.0)
    sim.autopilot(b, [(5.0, 6.0)])
    sim.run(1.0)
    sim.despawn(a)
    sim.run(0.5)
    played = replay(rec).sim
    assert_same(state(sim), state(played))


def test_creature_ids_are_distinct_across_simulations_and_refused_by_the_other():
    one, two = Simulation(Terrain.flat(30.0)), Simulation(Terrain.flat(30.0))
    a, b = one.spawn("spider"), two.spawn("spider")
    assert a != b
    with pytest.raises(ValueError, match="not a live procedural creature"):
        two.drive(a, forward=1.0)
    with pytest.raises(ValueError, match="not a live procedural creature"):
        one.despawn(b)
    two.step(1)
    assert two.creatures() == [b]
