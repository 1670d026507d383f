"""The margin bound Movement moves bodies on (ecs_loco.systems.support.MarginBound) and the lazily measured
LocomotionWorld.support_margin (neither is measured for every body every tick)."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.components import TipConstraint
from ecs_loco import Simulation, Terrain
from ecs_loco.core.support import support_margin
from ecs_loco.systems.support import MarginBound, group_com, support_groups


def _exact(w):
    groups = support_groups(w)
    slots = groups.slots
    s = np.maximum(slots, 0)
    tc = w.limb[TipConstraint]
    return support_margin(tc.position[s][..., [0, 2]], (slots >= 0) & tc.planted[s],
                          group_com(w, groups)[:, [0, 2]])


def _walkers():
    sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=12.0, seed=2), record_metrics=False)
    ids = [sim.spawn(c, x=x, z=z) for c, x, z in
           (("spider", -6.0, 0.0), ("spider", -6.0, 5.0), ("mech_spider", 0.0, 0.0), ("centipede", 6.0, 0.0))]
    for k, i in enumerate(ids):
        sim.drive(i, forward=1.0, turn=0.3 * (k % 2))
    return sim


@pytest.mark.slow
def test_the_margin_bound_never_exceeds_the_exact_margin_while_creatures_walk():
    sim = _walkers()
    w = sim.world
    finite = 0
    for _ in range(240):
        sim.step(1)
        groups = support_groups(w)
        lower = MarginBound.of(w, groups).lower(w, groups, group_com(w, groups)[:, [0, 2]])
        exact = _exact(w)
        known = np.isfinite(lower)
        assert np.all(lower[known] <= exact[known] + 1e-9)
        finite += int(known.sum())
    # The bound must really be in use (not -inf everywhere), or the test proves nothing.
    assert finite > 0.5 * 240 * support_groups(w).G


@pytest.mark.slow
def test_a_lifted_or_moved_planted_foot_voids_its_groups_bound():
    sim = _walkers()
    sim.step(120)
    w = sim.world
    groups = support_groups(w)
    bound = MarginBound.of(w, groups)
    com = group_com(w, groups)[:, [0, 2]]
    tc = w.limb[TipConstraint]
    g = np.arange(groups.G)
    bound.remember(w, groups, g, com, _exact(w), com, _exact(w))
    assert np.all(np.isfinite(bound.lower(w, groups, com)))
    first = groups.slots[0][groups.slots[0] >= 0]
    planted = first[tc.planted[first]]
    tc.planted[planted[0]] = False
    second = groups.slots[1][groups.slots[1] >= 0]
    moved = second[tc.planted[second]][0]
    tc.position[moved, 0] += 0.01
    lower = bound.lower(w, groups, com)
    assert lower[0] == -np.inf and lower[1] == -np.inf
    assert np.all(np.isfinite(lower[2:]))


def test_the_margin_bound_falls_by_the_distance_the_centre_of_mass_moved():
    sim = _walkers()
    sim.step(60)
    w = sim.world
    groups = support_groups(w)
    bound = MarginBound.of(w, groups)
    com = group_com(w, groups)[:, [0, 2]]
    m = _exact(w)
    g = np.arange(groups.G)
    bound.remember(w, groups, g, com, m, com, m)
    shifted = com + np.array([0.3, -0.4])
    np.testing.assert_allclose(bound.lower(w, groups, shifted), m - 0.5, atol=1e-12)


def test_support_margin_is_measured_when_read_and_again_after_the_next_tick():
    sim = _walkers()
    sim.step(30)
    w = sim.world
    first = w.support_margin
    assert w.support_margin is first  # measured once, kept until Gait's next tick
    np.testing.assert_allclose(first, _exact(w)[support_groups(w).body_group], atol=1e-12)
    sim.step(1)
    again = w.support_margin
    assert again is not first
    np.testing.assert_allclose(again, _exact(w)[support_groups(w).body_group], atol=1e-12)


def test_an_assigned_support_margin_stands_until_the_next_tick_and_del_makes_it_absent():
    sim = _walkers()
    sim.step(5)
    w = sim.world
    w.support_margin = np.full(w.B, 0.25)
    assert np.all(w.support_margin == 0.25)
    del w.support_margin
    assert not hasattr(w, "support_margin")
    with pytest.raises(AttributeError):
        _ = w.support_margin
    sim.step(1)
    assert w.support_margin.shape == (w.B,)
