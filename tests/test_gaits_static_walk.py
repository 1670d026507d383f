"""A quadruped's slowest walks are statically stable: the stability gate holds them so, measured on the poses.

At a duty factor of 0.75 or more a lateral-sequence walk always has three feet down; the gate holds a lift-off
that would leave the centre of mass outside the remaining feet (``GateTuning.static_duty``,
``GateTuning.walk_margin``). Faster walks and trots are left to their sway. Walking to the stride rhythm, a
quadruped's targets drop the thesis's gait stagger, so each leg steps once a stride (no double steps).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import Simulation, Terrain
from ecs_loco.components import Target, Transform
from ecs_loco.gait_report import footfalls
from ecs_loco.systems.stepping.gate import planned_duty, static_walkers

#: Seconds walked before measuring (getting up to speed), and measured.
WARMUP, SECONDS = 2.0, 5.0


def _walk(creature: str, forward: float, tuning: dict | None = None, seconds: float = WARMUP + SECONDS):
    """Walk ``creature`` straight ahead on flat ground; ``(sim, body, planted (T, L), start_xz)`` after the warm-up."""
    sim = Simulation(Terrain.flat(200.0), seed=0)
    if tuning:
        sim.set_tuning(**tuning)
    body = sim.spawn(creature, z=-40.0)
    sim.drive(body, forward=forward)
    sim.run(WARMUP)
    start = sim.pose(body).body_position[[0, 2]].copy()
    planted = []
    for _ in range(int(round((seconds - WARMUP) / sim.dt))):
        sim.step(1)
        planted.append(sim.pose(body).planted)
    return sim, body, np.array(planted), start


@pytest.fixture(scope="module")
def slow_walk():
    """The mech spider asked for half its walking speed: a lateral-sequence walk at a duty factor near 0.8."""
    sim, body, planted, start = _walk("mech_spider", 0.5)
    yield sim, body, planted, start
    sim.close()


def test_the_slow_walk_of_a_quadruped_is_held_by_the_gate_and_a_fast_one_is_not():
    sim = Simulation(Terrain.flat(60.0), seed=0, record_metrics=False)
    ids = [sim.spawn("mech_spider", x=-10.0), sim.spawn("mech_spider", x=0.0), sim.spawn("spider", x=10.0),
           sim.spawn("centipede", x=20.0)]
    for i, forward in zip(ids, (0.5, 1.0, 0.5, 0.5)):
        sim.drive(i, forward=forward)
    sim.step(2)
    w = sim.world
    duty = planned_duty(w, np.array([0, 1]))
    assert duty[0] >= 0.75 > duty[1]
    held = static_walkers(w)
    # Only the four-legged walk at a duty of 0.75 or more; spiders and centipedes keep their own gate.
    assert held.tolist()[:3] == [True, False, False] and not held[3:].any()
    sim.set_tuning(gate={"static_duty": 1.5})
    assert not static_walkers(w).any()
    sim.close()


@pytest.mark.slow
def test_a_slow_quadruped_walk_stays_statically_stable_and_keeps_its_pace(slow_walk):
    sim, body, planted, start = slow_walk
    duty = planted.mean()
    assert duty >= 0.75
    assert planted.sum(axis=1).min() >= 3  # never fewer than three feet down
    m = sim.metrics(body)
    # Counted from the spawn (the first steps included): measured 1.0 (0.74 with the gate leaving it alone).
    assert m["stable_fraction"] >= 0.99
    walked = float(np.linalg.norm(sim.pose(body).body_position[[0, 2]] - start))
    asked = 0.5 * 1.5 * SECONDS  # forward 0.5 of the mech spider's 1.5 m/s
    assert walked >= 0.9 * asked


@pytest.mark.slow
def test_each_leg_of_the_slow_walk_steps_once_a_stride(slow_walk):
    sim, _body, planted, _ = slow_walk
    falls = footfalls(planted)
    downs = [d for d, _ in falls]
    stride = float(np.median(np.concatenate([np.diff(d) for d in downs])))
    strides = len(planted) / stride
    for down, up in falls:
        assert abs(len(up) - strides) <= 1.0
        # No lift-off soon after a touch-down: a leg steps once, not twice, in a stride.
        for tick in up:
            before = down[down < tick]
            if len(before):
                assert tick - before[-1] >= 0.25 * stride


@pytest.mark.slow
def test_a_quadruped_walking_to_the_rhythm_keeps_its_hind_targets_level(slow_walk):
    sim, body, _, _ = slow_walk
    w = sim.world
    # Body frame z of each target: the thesis's stagger would put one hind target most of a step behind the other.
    T = w.body[Transform]
    rel = w.limb[Target].position - T.position[w.limb_body]
    z = np.sin(T.yaw[w.limb_body]) * rel[:, 0] + np.cos(T.yaw[w.limb_body]) * rel[:, 2]
    hind = np.flatnonzero(w.rest_root[:, 2] < 0.0)
    fore = np.flatnonzero(w.rest_root[:, 2] > 0.0)
    assert abs(z[hind[0]] - z[hind[1]]) < 0.05 and abs(z[fore[0]] - z[fore[1]]) < 0.05


@pytest.mark.slow
def test_a_walk_above_the_static_duty_is_left_exactly_as_it_was():
    # At full walking speed the mech spider's planned duty is below 0.75: switching the static walk
    # off (static_duty above 1) changes nothing, to the bit.
    runs = []
    for duty in (0.75, 1.5):
        sim = Simulation(Terrain.flat(200.0), seed=0, record_metrics=False)
        sim.set_tuning(gate={"static_duty": duty})
        body = sim.spawn("mech_spider", z=-40.0)
        sim.drive(body, forward=1.0)
        sim.run(3.0)
        runs.append(sim.pose(body).body_position.copy())
        sim.close()
    assert runs[0].tolist() == runs[1].tolist()


@pytest.mark.parametrize("knob", ["static_duty", "walk_margin", "walk_starve_steps"])
def test_the_static_walk_knobs_refuse_a_negative_value(knob):
    sim = Simulation(Terrain.flat(20.0))
    with pytest.raises(ValueError, match=knob):
        sim.set_tuning(gate={knob: -1.0})
    sim.close()
