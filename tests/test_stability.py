"""Stability-gated lift-off, the lift-off queue and LocomotionWorld.support_margin ."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.components import Body, TipConstraint, Transform
from ecs_loco import Simulation, Terrain
from ecs_loco.core.support import support_margin
from ecs_loco.creatures import THESIS_RULES
from ecs_loco.scenarios import SCENARIOS, run_scenario
from ecs_loco.systems.support import group_com, support_groups


def _hills_run(creature: str, **params):
    return run_scenario(creature, "hills", params=params)


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["spider", "centipede"])
def test_the_stability_margin_stays_positive_on_at_least_99_percent_of_hill_ticks(creature):
    sim, body = _hills_run(creature)
    m = sim.metrics(body)
    assert m["stable_fraction"] >= 0.99
    assert m["progress_m"] >= 0.8 * m["commanded_m"]
    assert m["foot_skate_max_m"] == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["mech_spider", "alien_crab"])
def test_four_legged_creatures_keep_the_margin_positive_on_99_percent_of_hill_ticks(creature):
    # With the crawl (Body.crawl, on by default) held to walking speed: measured 1.0 and 1.0; 0.79 and 0.48 with
    # crawl=False. By default a quadruped asked for its walking speed walks a lateral-sequence walk instead
    # (duty below 0.75, statically unstable phases allowed) and crawls only when asked to walk slowly.
    sc = SCENARIOS["hills"]
    sim = Simulation(sc.terrain(), seed=0)
    sim.set_tuning(rhythm={"crawl_below": 1.0})
    body = sim.spawn(creature, x=sc.start[0], z=sc.start[1], heading_deg=sc.start[2])
    sim.drive(body, **sc.drive)
    sim.run(sc.seconds)
    m = sim.metrics(body)
    assert m["stable_fraction"] >= 0.99
    assert m["foot_skate_max_m"] == 0.0


#: Measured with the stability gate and the other beyond-the-thesis behaviours absent: hills, 4 s, seed 0.
BEFORE = {
    "mech_spider": ([0.0, 1.3253246648420134, -3.1570666958610043], -10.688105883557984, 0.7125),
    "spider": ([0.0, 1.1043353295840173, 1.0189375940127317], 13.383160581780851, 1.0),
}


@pytest.mark.slow
@pytest.mark.parametrize("creature", list(BEFORE))
def test_switching_the_issue_7_behaviours_off_gives_the_behaviour_from_before_bit_for_bit(creature):
    sim = Simulation(Terrain.hills(80.0, amplitude=1.5, wavelength=14.0, seed=3), seed=0)
    body = sim.spawn(creature, x=0.0, z=-8.0)
    # Before, the body also tilted only while every foot was planted (the thesis's rule, in THESIS_RULES).
    sim.set_params(body, **THESIS_RULES)
    sim.drive(body, forward=1.0, sprint=(creature == "spider"))
    sim.run(4.0)
    w = sim.world
    position, tips, stable = BEFORE[creature]
    assert w.body[Transform].position[0].tolist() == position
    assert float(w.limb[TipConstraint].position.sum()) == tips
    assert sim.metrics(body)["stable_fraction"] == stable


@pytest.mark.slow
def test_support_margin_is_written_every_tick_for_every_body_and_matches_the_exact_kernel():
    sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=12.0, seed=1), record_metrics=False)
    ids = [sim.spawn(c, x=x) for c, x in (("spider", -6.0), ("mech_spider", 0.0), ("centipede", 6.0))]
    for i in ids:
        sim.drive(i, forward=1.0)
    w = sim.world
    for _ in range(40):
        sim.step(3)
        assert w.support_margin.shape == (w.B,)
        assert np.all(np.isfinite(w.support_margin))
        groups = support_groups(w)
        tc = w.limb[TipConstraint]
        slots = groups.slots
        pts = tc.position[np.maximum(slots, 0)][..., [0, 2]]
        mask = (slots >= 0) & tc.planted[np.maximum(slots, 0)]
        exact = support_margin(pts, mask, group_com(w, groups)[:, [0, 2]])
        np.testing.assert_allclose(w.support_margin, exact[groups.body_group], atol=1e-9)
    # A centipede's sections share one support polygon: the whole chain's feet.
    rows = sim.body_rows([ids[2]])
    chain = w.chain_root[rows[0]]
    assert len(set(w.support_margin[w.chain_root == chain].tolist())) == 1


def test_support_margin_is_empty_in_a_world_without_bodies():
    sim = Simulation(Terrain.flat(20.0))
    sim.step(2)
    assert sim.world.support_margin.shape == (0,)


@pytest.mark.slow
def test_a_limb_held_back_counts_its_waiting_time_and_it_resets_when_it_lifts():
    sim = Simulation(Terrain.flat(60.0), record_metrics=False)
    body = sim.spawn("spider")
    sim.drive(body, forward=1.0, sprint=True)
    sim.step(1)
    w = sim.world
    tc = w.limb[TipConstraint]
    seen_waiting = False
    for _ in range(240):
        before = tc.waiting.copy()
        sim.step(1)
        tc = w.limb[TipConstraint]
        # Only limbs that lifted this tick or stopped wanting go back to 0; the rest count up by dt.
        grew = np.isclose(tc.waiting, before + w.dt)
        assert np.all(grew | (tc.waiting == 0.0))
        assert np.all(tc.waiting[w.lifted] == 0.0)
        seen_waiting |= bool(np.any(tc.waiting > 0.0))
    assert seen_waiting, "a sprinting spider's legs queue behind their neighbours"


@pytest.mark.slow
def test_a_spider_with_stable_lift_never_lifts_a_leg_the_other_feet_could_not_spare():
    # Six legs left (two removed): lifting a leg can now take the centre of mass out.
    # (Six-legged bodies are gated only when asked: GateTuning.static_min_limbs.)
    sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=12.0, seed=2))
    sim.world.tuning = sim.world.tuning.replace(gate={"static_min_limbs": 5})
    body = sim.spawn("spider", z=-10.0)
    names = [limb.name for limb in sim.limbs(body)]
    sim.remove_limb(body, names[0])
    sim.remove_limb(body, names[3])
    sim.drive(body, forward=1.0)
    sim.run(8.0)
    on = sim.metrics(body)
    sim2 = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=12.0, seed=2))
    body2 = sim2.spawn("spider", z=-10.0)
    sim2.remove_limb(body2, names[0])
    sim2.remove_limb(body2, names[3])
    sim2.set_params(body2, stable_lift=False)
    sim2.drive(body2, forward=1.0)
    sim2.run(8.0)
    off = sim2.metrics(body2)
    assert on["stable_fraction"] >= off["stable_fraction"]
    assert on["stable_fraction"] >= 0.99
    # Measured along its smoothed path: 0.43 of the commanded distance (the tick-by-tick sum, sway included, 0.70).
    assert on["progress_m"] >= 0.4 * on["commanded_m"]


def test_stability_margin_is_a_body_parameter_with_a_checked_range():
    assert Body().stability_margin == pytest.approx(0.05)
    with pytest.raises(ValueError, match="stability_margin"):
        Body(stability_margin=0.9)
    sim = Simulation(Terrain.flat(20.0))
    body = sim.spawn("spider")
    sim.set_params(body, stability_margin=0.1)
    assert sim.params(body)["stability_margin"] == pytest.approx(0.1)
