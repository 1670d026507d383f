"""The tuning records of the world helpers, Anchoring, Movement, turning, strafing, ArcLimit, IK, the autopilot,
footing and the foothold score: validated, round-tripped, and read by the systems every tick."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import Simulation, Terrain
from ecs_loco.components import Target
from ecs_loco.core import foothold_score as fs
from ecs_loco.core import footing
from ecs_loco.systems.tuning import (
    AnchoringTuning,
    FootholdScoreTuning,
    FootingTuning,
    MovementTuning,
    StrafingTuning,
    Tuning,
    TurningTuning,
)
from ecs_loco.systems.turning import turn_cap

SECTIONS = ("world", "anchoring", "turning", "strafing", "movement", "arc_limit", "ik", "autopilot", "footing",
            "foothold_score")


@pytest.mark.parametrize("section", SECTIONS)
def test_each_section_round_trips_through_its_dict_and_names_itself(section):
    record = getattr(Tuning(), section)
    assert type(record).section == section
    assert type(record).from_dict(record.to_dict()) == record
    assert Tuning.from_dict(Tuning().to_dict()) == Tuning()


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: StrafingTuning(carry_from=0.5), "StrafingTuning.carry_from must be below chain_share"),
        (lambda: MovementTuning(slow_score_low=0.3), "MovementTuning.slow_score_low must be below slow_score_high"),
        (lambda: FootholdScoreTuning(edge_jump_low=0.4), "FootholdScoreTuning.edge_jump_low must be below"),
        (lambda: FootholdScoreTuning(reach_close=0.5), "FootholdScoreTuning.reach_close must be below"),
        (lambda: AnchoringTuning(edge_every=0), r"AnchoringTuning.edge_every must be in \[1"),
        (lambda: FootingTuning(max_slope_deg=0.0), r"FootingTuning.max_slope_deg must be in \(0"),
        (lambda: FootingTuning(swing_raises=(0.0, 1.5)), r"FootingTuning.swing_raises\[1\] must be in"),
    ],
)
def test_a_record_refuses_values_that_contradict_each_other_or_leave_their_range(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_an_int_field_refuses_a_fraction():
    with pytest.raises(TypeError, match="AnchoringTuning.fallback_samples must be an int"):
        AnchoringTuning(fallback_samples=2.5)


def test_the_default_records_give_the_kernels_their_default_terms():
    got = FootholdScoreTuning().terms(FootingTuning().max_slope_deg)
    want = fs.DEFAULT_TERMS
    for a, b in zip(got, want):
        assert np.array_equal(a, b)
    assert FootingTuning().swing_raises == footing.SWING_RAISES


def _spider(seconds: float = 0.5) -> tuple[Simulation, int]:
    sim = Simulation(Terrain.hills(20.0, amplitude=0.8, wavelength=7.0, seed=2), seed=4)
    body = sim.spawn("spider")
    sim.drive(body, forward=1.0)
    sim.run(seconds)
    return sim, body


def test_a_tuning_change_between_ticks_takes_effect_on_the_next_tick():
    sim, _ = _spider()
    w = sim.world
    tg = w.limb[Target]
    # Mark every edge term, then see which ones Anchoring refreshes in one tick.
    tg.edge[:] = -1.0
    sim.step()
    refreshed_default = np.count_nonzero(tg.edge != -1.0)
    w.tuning = w.tuning.replace(anchoring={"edge_every": 1})
    tg.edge[:] = -1.0
    sim.step()
    assert refreshed_default <= 1 < w.L
    assert np.all(tg.edge != -1.0)
    p = tg.position
    np.testing.assert_array_equal(tg.edge, fs.edge_term(w.terrain, p[:, 0], p[:, 2], p[:, 1], w.reach))
    sim.close()


def test_the_yaw_rate_cap_follows_cap_spacing():
    sim, _ = _spider(0.1)
    w = sim.world
    base = turn_cap(w).copy()
    assert np.all(np.isfinite(base)) and np.all(base > 0.0)
    w.tuning = w.tuning.replace(turning=TurningTuning(cap_spacing=0.4))
    np.testing.assert_allclose(turn_cap(w), 0.5 * base, rtol=1e-12)
    sim.close()
