"""Steps adapt to the ground (Body.adaptive_steps): swings over risers, drops, boulders and trunks.

Real Simulation worlds on real terrains; every step's lift-off is recorded.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.components import TipConstraint, Transform
from ecs_loco import Terrain
from ecs_loco.core.footing import swing_over_walls
from ecs_loco.course import build_section
from ecs_loco.creatures import THESIS_RULES, reference_creature
from ecs_loco.simulation import Simulation
from ecs_loco.systems.crawl import crawling_rows
from ecs_loco.systems.traversability import inside_obstacle
from ecs_loco.systems.tuning import AdaptiveStepTuning, CrawlTuning, StepTuning, TraversabilityTuning

ARC_CLEARANCE = StepTuning().arc_clearance
CRAWL_SWING = CrawlTuning().swing_share
RISE_DURATION = AdaptiveStepTuning().rise_duration
RISE_FREE = AdaptiveStepTuning().rise_free
SWING_CLEARANCE = AdaptiveStepTuning().swing_clearance
SWING_TAPER = AdaptiveStepTuning().swing_taper

#: Straight walk up the course's steps section for 5 s with adaptive steps off: sums of every
#: tip position and of the body positions, recorded without adaptive steps in the code at all (bit for bit).
BEFORE_ISSUE_7 = {
    "spider": (9.476147319257585, 1.7336088318503589),
    "centipede": (-15.225427942497504, -3.012766134312083),
}


def walk(terrain, creature, seconds, x=0.0, z=0.0, adaptive=True, forward=1.0, params=None, crawled=None):
    """Walk ``creature`` forward; returns (sim, id, steps) with every step's lift-off recorded.

    ``crawled``: a list that gets, per recorded step, whether its body crawled in the tick it lifted.
    """
    sim = Simulation(terrain)
    c = sim.spawn(creature, x=x, z=z)
    sim.set_params(c, **(params or {"adaptive_steps": adaptive}))
    sim.drive(c, forward=forward)
    w = sim.world
    steps = []
    tips = []
    for _ in range(round(seconds / sim.dt)):
        sim.step()
        tc = w.limb[TipConstraint]
        lifted = np.flatnonzero(w.lifted)
        if crawled is not None:
            crawled.extend(crawling_rows(w, w.limb_body[lifted]).tolist())
        for r in lifted:
            steps.append((r, tc.lift_off[r].copy(), tc.destination[r].copy(), float(tc.duration[r]),
                          float(tc.arc_height[r])))
        tips.append((tc.position.copy(), tc.planted.copy()))
    return sim, c, steps, tips


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["spider", "centipede"])
def test_with_every_issue_7_switch_off_a_walk_is_what_it_was_before_issue_7(creature):
    sec = build_section("steps", reference_creature(creature))
    # The body rode its feet only while all were planted then (the thesis's tilt rule, part of THESIS_RULES).
    params = dict(THESIS_RULES)
    sim, _, _, _ = walk(sec.terrain, creature, 5.0, x=sec.start[0], z=sec.start[1], params=params)
    w = sim.world
    got = (float(w.limb[TipConstraint].position.sum()), float(w.body[Transform].position.sum()))
    assert got == BEFORE_ISSUE_7[creature]


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["spider", "alien_crab"])
def test_steps_up_and_down_take_longer_and_never_cut_into_the_ground(creature):
    spec = reference_creature(creature)
    sec = build_section("steps", spec)
    crawled = []
    sim, c, steps, tips = walk(sec.terrain, creature, 12.0, x=sec.start[0], z=sec.start[1], crawled=crawled)
    m = sim.metrics(c)
    assert m["foot_skate_max_m"] == 0.0, m
    # No swinging foot cuts into a riser or tread. (Knees: the spider's dip 29 mm below a riser's
    # edge at worst, 23 mm with adaptive steps off; reported, not asserted here.)
    for pos, planted in tips:
        g, _ = sec.terrain.ground_at(pos[:, 0], pos[:, 2])
        assert np.all(pos[~planted, 1] >= g[~planted] - 1e-6)
    w = sim.world
    rise = np.array([abs(d[1] - a[1]) for _, a, d, _, _ in steps]) / w.reach[[s[0] for s in steps]]
    dur = np.array([s[3] for s in steps])
    rows = np.array([s[0] for s in steps])
    base = w.limb_weight()[rows] / sim.params(c)["step_speed"]
    base = np.where(crawled, base * CRAWL_SWING, base)  # a crawl swings faster (a trot does not crawl)
    factor = dur / base
    # The factor comes from the predicted landing before the foothold search, which now and then
    # moves a landing up or down a riser after the duration was set (1 step in 16 for the spider).
    big = rise > RISE_FREE + 0.1
    assert np.any(big)
    assert np.mean(factor[big] > 1.0 + 0.5 * RISE_DURATION * 0.1) >= 0.9, factor[big]
    assert np.median(factor[rise < 1e-9]) == 1.0


def _ledge():
    # A plateau 0.3 m high whose lip is at z = 1.75, falling to the level ground by z = 2.
    n = 241
    h = np.zeros((n, n))
    zs = np.linspace(-30.0, 30.0, n)
    h[zs < 2.0, :] = 0.3
    return Terrain.from_heights(h, 0.25, origin=(-30.0, -30.0))


def lip_clearances(adaptive: bool):
    """Per off-the-ledge swing: its height over the lip and the clearance promised there (fractions of reach)."""
    sim, c, steps, _ = walk(_ledge(), "spider", 6.0, adaptive=adaptive)
    w = sim.world
    got, promised = [], []
    for r, a, d, _, hgt in steps:
        if a[2] < 1.75 and d[2] > 2.0:
            s = (1.75 - a[2]) / (d[2] - a[2])
            y = a[1] + (d[1] - a[1]) * s + 4.0 * hgt * s * (1.0 - s)
            got.append((y - 0.3) / w.reach[r])
            promised.append(SWING_CLEARANCE * min(1.0, min(s, 1.0 - s) / SWING_TAPER))
    return np.array(got), np.array(promised), sim.metrics(c)


@pytest.mark.slow
def test_a_foot_stepping_off_a_ledge_clears_its_lip():
    got, promised, m = lip_clearances(True)
    assert len(got) >= 4
    assert np.all(got >= promised * (1.0 - 1e-9)), (got, promised)
    assert np.all(got >= ARC_CLEARANCE), got
    assert m["foot_skate_max_m"] == 0.0 and m["penetration_max_m"] < 0.01, m


@pytest.mark.slow
def test_a_walkable_boulder_between_lift_off_and_landing_is_stepped_over():
    t = Terrain.flat(60.0)
    for x in (-1.2, -0.6, 0.0, 0.6, 1.2):
        t.add_sphere((x, -0.15, 3.0), 0.35, untraversable=False)
    sim, c, steps, _ = walk(t, "spider", 8.0)
    over = [(a, d, hgt) for _, a, d, _, hgt in steps if min(a[2], d[2]) < 3.0 < max(a[2], d[2])]
    assert over
    for a, d, hgt in over:
        s = np.linspace(0.0, 1.0, 101)[1:-1, None]
        p = a + (d - a) * s
        p[:, 1] += 4.0 * hgt * s[:, 0] * (1.0 - s[:, 0])
        g, _ = t.ground_at(p[:, 0], p[:, 2])
        assert np.all(p[:, 1] >= g - 1e-9)
    m = sim.metrics(c)
    assert m["penetration_max_m"] < 0.01 and m["foot_skate_max_m"] == 0.0, m


def test_a_swing_is_lifted_over_a_low_wall_and_refused_through_a_trunk():
    t = Terrain.flat(20.0)
    t.add_box((0.0, 0.1, 0.0), (4.0, 0.2, 0.2), untraversable=True)  # a low kerb
    t.add_box((5.0, 2.0, 0.0), (0.3, 4.0, 0.3), untraversable=True)  # a trunk
    lift = np.array([[0.0, 0.0, -0.6], [5.0, 0.0, -0.6]])
    dest = np.array([[0.0, 0.0, 0.6], [5.0, 0.0, 0.6]])
    h, clear = swing_over_walls(t, lift, dest, np.array([0.1, 0.1]), np.array([1.0, 1.0]))
    assert clear.tolist() == [True, False]
    assert h[0] > 0.2 and h[1] == 0.1


@pytest.mark.slow
def test_feet_never_swing_through_a_tree_trunk():
    t = Terrain.flat(60.0)
    for x in (-0.9, 0.9):
        t.add_box((x, 2.0, 4.0), (0.25, 4.0, 0.25), untraversable=True)
    sim, c, _, tips = walk(t, "spider", 8.0)
    for pos, planted in tips:
        air = ~planted
        assert not np.any(inside_obstacle(t, pos[air], TraversabilityTuning().foot_clearance))
    m = sim.metrics(c)
    assert m["foot_skate_max_m"] == 0.0, m
