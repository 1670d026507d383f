"""Body sway: walking and trotting quadrupeds lean toward the feet that carry them (ecs_loco.systems.sway)."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import Simulation
from ecs_loco.core.sway import lean_goal, support_weight
from ecs_loco.scenarios import SCENARIOS


def test_a_foot_gives_up_its_load_before_it_lifts_and_takes_it_back_as_it_lands_without_a_jump():
    lead, air, land = 0.25, 0.0, 0.3
    # Planted, closing on its lift-off phase: 1 far from it, air at it (and while due).
    until = np.array([0.5, 0.25, 0.125, 1e-9])
    w = support_weight(np.ones(4, bool), np.zeros(4), until, np.zeros(4, bool), lead, air, land)
    assert w[0] == 1.0 and w[1] == 1.0 and 0.0 < w[2] < 1.0 and w[3] == pytest.approx(air, abs=1e-6)
    assert np.all(np.diff(w) <= 0.0)
    assert support_weight(True, 0.0, 0.5, True, lead, air, land) == air
    # In the air: air until the last `land` of the swing, then back up to 1 at touch-down.
    progress = np.array([0.0, 0.5, 0.7, 0.85, 1.0])
    w = support_weight(np.zeros(5, bool), progress, np.full(5, np.inf), np.zeros(5, bool), lead, air, land)
    assert w.tolist()[:3] == [air, air, air] and 0.0 < w[3] < 1.0 and w[4] == 1.0
    with pytest.raises(ValueError, match="lead"):
        support_weight(True, 0.0, 0.5, False, 0.0, air, land)
    with pytest.raises(ValueError, match="land"):
        support_weight(True, 0.0, 0.5, False, lead, air, 0.0)


def test_the_lean_goal_goes_across_the_body_toward_the_carrying_feet_and_no_farther_than_its_cap():
    # Four feet 1 m either side of a body facing +Z (its right is -X); the right hind foot is lifting.
    pts = np.array([[[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]])
    mask = np.ones((1, 4), bool)
    weight = np.array([[1.0, 1.0, 1.0, 0.0]])
    com = np.array([[0.0, 0.3]])
    right = np.array([[-1.0, 0.0]])
    goal = lean_goal(pts, mask, weight, com, right, 1.0, np.array([1.0]))
    # Carried middle: x = 1/3, so the body leans a third of a metre to its left; along the body it stays.
    np.testing.assert_allclose(goal, [[1.0 / 3.0, 0.3]])
    capped = lean_goal(pts, mask, weight, com, right, 1.0, np.array([0.1]))
    np.testing.assert_allclose(capped, [[0.1, 0.3]])
    # All feet carrying: the body stands over their middle.
    np.testing.assert_allclose(lean_goal(pts, mask, np.ones((1, 4)), com, right, 1.0, np.array([1.0])), [[0.0, 0.3]])


def _walk(creature: str, scenario: str, sway: bool) -> dict:
    sc = SCENARIOS[scenario]
    sim = Simulation(sc.terrain(), seed=0)
    sim.set_tuning(sway={"enabled": sway})
    body = sim.spawn(creature, x=sc.start[0], z=sc.start[1], heading_deg=sc.start[2])
    sim.drive(body, **sc.drive)
    sim.run(sc.seconds)
    return sim.metrics(body)


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["mech_spider", "alien_crab"])
def test_swaying_quadrupeds_keep_nine_tenths_of_the_pace_and_stand_more_stably_than_without_it(creature):
    # Measured (hills, 10 s): mech spider stable 0.59 -> 0.68 of the ticks, margin -1.72 -> -1.42 m, 93-95 % of the
    # pace with or without; the crab (trotting at its walking speed: diagonal pairs, whose two feet never hold it
    # statically) 0.37 -> 0.38, -1.82 -> -1.52 m. The margin's worst is a lateral pair of feet: half the stance
    # width, less the lean.
    for scenario in ("flat", "hills"):
        m = _walk(creature, scenario, True)
        assert m["progress_m"] >= 0.9 * m["commanded_m"], scenario
        assert m["foot_skate_max_m"] == 0.0 and m["neighbour_violations"] == 0
    off = _walk(creature, "hills", False)
    assert m["stable_fraction"] >= off["stable_fraction"]
    assert m["stability_margin_min_m"] > off["stability_margin_min_m"] + 0.2
