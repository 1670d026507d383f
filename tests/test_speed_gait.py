"""Gait follows speed: duty factor and step timing change with the body's speed."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ecs_loco.components import Body, Motion, MovementIntent, TipConstraint
from ecs_loco import Simulation, Terrain
from ecs_loco.core.rhythm import alexander_period, stance_rate, stride_period
from ecs_loco.systems.stepping.rhythm import GRAVITY, leg_layout
from ecs_loco.systems.stepping.swing import step_duration

#: (forward intent, sprint) from a slow walk to a sprint.
SPEEDS = ((0.25, False), (0.5, False), (1.0, False), (1.0, True))


def _duty(creature: str, forward: float, sprint: bool, **params):
    """Measured duty factor (share of limb-ticks planted) and the most legs of the body in the air at once."""
    sim = Simulation(Terrain.flat(200.0), record_metrics=False)
    body = sim.spawn(creature, z=-60.0)
    if params:
        sim.set_params(body, **params)
    sim.drive(body, forward=forward, sprint=sprint)
    sim.run(1.5)  # up to speed
    w = sim.world
    planted, most_up = 0.0, 0
    ticks = 240
    for _ in range(ticks):
        sim.step(1)
        up = ~w.limb[TipConstraint].planted
        planted += 1.0 - up.mean()
        most_up = max(most_up, int(up.sum()))
    return planted / ticks, most_up, w.L


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["spider", "mech_spider"])
def test_the_measured_duty_factor_falls_monotonically_from_a_slow_walk_to_a_sprint(creature):
    duties = []
    for forward, sprint in SPEEDS:
        duty, most_up, legs = _duty(creature, forward, sprint)
        duties.append(duty)
        assert most_up < legs, "never all of a body's legs in the air"
    assert all(a > b for a, b in itertools.pairwise(duties)), duties
    # A slow walk is a wave gait (most feet down), a sprint close to a trot or alternating tetrapods.
    assert duties[0] > 0.85
    assert duties[-1] < 0.8


@pytest.mark.slow
def test_speed_gait_lowers_the_sprint_duty_factor_below_the_thesis_rule():
    with_gait, _, _ = _duty("spider", 1.0, True)
    without, _, _ = _duty("spider", 1.0, True, speed_gait=False)
    assert with_gait < without


def _one_spider_world():
    sim = Simulation(Terrain.flat(40.0), record_metrics=False)
    body = sim.spawn("spider")
    sim.step(1)
    return sim, body, sim.world


def test_step_duration_is_the_thesis_rule_when_speed_gait_is_off():
    sim, body, w = _one_spider_world()
    sim.set_params(body, speed_gait=False)
    idx = np.arange(w.L)
    b = w.limb_body[idx]
    P = w.body[Body]
    base = w.limb_weight() / P.step_speed[b]
    w.body[Motion].velocity[:] = [0.0, 0.0, 5.0]
    np.testing.assert_array_equal(step_duration(w, idx, b), base)
    w.body[MovementIntent].sprint[:] = True
    np.testing.assert_array_equal(step_duration(w, idx, b), base / P.sprint_multiplier[b])


def test_step_duration_shortens_continuously_with_speed_above_walking_speed():
    _sim, _body, w = _one_spider_world()
    idx = np.arange(w.L)
    b = w.limb_body[idx]
    P = w.body[Body]
    walk = float(P.movement_speed[0] / w.body_weight()[0])
    base = w.limb_weight() / P.step_speed[b]
    durations = []
    for v in np.linspace(0.0, 3.0 * walk, 31):
        w.body[Motion].velocity[:] = [0.0, 0.0, v]
        durations.append(step_duration(w, idx, b)[0])
    durations = np.array(durations)
    assert np.all(np.diff(durations) <= 0.0)
    # Up to walking speed: the thesis's duration; at sprint speed sqrt(multiplier) faster, never faster.
    np.testing.assert_allclose(durations[:11], base[0])
    sprint = float(P.sprint_multiplier[0])
    assert durations[20] == pytest.approx(base[0] / np.sqrt(sprint))
    assert durations.min() >= base[0] / sprint
    # No jumps: neighbouring speeds give neighbouring durations.
    assert np.max(np.abs(np.diff(durations))) < 0.05 * base[0]


def test_a_stance_goes_by_as_the_speed_for_a_wave_gait_and_as_its_0_4th_power_for_alexanders_stride():
    ratio = np.array([0.0, 0.5, 1.0, 2.0, 4.0])
    np.testing.assert_allclose(stance_rate(ratio, np.zeros(5, bool)), ratio)
    np.testing.assert_allclose(stance_rate(ratio, np.ones(5, bool)), ratio**0.4)
    # Alexander's stride over its period at twice the speed, against the rate.
    h, v = 0.6, 1.5
    periods = alexander_period(np.array([v, 2.0 * v]), np.full(2, h), np.zeros(2), 9.81, 0.5)
    assert periods[0] / periods[1] == pytest.approx(float(stance_rate(np.array([2.0]), np.array([True]))[0]))


@pytest.mark.parametrize("creature", ["spider", "mech_spider"])
def test_above_walking_speed_the_swing_shortens_less_than_the_stance_so_the_planned_duty_falls(creature):
    sim = Simulation(Terrain.flat(40.0), record_metrics=False)
    body = sim.spawn(creature)
    sim.step(1)
    w = sim.world
    idx = np.arange(w.L)
    b = w.limb_body[idx]
    walk = float(w.body[Body].movement_speed[0] / w.body_weight()[0])
    lay = leg_layout(w)
    duties = []
    for v in np.linspace(1.0, float(w.body[Body].sprint_multiplier[0]), 11) * walk:
        w.body[Motion].velocity[:] = [0.0, 0.0, v]
        swing = float(step_duration(w, idx, b).mean())
        if creature == "mech_spider":
            period = float(alexander_period(np.array([v]), lay.hip_height[:1], np.array([swing]), GRAVITY, 0.5)[0])
        else:
            period = float(stride_period(np.array([v]), np.array([float(w.body[Body].step_size[0])]),
                                         np.array([swing]))[0])
        duties.append(1.0 - swing / period)
    sim.close()
    assert all(a > b for a, b in itertools.pairwise(duties)), duties
