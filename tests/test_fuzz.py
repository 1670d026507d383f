"""Random creatures, terrain, intents and parameter changes: no exception, no NaN, feet never slide."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from components import Transform
from ecs_loco import REFERENCE_CREATURES, Simulation, Terrain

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
