"""The tuning records of Stepping, the gate, the crawl and Gait: validated, saved, and read every tick."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import Simulation, Terrain
from ecs_loco.components import TipConstraint
from ecs_loco.systems.support import support_groups
from ecs_loco.systems.tuning import (
    AdaptiveStepTuning,
    CrawlTuning,
    GaitTuning,
    GateTuning,
    StepTuning,
    Tuning,
)

RECORDS = (StepTuning, AdaptiveStepTuning, GateTuning, CrawlTuning, GaitTuning)


@pytest.mark.parametrize("record", RECORDS)
def test_every_step_tuning_record_is_a_section_of_tuning_and_round_trips_through_a_dict(record):
    tuning = Tuning()
    assert getattr(tuning, record.section) == record()
    assert Tuning.from_dict(tuning.to_dict()) == tuning
    assert all(doc for _, _, doc in record.describe())


def test_out_of_range_or_mistyped_step_tuning_is_refused_naming_the_field():
    with pytest.raises(ValueError, match="StepTuning.reach_trigger"):
        StepTuning(reach_trigger=0.0)
    with pytest.raises(ValueError, match="CrawlTuning.swing_share"):
        CrawlTuning(swing_share=1.5)
    with pytest.raises(TypeError, match="GateTuning.static_min_limbs"):
        GateTuning(static_min_limbs=6.5)
    with pytest.raises(ValueError, match=r"AdaptiveStepTuning.candidate_rings\[1\]"):
        AdaptiveStepTuning(candidate_rings=(0.25, -1.0))
    with pytest.raises(TypeError, match="GaitTuning has no field"):
        GaitTuning().replace(sway=1.0)


def _crawl_durations(swing_share: float) -> np.ndarray:
    sim = Simulation(Terrain.flat(40.0), seed=0)
    body = sim.spawn("alien_crab")
    sim.world.tuning = sim.world.tuning.replace(crawl={"swing_share": swing_share}, rhythm={"crawl_below": 1.0})
    sim.drive(body, forward=1.0)
    w = sim.world
    out = []
    for _ in range(120):
        sim.step(1)
        out += list(w.limb[TipConstraint].duration[w.lifted])
    sim.close()
    return np.array(out)


def test_a_crawls_swing_share_set_between_ticks_sets_the_length_of_its_steps():
    half, whole = _crawl_durations(0.5), _crawl_durations(1.0)
    assert len(half) >= 4 and len(whole) >= 4
    np.testing.assert_allclose(np.median(half), 0.5 * np.median(whole), rtol=1e-9)


def test_the_gate_holds_six_legged_groups_once_static_min_limbs_is_lowered_to_six():
    sim = Simulation(Terrain.flat(20.0))
    body = sim.spawn("spider")
    names = [limb.name for limb in sim.limbs(body)]
    sim.remove_limb(body, names[0])
    sim.remove_limb(body, names[3])
    sim.step(1)
    assert not support_groups(sim.world).static.any()
    sim.world.tuning = sim.world.tuning.replace(gate={"static_min_limbs": 6})
    assert support_groups(sim.world).static.all()
