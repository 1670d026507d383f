"""Gaits as biology measures them: duty factor, phase, stride and Froude number from the recorded poses."""

from __future__ import annotations

import functools
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from ecs_loco import Simulation
from ecs_loco.core import rhythm
from ecs_loco.creatures import reference_creature
from ecs_loco.gait_report import (GaitRecord, Speed, footfalls, main, measure_gait, parse_speed, record_gait,
                                  reference_foot)
from ecs_loco.scenarios import SCENARIOS


def _synthetic(offsets, duty, period_ticks=60, strides=5, speed=1.0, dt=1 / 60):
    """A record of feet with touch-downs at ``offsets`` (strides) and a stance of ``duty`` of a stride."""
    ticks = period_ticks * strides
    t = np.arange(ticks)
    planted = np.stack([np.mod(t / period_ticks - o, 1.0) < duty for o in offsets], axis=1)
    body = np.zeros((ticks, 3))
    body[:, 2] = speed * t * dt
    names = ("LF", "RF", "LH", "RH")
    return GaitRecord(planted, body, np.full(ticks, 0.5), dt, names, ("left", "right", "left", "right"),
                      (0, 0, 1, 1), "test", Speed(1.0))


def test_footfalls_finds_the_ticks_each_foot_goes_down_and_comes_up():
    planted = np.array([[True, False], [False, False], [False, True], [True, True], [True, False]])
    (down0, up0), (down1, up1) = footfalls(planted)
    assert down0.tolist() == [3] and up0.tolist() == [1]
    assert down1.tolist() == [2] and up1.tolist() == [4]
    with pytest.raises(ValueError, match="planted"):
        footfalls(np.zeros(4, bool))


def test_a_synthetic_lateral_sequence_walk_measures_its_duty_phases_stride_and_froude():
    # LH at 0, LF 0.25 later, RH at 0.5, RF at 0.75: Hildebrand's singlefoot walk, duty 0.75.
    rec = _synthetic((0.25, 0.75, 0.0, 0.5), 0.75)
    assert rec.names[reference_foot(rec)] == "LH"
    m = measure_gait(rec)
    phases = {f["name"]: f["phase"] for f in m["feet"]}
    assert phases == pytest.approx({"LH": 0.0, "LF": 0.25, "RH": 0.5, "RF": 0.75}, abs=1e-9)
    assert all(f["duty"] == pytest.approx(0.75, abs=0.02) and f["phase_r"] == pytest.approx(1.0) for f in m["feet"])
    assert m["stride_s"] == pytest.approx(1.0)
    assert m["speed_mps"] == pytest.approx(1.0)
    assert m["stride_m"] == pytest.approx(1.0)
    assert m["froude"] == pytest.approx(1.0 / (9.81 * 0.5))
    assert m["alexander_stride"] == pytest.approx(2.3 * m["froude"] ** 0.3)
    assert m["most_in_air"] == 1


def test_parse_speed_reads_forward_intents_and_sprint_and_refuses_anything_else():
    assert parse_speed("0.5") == Speed(0.5, False)
    assert parse_speed("sprint") == Speed(1.0, True)
    for bad in ("0", "1.5", "fast", "nan"):
        with pytest.raises(ValueError, match="speed"):
            parse_speed(bad)


@pytest.mark.slow
def test_the_gait_command_writes_a_footfall_diagram_and_the_numbers(tmp_path, capsys):
    assert main(["--creature", "spider", "--speeds", "1", "--seconds", "2", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "spider_1.png").stat().st_size > 1000
    data = json.loads((tmp_path / "gaits.json").read_text())
    (m,) = data["results"]
    assert m["creature"] == "spider" and len(m["feet"]) == 8
    assert 0.5 < m["duty"] < 1.0 and m["speed_mps"] > 0.5 and m["froude"] > 0.0
    assert "spider" in capsys.readouterr().out


# ------------------------------------------------------------------ the rhythm's kernels against scalar twins


def _scalar_offset(place: int, right: bool, step: float) -> float:
    return math.fmod(0.5 * right + step * place, 1.0)


def _scalar_quadruped_step(fr: float, lo: float, hi: float, walk: float, trot: float) -> float:
    if fr <= lo:
        return walk
    if fr >= hi:
        return trot
    return walk + (trot - walk) * (fr - lo) / (hi - lo)


def _scalar_alexander_period(v: float, h: float, swing: float, g: float, min_duty: float) -> float:
    if v <= 1e-9:
        return math.inf
    return max(2.3 * (v * v / (g * h)) ** 0.3 * h / v, swing / (1.0 - min_duty))


def test_the_rhythm_kernels_match_their_scalar_twins():
    rng = np.random.default_rng(5)
    n = 200
    place = rng.integers(0, 7, n)
    right = rng.random(n) < 0.5
    step = rng.uniform(0.0, 0.6, n)
    np.testing.assert_allclose(rhythm.lift_offsets(place, right, step),
                               [_scalar_offset(int(p), bool(r), float(s)) for p, r, s in zip(place, right, step)])
    fr = rng.uniform(0.0, 1.0, n)
    np.testing.assert_allclose(rhythm.quadruped_step(fr, 0.25, 0.5, 0.25, 0.5),
                               [_scalar_quadruped_step(float(f), 0.25, 0.5, 0.25, 0.5) for f in fr])
    v = np.concatenate([[0.0], rng.uniform(0.0, 4.0, n - 1)])
    h = rng.uniform(0.2, 1.5, n)
    swing = rng.uniform(0.1, 0.5, n)
    np.testing.assert_allclose(rhythm.alexander_period(v, h, swing, 9.81, 0.5),
                               [_scalar_alexander_period(*a, 9.81, 0.5) for a in zip(v, h, swing)])
    period = rhythm.stride_period(v, np.full(n, 0.8), swing)
    assert period[0] == math.inf
    np.testing.assert_allclose(period[1:], 0.8 / v[1:] + swing[1:])
    phase = rng.random(n)
    moved = rhythm.advance_phase(phase, 1 / 60, period)
    assert moved[0] == phase[0] and np.all((moved >= 0.0) & (moved < 1.0))
    np.testing.assert_allclose(moved[1:], np.mod(phase[1:] + (1 / 60) / period[1:], 1.0))
    wave = rhythm.wave_step(np.array([0.0, 0.5, 1.0, 2.0]), np.array([4, 4, 3, 3]), 0.5)
    np.testing.assert_allclose(wave, [0.25, 0.375, 0.5, 0.5])
    assert rhythm.due(np.array([0.1, 0.3, 0.95]), np.array([0.0, 0.0, 0.9]), 0.25).tolist() == [True, False, True]
    with pytest.raises(ValueError, match="walk_froude"):
        rhythm.quadruped_step(fr, 0.5, 0.5, 0.25, 0.5)


# ------------------------------------------------------------------ the rules, on measured phases


def _phases(m) -> dict[str, float]:
    return {f["name"]: f["phase"] for f in m["feet"]}


def _lag(phases, a: str, b: str) -> float:
    """Strides by which ``b`` follows ``a`` (0..1)."""
    return (phases[b] - phases[a]) % 1.0


def _near(x: float, y: float, tol: float) -> bool:
    return abs((x - y + 0.5) % 1.0 - 0.5) <= tol


@functools.cache
def _measured(creature: str, label: str):
    return measure_gait(record_gait(creature, parse_speed(label), seconds=5.0))


@pytest.mark.slow
def test_an_eight_legged_spider_walks_a_back_to_front_wave_with_segments_in_antiphase_and_tetrapods_at_walking_speed():
    slow, walk = _measured("spider", "0.25"), _measured("spider", "1")
    assert slow["duty"] > walk["duty"] + 0.1  # the duty factor falls as speed rises
    for m in (slow, walk):
        p = _phases(m)
        for side in "LR":
            for k in (4, 3, 2):  # each leg lifts after the one behind it: a wave from back to front
                assert 0.1 <= _lag(p, f"{side}{k}", f"{side}{k - 1}") <= 0.6, (m["forward"], side, k, p)
        # At a slow walk the hind pair lifts on its reach trigger rather than its turn: measured 0.31 apart.
        for k in (1, 2, 3, 4) if m is walk else (1, 2, 3):
            assert _near(_lag(p, f"L{k}", f"R{k}"), 0.5, 0.12), (m["forward"], k, p)
    p = _phases(walk)
    for group in (("L1", "R2", "L3", "R4"), ("R1", "L2", "R3", "L4")):
        assert all(_near(p[a], p[group[0]], 0.12) for a in group), (group, p)
    assert _near(p["L1"], p["R1"] + 0.5, 0.12)


@pytest.mark.slow
def test_a_quadruped_walks_a_lateral_sequence_walk_and_trots_when_faster_with_alexanders_stride():
    walk, trot = _measured("mech_spider", "1"), _measured("mech_spider", "sprint")
    p = _phases(walk)  # L2/R2 hind, L1/R1 fore
    assert p["L2"] == 0.0
    assert 0.1 <= p["L1"] <= 0.4 and _near(p["R2"], 0.5, 0.1) and 0.6 <= p["R1"] <= 0.9, p  # LH, LF, RH, RF
    q = _phases(trot)
    assert _near(q["R1"], 0.0, 0.1) and _near(q["L1"], 0.5, 0.1) and _near(q["R2"], 0.5, 0.12), q  # diagonals
    assert trot["froude"] >= 0.5 > walk["froude"]
    assert 0.5 <= walk["duty"] < 0.75  # no suspension; below the static walk's duty
    assert trot["duty"] >= 0.5
    for m in (walk, trot):
        assert m["relative_stride"] == pytest.approx(m["alexander_stride"], rel=0.25)


@pytest.mark.slow
def test_a_quadrupeds_trot_has_a_lower_duty_factor_than_its_walk():
    walk, trot = _measured("mech_spider", "1"), _measured("mech_spider", "sprint")
    assert trot["duty"] < min(walk["duty"], 0.75)


@pytest.mark.slow
def test_a_slow_quadruped_crawls_statically_one_leg_at_a_time():
    m = _measured("alien_crab", "0.25")
    assert m["duty"] >= 0.75 and m["most_in_air"] == 1


@pytest.mark.slow
def test_a_centipede_walks_a_metachronal_wave_from_head_to_tail():
    p = _phases(_measured("centipede", "0.5"))
    for side in "LR":
        for k in range(1, 7):
            assert 0.1 <= _lag(p, f"{side}{k}", f"{side}{k + 1}") <= 0.5, (side, k, p)
    for k in range(1, 8):
        assert _near(_lag(p, f"L{k}", f"R{k}"), 0.5, 0.12), (k, p)
    # At walking speed the legs of a side lift nearly half a stride apart, still head first on average.
    q = _phases(_measured("centipede", "1"))
    for side in "LR":
        lags = [_lag(q, f"{side}{k}", f"{side}{k + 1}") for k in range(1, 7)]
        assert 0.3 <= float(np.mean(lags)) <= 0.55, (side, q)


def _path_share(creature: str, scenario: str) -> float:
    """Distance along the body's path (sampled once a second) over the distance the intent asked for."""
    sc = SCENARIOS[scenario]
    sim = Simulation(sc.terrain(), seed=0)
    body = sim.spawn(creature, x=sc.start[0], z=sc.start[1], heading_deg=sc.start[2])
    sim.drive(body, **sc.drive)
    pts = [sim.pose(body).body_position[[0, 2]].copy()]
    for _ in range(int(sc.seconds)):
        sim.run(1.0)
        pts.append(sim.pose(body).body_position[[0, 2]].copy())
    m = sim.metrics(body)
    sim.close()
    assert m["foot_skate_max_m"] == 0.0 and m["float_max_m"] <= 0.01 and m["penetration_max_m"] <= 0.01
    return float(np.sum(np.hypot(*np.diff(np.array(pts), axis=0).T))) / m["commanded_m"]


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["mech_spider", "alien_crab"])
@pytest.mark.parametrize("scenario", ["flat", "hills"])
def test_the_quadrupeds_cover_nine_tenths_of_the_distance_asked_along_their_path(creature, scenario):
    # Measured: 0.92 on flat ground and 0.93 on the hills for both (the first second is spent getting up to speed);
    # with the crawl at walking speed 0.81-0.82 and 0.68-0.69.
    assert _path_share(creature, scenario) >= 0.9


@pytest.mark.slow
def test_a_six_legged_spider_walks_alternating_tripods_at_walking_speed():
    spec = reference_creature("spider")
    hexapod = replace(spec, name="hexapod", limbs=tuple(l for l in spec.limbs if l.name not in ("L4", "R4")))
    p = _phases(measure_gait(record_gait(hexapod, parse_speed("1"), seconds=5.0)))
    for group in (("L1", "R2", "L3"), ("R1", "L2", "R3")):
        assert all(_near(p[a], p[group[0]], 0.12) for a in group), (group, p)
    assert _near(p["L1"], p["R1"] + 0.5, 0.12), p
