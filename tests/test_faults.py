"""Faults and changes at run time: nothing breaks, nobody else is touched, no NaN, no sliding feet."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.components import TipConstraint, Transform
from ecs_loco import Simulation, Terrain


def finite(sim: Simulation) -> bool:
    w = sim.world
    return all(np.all(np.isfinite(a)) for a in (w.joints, w.com, w.body[Transform].position, w.body[Transform].rotation,
                                                w.limb[TipConstraint].position))


def trace(sim: Simulation, body: int, seconds: float, every: int = 6) -> np.ndarray:
    """Drawn tips of ``body`` sampled every few ticks for ``seconds``: ``(samples, L, 3)``."""
    out = []
    for _ in range(round(seconds / sim.dt / every)):
        sim.step(every)
        out.append(sim.pose(body).tips)
    return np.array(out)


@pytest.mark.slow
def test_spawning_and_despawning_others_mid_run_leaves_a_creature_bit_for_bit_unaffected():
    def run(crowd: bool) -> np.ndarray:
        sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=12.0, seed=2), seed=4)
        a = sim.spawn("spider", x=0.0, z=-10.0)
        sim.drive(a, forward=1.0, turn=0.2)
        sim.step(30)
        others = []
        if crowd:
            others = [sim.spawn(n, x=-12.0 + 8.0 * k, z=8.0) for k, n in enumerate(("centipede", "mech_spider"))]
            for o in others:
                sim.drive(o, forward=1.0)
        sim.step(40)
        if crowd:
            sim.despawn(others[0])
            sim.remove_limb(others[1], 0)
        tips = trace(sim, a, 1.0)
        assert finite(sim)
        return tips

    assert np.array_equal(run(False), run(True))


@pytest.mark.slow
def test_a_creature_that_loses_a_leg_mid_step_walks_on_with_its_pairing_updated():
    sim = Simulation(Terrain.flat(60.0), seed=1)
    spider = sim.spawn("spider", x=0.0, z=-10.0)
    sim.drive(spider, forward=1.0)
    sim.step(20)
    while sim.pose(spider).planted[2]:  # wait until L2 is in the air, then take it off
        sim.step(1)
    names = [info.name for info in sim.limbs(spider)]
    sim.remove_limb(spider, "L2")
    info = sim.limbs(spider)
    assert [i.name for i in info] == [n for n in names if n != "L2"]
    by_name = {i.name: k for k, i in enumerate(info)}
    # R2 lost its opposite: it is paired with the nearest leg across the body, never itself.
    r2 = by_name["R2"]
    assert info[r2].opposite != r2 and info[info[r2].opposite].side == "left"
    # L1 and L3 became neighbours, so they are not in the air together either.
    sim.step(1)
    w = sim.world
    rows = {n: w.limb_row[e] for n, e in zip([i.name for i in info], sim.entities(spider)["limbs"])}
    assert rows["L3"] in w.neighbours[rows["L1"]]
    before = sim.pose(spider).body_position.copy()
    sim.run(5.0)
    m = sim.metrics(spider)
    assert finite(sim)
    assert sim.pose(spider).body_position[2] - before[2] > 4.0  # still walking, at most slowed
    assert m["foot_skate_max_m"] == 0.0
    assert m["neighbour_violations"] == 0
    assert len(sim.pose(spider).tips) == 7


@pytest.mark.slow
def test_a_crab_can_lose_legs_down_to_two():
    sim = Simulation(Terrain.flat(40.0))
    crab = sim.spawn("alien_crab")
    sim.drive(crab, forward=1.0)
    sim.remove_limb(crab, "L1")
    sim.run(1.0)
    sim.remove_limb(crab, 0)
    sim.run(1.0)
    assert len(sim.limbs(crab)) == 2 and finite(sim)
    with pytest.raises(ValueError, match="at least two limbs"):
        sim.remove_limb(crab, 0)
    assert sim.metrics(crab)["foot_skate_max_m"] == 0.0


def test_weights_and_step_parameters_changed_mid_step_break_nothing():
    sim = Simulation(Terrain.hills(50.0, amplitude=0.8, wavelength=10.0, seed=6), seed=2)
    a = sim.spawn("mech_spider", x=0.0, z=-8.0)
    b = sim.spawn("centipede", x=8.0, z=-8.0)
    for body in (a, b):
        sim.drive(body, forward=1.0, turn=0.3)
    mid_step = 0
    for k in range(12):
        sim.step(7)  # uneven, so changes land while legs are in the air
        mid_step += not all(sim.pose(a).planted) and not all(sim.pose(b).planted)
        for body in (a, b):
            sim.set_params(body, body_weight=[0.0, 10.0, 1.0][k % 3], limb_weight=[1.0, 0.0, 10.0][k % 3],
                           step_size_scale=[0.5, 1.5][k % 2], step_height=[0.1, 0.9][k % 2],
                           sprint_multiplier=[1.0, 4.0][k % 2])
        assert finite(sim)
        for body in (a, b):
            pose = sim.pose(body)
            # The centre of mass stays on the creature (the Unity original sent it to (1, 1, 1)).
            com = sim.world.com[[sim.world.body_row[e] for e in sim.entities(body)["bodies"]]]
            assert np.all(np.linalg.norm(com - pose.sections, axis=1) < 3.0)
    assert mid_step >= 3
    for body in (a, b):
        m = sim.metrics(body)
        assert m["foot_skate_max_m"] == 0.0 and m["neighbour_violations"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["spider", "centipede"])
def test_a_creature_put_high_above_the_ground_settles_onto_it(creature):
    sim = Simulation(Terrain.hills(40.0, amplitude=0.5, wavelength=10.0, seed=1))
    body = sim.spawn(creature)
    settled = sim.pose(body).body_position.copy()
    sim.teleport(body, height=3.0)
    assert sim.pose(body).body_position[1] == pytest.approx(settled[1] + 3.0)
    sim.run(2.0)
    pose = sim.pose(body)
    g, _ = sim.terrain.ground_at(pose.tips[:, 0], pose.tips[:, 2])
    assert np.all(pose.planted)
    assert np.allclose(pose.tips[:, 1], g, atol=1e-9)  # every foot on the ground
    assert pose.body_position[1] == pytest.approx(settled[1], abs=0.05)
    assert finite(sim)
    sim.drive(body, forward=1.0)
    before = sim.metrics(body)["progress_m"]
    sim.run(2.0)
    assert sim.metrics(body)["progress_m"] > before + 1.0


def test_a_creature_pushed_off_the_terrain_edge_keeps_its_last_footholds():
    sim = Simulation(Terrain.flat(20.0))
    body = sim.spawn("spider", x=0.0, z=8.0)
    sim.step(2)
    held = sim.pose(body).tips.copy()
    _, moved = sim.push(body, 0.0, 3.0)  # as far as the planted legs allow, toward the edge at z = 10
    assert moved > 0.2
    sim.drive(body, forward=1.0)  # and is asked to walk on into nothing
    sim.run(2.0)
    pose = sim.pose(body)
    _, inside = sim.terrain.ground_at(pose.tips[:, 0], pose.tips[:, 2])
    assert np.all(inside)  # no foot reaches into nothing
    assert np.all(pose.targets[:, 2] <= 10.0)
    assert finite(sim)
    assert sim.metrics(body)["foot_skate_max_m"] == 0.0
    # Feet whose way on leads off the edge stay on their last footholds.
    stayed = np.all(pose.tips == held, axis=1)
    assert np.any(stayed & pose.planted)


@pytest.mark.slow
def test_a_creature_pushed_over_a_pit_keeps_its_feet_on_the_rim():
    cell = 0.1
    n = 201
    x = -10.0 + np.arange(n) * cell
    pit = (np.abs(x[None, :]) < 1.0) & (np.abs(x[:, None]) < 1.0)
    terrain = Terrain.from_heights(np.where(pit, -6.0, 0.0), cell, origin=(-10.0, -10.0))
    sim = Simulation(terrain)
    body = sim.spawn("alien_crab", x=0.0, z=-1.4)
    sim.step(2)
    sim.push(body, 0.0, 3.0)  # toward the pit, as far as the legs allow
    assert sim.pose(body).body_position[2] > -1.0  # the body origin is over the hole
    sim.drive(body, forward=1.0)
    sim.run(2.0)
    pose = sim.pose(body)
    assert finite(sim)
    assert np.all(pose.tips[pose.planted, 1] > -1e-9)  # planted only on the rim, never down the hole
    assert np.all(np.abs(pose.targets[:, 1]) < 1e-9)
    assert sim.metrics(body)["foot_skate_max_m"] == 0.0


def test_a_centipede_section_that_loses_a_leg_pairs_the_other_with_a_leg_across_on_a_neighbouring_section():
    sim = Simulation(Terrain.flat(40.0))
    centipede = sim.spawn("centipede")
    sim.drive(centipede, forward=1.0)
    sim.run(0.5)
    sim.remove_limb(centipede, "L3")
    # Legs that were already in the air together when they became partners cannot be held apart: those
    # steps finish (within one step's duration), and from then on the new pair never lifts together.
    limbs = sim.limbs(centipede)
    r3 = [l.name for l in limbs].index("R3")
    step_ticks = int(np.ceil(1.0 / sim.world.dt))
    for _ in range(step_ticks):
        planted = sim.pose(centipede).planted
        if planted[r3] or planted[limbs[r3].opposite]:
            break
        sim.step(1)
    carried = sim.metrics(centipede)["neighbour_violations"]
    assert carried < step_ticks
    sim.run(2.0)
    limbs = sim.limbs(centipede)
    info = {l.name: l for l in limbs}
    assert "L3" not in info and finite(sim)
    # R3's section has no left leg now: its partner is the nearest left leg on a neighbouring section.
    assert limbs[info["R3"].opposite].name in ("L2", "L4")
    m = sim.metrics(centipede)
    assert m["foot_skate_max_m"] == 0.0 and m["neighbour_violations"] == carried


def test_removing_the_last_leg_on_one_side_is_refused_and_changes_nothing():
    sim = Simulation(Terrain.flat(40.0))
    crab = sim.spawn("alien_crab")
    sim.remove_limb(crab, "L1")
    before = [(l.name, l.side) for l in sim.limbs(crab)]
    with pytest.raises(ValueError, match="no limb on the other side"):
        sim.remove_limb(crab, "L2")
    assert [(l.name, l.side) for l in sim.limbs(crab)] == before
    sim.drive(crab, forward=1.0)
    sim.run(1.0)
    assert finite(sim) and sim.metrics(crab)["foot_skate_max_m"] == 0.0
