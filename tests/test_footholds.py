"""Foothold scores (core/foothold_score.py) and how Stepping, Anchoring and Movement use them.

The batched kernel is checked against a scalar twin written from its
documentation; the systems are checked in real Simulation worlds in front of
a field of holes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecs_loco.components import Motion, Target, TipConstraint, Transform
from ecs_loco import Terrain
from ecs_loco.core import foothold_score as fs
from ecs_loco.core.footing import MAX_FOOTHOLD_SLOPE_DEG
from ecs_loco.simulation import Simulation


def scalar_score(terrain, x, z, hip, reach):
    """One point, plain Python floats: the product of the slope, edge and reach terms (0 with no foothold)."""
    g, hit, field, normal = (np.asarray(v) for v in terrain.ground_and_field(x, z))
    y = float(g)
    on_field = abs(y - float(field)) < 1e-9
    ny = float(normal[1]) if on_field else 1.0
    if not bool(hit) or (on_field and ny < math.cos(math.radians(MAX_FOOTHOLD_SLOPE_DEG))):
        return 0.0
    lo, hi = math.cos(math.radians(MAX_FOOTHOLD_SLOPE_DEG)), math.cos(math.radians(fs.SLOPE_GOOD_DEG))
    slope = min(1.0, max(0.0, (ny - lo) / (hi - lo)))
    jump, around = 0.0, 0.0
    for k in range(fs.EDGE_SAMPLES):
        a = 2.0 * math.pi * k / fs.EDGE_SAMPLES
        gx, gz = x + fs.EDGE_RADIUS * reach * math.cos(a), z + fs.EDGE_RADIUS * reach * math.sin(a)
        gk, hk = terrain.ground_at(gx, gz)
        jump = max(jump, abs(float(gk) - y) if bool(hk) else math.inf)
        hx, hz = x + fs.HOLE_RADIUS * reach * math.cos(a), z + fs.HOLE_RADIUS * reach * math.sin(a)
        gk, hk = terrain.ground_at(hx, hz)
        around += float(gk) if bool(hk) else math.inf
    below = (around / fs.EDGE_SAMPLES - y) / reach
    span = fs.EDGE_JUMP_HIGH - fs.EDGE_JUMP_LOW
    edge = min(1.0, max(0.0, (fs.EDGE_JUMP_HIGH - jump / reach) / span))
    edge *= min(1.0, max(0.0, (fs.EDGE_JUMP_HIGH - below) / span))
    d = math.dist((x, y, z), hip) / reach
    near = min(1.0, max(0.0, (1.0 - d) / (1.0 - fs.REACH_GOOD)))
    near *= min(1.0, max(0.0, (d - fs.REACH_CLOSE) / (fs.REACH_CLOSE_GOOD - fs.REACH_CLOSE)))
    return slope * edge * near


def holes(rows=(3.0, 8.0), pitch=1.25, size=0.5, depth=0.8, extent=30.0, cell=0.125):
    """Flat ground with a band of square pits ``size`` wide every ``pitch`` metres for z in ``rows``."""
    n = round(2 * extent / cell) + 1
    axis = np.linspace(-extent, extent, n)
    X, Z = np.meshgrid(axis, axis)  # heights[k, j]: z index k, x index j
    inside = (Z >= rows[0]) & (Z <= rows[1]) & (np.mod(X + 100.0 * pitch, pitch) < size) & (np.mod(Z, pitch) < size)
    return Terrain.from_heights(np.where(inside, -depth, 0.0), cell, origin=(-extent, -extent))


def in_hole(terrain, p) -> bool:
    g, _ = terrain.ground_at(p[..., 0], p[..., 2])
    return np.asarray(g < -0.5)


def test_the_batched_score_matches_its_scalar_twin():
    rng = np.random.default_rng(7)
    t = Terrain.hills(40.0, amplitude=1.0, wavelength=6.0, seed=3)
    t.add_box((2.0, 0.5, 2.0), (2.0, 1.0, 2.0), untraversable=False)
    t.add_sphere((-3.0, 0.0, 1.0), 1.0, untraversable=False)
    x = rng.uniform(-22.0, 22.0, 400)  # some off the terrain
    z = rng.uniform(-22.0, 22.0, 400)
    hips = np.stack([x + rng.normal(0, 0.6, 400), rng.uniform(0.0, 2.0, 400), z + rng.normal(0, 0.6, 400)], -1)
    reach = rng.uniform(0.8, 2.5, 400)
    got, _, _ = fs.score_footholds(t, x, z, hips, reach)
    want = np.array([scalar_score(t, x[i], z[i], tuple(hips[i]), reach[i]) for i in range(400)])
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.all((got >= 0.0) & (got <= 1.0))
    assert np.any(got == 0.0) and np.any(got == 1.0) and np.any((got > 0.0) & (got < 1.0))


@pytest.mark.slow
def test_level_ground_in_easy_reach_is_ideal_and_a_hole_or_its_rim_is_not():
    t = holes()
    hip = np.array([0.0, 0.8, 0.0])
    s, _, _ = fs.score_footholds(t, np.array([0.6, 0.25, 0.55]), np.array([0.6, 3.25, 3.25 - 0.05]), hip, 2.5)
    assert s[0] == 1.0  # open level ground
    assert s[1] == 0.0  # the bottom of a pit: out of reach, its walls all round
    assert s[2] == 0.0  # right at a pit's rim


def test_steeper_ground_scores_lower():
    scores = []
    for angle in (10.0, 30.0, 45.0, 60.0):
        t = Terrain.slope(40.0, angle)
        s, _, _ = fs.score_footholds(t, 0.0, 0.0, np.array([1.0, 1.0, 0.0]), 3.0)
        scores.append(float(s))
    assert scores[0] == 1.0 and scores[0] > scores[1] > scores[2] > 0.0 and scores[3] == 0.0


def approach(adaptive: bool, seconds: float = 12.0, speed_gait: bool = True):
    t = holes()
    sim = Simulation(t)
    c = sim.spawn("spider", x=0.3, z=-2.0)
    sim.set_params(c, adaptive_steps=adaptive, speed_gait=speed_gait)
    sim.drive(c, forward=1.0)
    w = sim.world
    b = int(sim.body_rows([c])[0])
    landings, speed, scale, zs = [], [], [], []
    for _ in range(round(seconds / sim.dt)):
        p0 = w.body[Transform].position[b].copy()
        sim.step()
        tc = w.limb[TipConstraint]
        landings.extend(tc.destination[r].copy() for r in np.flatnonzero(w.lifted))
        speed.append(np.hypot(*(w.body[Transform].position[b] - p0)[[0, 2]]) / sim.dt)
        scale.append(float(w.body[Motion].foothold_scale[b]))
        zs.append(float(w.body[Transform].position[b, 2]))
    return sim, c, t, np.array(landings), np.array(speed), np.array(scale), np.array(zs)


@pytest.mark.slow
def test_in_a_field_of_holes_every_chosen_foothold_is_on_solid_ground():
    sim, c, t, landings, _, _, zs = approach(True)
    assert zs[-1] > 4.0, "the spider did not get into the field"
    assert len(landings) > 20
    assert not np.any(in_hole(t, landings))
    # Every landing sits on ground scored better than a hole or its rim.
    w = sim.world
    s, _, _ = fs.score_footholds(t, landings[:, 0], landings[:, 2], landings + [0.0, 0.6, 0.0], w.reach.max())
    assert np.all(s > 0.0), s.min()
    m = sim.metrics(c)
    assert m["foot_skate_max_m"] == 0.0, m
    # Knees dip below the rims of the pits at times (see the report); less than without adaptive steps.
    # The control walks with the thesis's step timing: the stride rhythm's footfalls happen to miss
    # this field's pits, so with it the control would show nothing about the footholds.
    off_sim, off_c, _, off_landings, _, _, _ = approach(False, speed_gait=False)
    assert np.any(in_hole(t, off_landings))
    assert m["penetration_max_m"] < off_sim.metrics(off_c)["penetration_max_m"]


@pytest.mark.slow
def test_the_body_slows_smoothly_in_front_of_a_field_of_holes():
    _, _, _, _, speed, scale, zs = approach(True)
    free = speed[(zs > -1.0) & (zs < 0.5)]
    field = speed[(zs > 3.5) & (zs < 7.0)]
    assert scale.min() < 0.8
    assert np.all(np.diff(scale) > -0.1)  # eased, never a jump
    assert np.median(field) < 0.9 * np.median(free)
    off = approach(False)
    assert np.all(off[5] == 1.0)  # adaptive steps off: no slow-down


@pytest.mark.slow
def test_target_scores_are_in_range_and_match_the_kernel_for_refreshed_rows():
    t = holes()
    sim = Simulation(t)
    c = sim.spawn("spider", x=0.3, z=1.0)
    sim.drive(c, forward=1.0)
    sim.run(2.0)
    w = sim.world
    tg = w.limb[Target]
    assert np.all((tg.score >= 0.0) & (tg.score <= 1.0))
    # The rows refreshed on the last tick (IK counts the tick after Anchoring ran) hold the kernel's
    # edge term of their target, and their score is its product with the slope and reach terms.
    # (Gait moves the hips after Anchoring scored, so the reach term is recomputed here once the
    # standing body has settled.)
    sim.drive(c)
    sim.run(3.0)
    every = w.tuning.anchoring.edge_every
    rows = np.arange((w.tick - 1) % every, w.L, every)
    p = tg.position[rows]
    np.testing.assert_array_equal(tg.edge[rows], fs.edge_term(t, p[:, 0], p[:, 2], p[:, 1], w.reach[rows]))
    want, _, _ = fs.score_footholds(t, p[:, 0], p[:, 2], w.poses.hips()[rows], w.reach[rows])
    np.testing.assert_allclose(tg.score[rows], np.where(tg.grounded[rows], want, 0.0), atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["mech_spider", "centipede"])
def test_other_creatures_keep_out_of_the_holes_too(creature):
    t = holes()
    sim = Simulation(t)
    c = sim.spawn(creature, x=0.3, z=-3.0)
    sim.drive(c, forward=1.0)
    w = sim.world
    landings = []
    for _ in range(round(10.0 / sim.dt)):
        sim.step()
        landings.extend(w.limb[TipConstraint].destination[r].copy() for r in np.flatnonzero(w.lifted))
    assert len(landings) > 10
    assert not np.any(in_hole(t, np.array(landings)))
