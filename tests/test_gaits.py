"""Gaits as biology measures them: duty factor, phase, stride and Froude number from the recorded poses."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ecs_loco.gait_report import GaitRecord, Speed, footfalls, main, measure_gait, parse_speed, reference_foot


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
