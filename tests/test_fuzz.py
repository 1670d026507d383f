"""Random creatures, terrain, intents and parameter changes: no exception, no NaN, feet never slide."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ecs_loco.components import Transform
from ecs_loco import REFERENCE_CREATURES, Simulation, Terrain

pytestmark = pytest.mark.slow

INTENT = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def worlds(draw):
    seed = draw(st.integers(0, 10_000))
    amplitude = draw(st.floats(0.0, 2.0))
    wavelength = draw(st.floats(3.0, 20.0))
    terrain = Terrain.hills(50.0, amplitude=amplitude, wavelength=wavelength, seed=seed)
    for _ in range(draw(st.integers(0, 4))):
        terrain.add_box(
            (draw(st.floats(-15, 15)), draw(st.floats(0, 2)), draw(st.floats(-15, 15))),
            (draw(st.floats(0.2, 6)), draw(st.floats(0.1, 3)), draw(st.floats(0.2, 6))),
            yaw_deg=draw(st.floats(0, 180)),
            untraversable=draw(st.booleans()),
        )
    creatures = draw(st.lists(st.sampled_from(list(REFERENCE_CREATURES)), min_size=1, max_size=3))
    plan = draw(
        st.lists(
            st.tuples(INTENT, INTENT, INTENT, st.booleans(), st.floats(0.5, 1.5), st.floats(0.2, 5.0), st.booleans()),
            min_size=3,
            max_size=8,
        )
    )
    return seed, terrain, creatures, plan


# Derandomized so CI runs the same worlds every time; raise max_examples locally to search wider.
@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(worlds())
def test_random_worlds_and_intents_never_break_a_tick(world):
    seed, terrain, creatures, plan = world
    sim = Simulation(terrain, seed=seed)
    ids = [sim.spawn(name, x=-8.0 + 8.0 * k, z=-12.0 + 5.0 * k, heading_deg=37.0 * k) for k, name in enumerate(creatures)]
    for forward, strafe, turn, sprint, step_scale, weight, mid_step in plan:
        for b in ids:
            sim.drive(b, forward=forward, strafe=strafe, turn=turn, sprint=sprint)
            sim.set_params(b, step_size_scale=step_scale, body_weight=weight, realign_mid_step=mid_step)
        sim.step(30)
        w = sim.world
        assert np.all(np.isfinite(w.joints))
        assert np.all(np.isfinite(w.body[Transform].position))
        assert np.all(np.isfinite(w.body[Transform].rotation))
    for b in ids:
        m = sim.metrics(b)
        assert m["foot_skate_max_m"] == 0.0
        assert m["neighbour_violations"] == 0
        assert np.isfinite(m["stability_margin_min_m"])


ACTIONS = ("drive", "params", "spawn", "despawn", "remove_limb", "autopilot", "teleport", "push")


@st.composite
def fault_plans(draw):
    seed = draw(st.integers(0, 10_000))
    terrain = Terrain.hills(40.0, amplitude=draw(st.floats(0.0, 1.5)), wavelength=draw(st.floats(4.0, 16.0)), seed=seed)
    for _ in range(draw(st.integers(0, 3))):
        terrain.add_sphere((draw(st.floats(-12, 12)), draw(st.floats(-0.5, 0.3)), draw(st.floats(-12, 12))),
                           draw(st.floats(0.2, 1.0)))
    steps = draw(st.lists(st.tuples(st.sampled_from(ACTIONS), st.integers(0, 1000), INTENT, INTENT, INTENT,
                                    st.booleans(), st.floats(0.0, 10.0), st.floats(0.3, 2.0)), min_size=4, max_size=8))
    return seed, terrain, steps


# Creatures come and go, lose legs, get pushed, lifted, re-weighted and sent along paths between ticks.
@settings(max_examples=8, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(fault_plans())
def test_random_faults_and_changes_at_run_time_never_break_a_tick_or_slide_a_foot(plan):
    seed, terrain, steps = plan
    sim = Simulation(terrain, seed=seed)
    names = list(REFERENCE_CREATURES)
    live = [sim.spawn("spider", x=-6.0, z=-6.0), sim.spawn("centipede", x=6.0, z=-4.0, heading_deg=20.0)]
    ticks = 0
    for action, k, a, b, c, flag, weight, scale in steps:
        body = live[k % len(live)] if live else None
        if action == "spawn" or body is None:
            live.append(sim.spawn(names[k % len(names)], x=-10.0 + (k % 5) * 5.0, z=8.0, heading_deg=float(k)))
        elif action == "drive":
            sim.drive(body, forward=a, strafe=b, turn=c, sprint=flag)
        elif action == "params":
            sim.set_params(body, body_weight=weight, limb_weight=10.0 - weight, step_size_scale=scale,
                           step_height=0.2 * scale, realign_mid_step=flag)
        elif action == "despawn" and len(live) > 1:
            sim.despawn(live.pop(k % len(live)))
        elif action == "remove_limb" and len(sim.limbs(body)) > 2:
            before = [(l.name, l.opposite) for l in sim.limbs(body)]
            try:
                sim.remove_limb(body, k % len(sim.limbs(body)))
            except ValueError as e:
                # Refused only when it would leave a leg with nobody across; then nothing changed.
                assert "no limb on the other side" in str(e)
                assert [(l.name, l.opposite) for l in sim.limbs(body)] == before
        elif action == "autopilot":
            x, _, z = sim.pose(body).body_position
            sim.autopilot(body, [(x + 5.0 * a, z + 5.0 * b), (x, z)], sprint=flag, give_up_seconds=1.0)
        elif action == "teleport":
            sim.teleport(body, height=2.0 * abs(a))
        elif action == "push":
            sim.push(body, a, b)
        n = 20 + k % 25
        sim.step(n)
        ticks += n
        w = sim.world
        assert np.all(np.isfinite(w.joints)) and np.all(np.isfinite(w.com))
        assert np.all(np.isfinite(w.body[Transform].position)) and np.all(np.isfinite(w.body[Transform].rotation))
    assert ticks >= 80
    for body in live:
        m = sim.metrics(body)
        assert m["foot_skate_max_m"] == 0.0, m
        assert np.isfinite(m["stability_margin_min_m"])
