"""Joint limits: the kernels (against scalar twins), the component, and limits in the running IK."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ecs_loco.components import JointLimits, Limb, TipConstraint
from ecs_loco import Simulation, Terrain
from ecs_loco.core.limits import (
    clamp_distance,
    clamp_signed,
    clamp_to_cone,
    cone_two_bone,
    default_limits,
    hinge_reach,
    interior_angle,
    validate_limits,
)
from ecs_loco.creatures import reference_creature
from ecs_loco.systems.ik import IK

try:
    from scalar_ik import (
        clamp_distance_scalar,
        clamp_signed_scalar,
        clamp_to_cone_scalar,
        cone_two_bone_scalar,
        hinge_reach_scalar,
        interior_angle_scalar,
    )
except ImportError:  # tests/ collected as a package
    from tests.scalar_ik import (
        clamp_distance_scalar,
        clamp_signed_scalar,
        clamp_to_cone_scalar,
        cone_two_bone_scalar,
        hinge_reach_scalar,
        interior_angle_scalar,
    )

ATOL = 1e-9


def unit_rows(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# ---------------------------------------------------------------------------
# Kernels against their scalar twins
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(3))
def test_interior_angle_matches_its_scalar_twin(seed):
    rng = np.random.default_rng(seed)
    a, b, c = (rng.uniform(-2, 2, (200, 3)) for _ in range(3))
    got = interior_angle(a, b, c)
    want = [interior_angle_scalar(*map(tuple, p)) for p in zip(a, b, c)]
    np.testing.assert_allclose(got, want, atol=1e-7)


@pytest.mark.parametrize("seed", range(3))
def test_hinge_reach_matches_the_law_of_cosines(seed):
    rng = np.random.default_rng(seed)
    l1, l2 = rng.uniform(0.1, 2.0, (2, 200))
    lo = rng.uniform(0, math.pi, 200)
    hi = rng.uniform(lo, math.pi)
    d_lo, d_hi = hinge_reach(l1, l2, lo, hi)
    want = np.array([hinge_reach_scalar(*x) for x in zip(l1, l2, lo, hi)])
    np.testing.assert_allclose(np.stack([d_lo, d_hi], 1), want, atol=ATOL)


@pytest.mark.parametrize("seed", range(3))
def test_clamp_distance_matches_its_scalar_twin(seed):
    rng = np.random.default_rng(seed)
    root, target = rng.uniform(-2, 2, (2, 300, 3))
    d_min = rng.uniform(0, 1.5, 300)
    d_max = d_min + rng.uniform(0, 1.5, 300)
    got = clamp_distance(root, target, d_min, d_max)
    want = [clamp_distance_scalar(tuple(r), tuple(t), lo, hi) for r, t, lo, hi in zip(root, target, d_min, d_max)]
    np.testing.assert_allclose(got, want, atol=ATOL)


@pytest.mark.parametrize("seed", range(3))
def test_clamp_to_cone_matches_its_scalar_twin(seed):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(300, 3)) * rng.uniform(0.1, 3, (300, 1))
    axis = unit_rows(rng, 300)
    cone = rng.uniform(0.05, math.pi - 0.05, 300)
    got = clamp_to_cone(d, axis, cone)
    want = [clamp_to_cone_scalar(tuple(x), tuple(a), c) for x, a, c in zip(d, axis, cone)]
    np.testing.assert_allclose(got, want, atol=1e-8)
    angle = np.arccos(np.clip(np.sum(got * axis, 1) / np.linalg.norm(got, axis=1), -1, 1))
    assert np.all(angle <= cone + 1e-9)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), np.linalg.norm(d, axis=1), atol=ATOL)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
def test_cone_two_bone_matches_a_brute_force_twin(seed):
    rng = np.random.default_rng(seed)
    n = 40
    root = rng.uniform(-1, 1, (n, 3))
    mid = root + unit_rows(rng, n) * rng.uniform(0.3, 1.0, (n, 1))
    tip = mid + unit_rows(rng, n) * rng.uniform(0.3, 1.0, (n, 1))
    axis = unit_rows(rng, n)
    cone = rng.uniform(0.3, 2.5, n)
    got_mid, got_tip = cone_two_bone(root, mid, tip, axis, cone)
    for i in range(n):
        want_mid, want_tip = cone_two_bone_scalar(*(tuple(x[i]) for x in (root, mid, tip, axis)), cone[i])
        # The twin searches swings on a 0.05° grid.
        np.testing.assert_allclose(got_mid[i], want_mid, atol=3e-3)
        np.testing.assert_allclose(got_tip[i], want_tip, atol=3e-3)


def test_cone_two_bone_keeps_bones_and_knee_angle_and_ends_inside_the_cone():
    rng = np.random.default_rng(7)
    n = 500
    root = rng.uniform(-1, 1, (n, 3))
    mid = root + unit_rows(rng, n) * rng.uniform(0.3, 1.0, (n, 1))
    tip = mid + unit_rows(rng, n) * rng.uniform(0.3, 1.0, (n, 1))
    axis = unit_rows(rng, n)
    cone = rng.uniform(0.2, 2.8, n)
    m, t = cone_two_bone(root, mid, tip, axis, cone)
    np.testing.assert_allclose(np.linalg.norm(m - root, axis=1), np.linalg.norm(mid - root, axis=1), atol=ATOL)
    np.testing.assert_allclose(np.linalg.norm(t - m, axis=1), np.linalg.norm(tip - mid, axis=1), atol=ATOL)
    np.testing.assert_allclose(interior_angle(root, m, t), interior_angle(root, mid, tip), atol=1e-7)
    up = m - root
    ang = np.arccos(np.clip(np.sum(up * axis, 1) / np.linalg.norm(up, axis=1), -1, 1))
    assert np.all(ang <= cone + 1e-7)
    assert np.all(np.isfinite(m)) and np.all(np.isfinite(t))


def test_a_swing_that_fits_the_cone_leaves_the_tip_on_its_target():
    root = np.zeros(3)
    tip = np.array([0.0, -1.0, 0.0])
    # Knee bent toward -x; the rest direction points out to +x and down: a swing fixes it.
    mid = np.array([-0.5, -0.5, 0.0])
    axis = np.array([1.0, -1.0, 0.0]) / math.sqrt(2)
    m, t = cone_two_bone(root, mid, tip, axis, math.radians(60))
    np.testing.assert_allclose(t, tip, atol=ATOL)
    assert np.degrees(math.acos(np.dot(m / np.linalg.norm(m), axis))) == pytest.approx(60.0, abs=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_clamp_signed_matches_its_scalar_twin(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-10, 10, 500)
    lo = rng.uniform(-math.pi, math.pi, 500)
    hi = np.minimum(lo + rng.uniform(0, math.pi, 500), math.pi)
    got = clamp_signed(a, lo, hi)
    want = [clamp_signed_scalar(*x) for x in zip(a, lo, hi)]
    np.testing.assert_allclose(got, want, atol=ATOL)


# ---------------------------------------------------------------------------
# Validation and the component
# ---------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"hinge_min_deg": [-5.0], "hinge_max_deg": [90.0]}, ("hinge_min_deg", "-5.0")),
        ({"hinge_min_deg": [10.0], "hinge_max_deg": [190.0]}, ("hinge_max_deg", "190.0")),
        ({"hinge_min_deg": [100.0], "hinge_max_deg": [90.0]}, ("hinge_min_deg[0]", "100.0", "90.0")),
        ({"hinge_min_deg": [float("nan")], "hinge_max_deg": [90.0]}, ("hinge_min_deg", "nan")),
        ({"hinge_min_deg": [10.0, 20.0], "hinge_max_deg": [90.0]}, ("hinge_min_deg", "2", "1")),
        ({"hinge_min_deg": [10.0], "hinge_max_deg": [90.0], "cone_deg": 0.0}, ("cone_deg", "0.0")),
        ({"hinge_min_deg": [10.0], "hinge_max_deg": [90.0], "cone_deg": 200.0}, ("cone_deg", "200.0")),
    ],
)
def test_bad_limits_are_refused_naming_the_field_and_the_value(kwargs, words):
    with pytest.raises(ValueError) as err:
        JointLimits(**kwargs)
    for w in words:
        assert w in str(err.value)


def test_a_cone_that_is_not_a_number_is_a_type_error():
    with pytest.raises(TypeError, match="cone_deg"):
        JointLimits([10.0], [90.0], cone_deg="wide")


def test_limits_with_the_wrong_joint_count_are_refused_naming_the_limb():
    spec = reference_creature("alien_crab")
    limbs = list(spec.limbs)
    limbs[0] = replace(limbs[0], limits=JointLimits([10.0, 10.0], [180.0, 180.0]))
    with pytest.raises(ValueError, match=r"limb 'L1' limits.*inner joint"):
        replace(spec, limbs=tuple(limbs)).validated()


def test_limits_on_an_assembled_limb_with_the_wrong_joint_count_are_refused_by_entity():
    import esper

    from ecs_loco.systems.packing import AssemblyError

    sim = Simulation(Terrain.flat(30.0))
    cid = sim.spawn("alien_crab")
    sim.step(1)
    limb_entity = sim.entities(cid)["limbs"][0]
    with sim._active():
        esper.remove_component(limb_entity, JointLimits)
        esper.add_component(limb_entity, JointLimits([10.0, 10.0], [180.0, 180.0]))
        with pytest.raises(AssemblyError, match=rf"limb entity {limb_entity}.*JointLimits"):
            sim.world.sync()


def test_replacing_a_limbs_limits_at_run_time_takes_effect_next_tick():
    import esper

    sim = Simulation(Terrain.flat(30.0))
    cid = sim.spawn("alien_crab")
    sim.step(1)
    limb_entity = sim.entities(cid)["limbs"][0]
    with sim._active():
        esper.add_component(limb_entity, JointLimits([100.0], [110.0]))
    sim.step(1)
    w = sim.world
    row = w.limb_row[limb_entity]
    assert np.degrees(w.hinge_min[row, 0]) == pytest.approx(100.0)
    limb = w.limb[Limb]
    knee = np.degrees(interior_angle(limb.root[row], limb.mid[row], limb.tip[row]))
    assert 100.0 - 1e-6 <= knee <= 110.0 + 1e-6


def test_default_limits_open_to_straight_and_fold_no_tighter_than_rest():
    j = np.array([[0, 0, 0], [0.5, 0.4, 0], [1.0, -0.5, 0], [1.1, -1.0, 0.0]], float)
    lo, hi, cone = default_limits(j)
    assert hi.tolist() == [180.0, 180.0]
    rest = np.degrees(interior_angle(j[:-2], j[1:-1], j[2:]))
    assert np.all(lo <= rest) and np.all(lo <= 12.0) and np.all(lo >= 0)
    assert cone == 150.0
    validate_limits(lo, hi, cone, joints=4)


def test_every_reference_creature_spawns_with_default_limits_on_every_limb():
    for name in ("spider", "mech_spider", "alien_crab", "centipede"):
        sim = Simulation(Terrain.flat(60.0))
        sim.spawn(name)
        sim.step(1)
        w = sim.world
        assert w.has_limits.all() and w.limits_on.all(), name


# ---------------------------------------------------------------------------
# Limits in the running two-bone IK
# ---------------------------------------------------------------------------

def _crab_with(limits):
    spec = reference_creature("alien_crab")
    return replace(spec, limbs=tuple(replace(l, limits=limits(l)) for l in spec.limbs))


def _pull_feet(sim, toward_hip):
    """Move every planted goal toward (fraction < 1) or away from its hip, then run IK alone."""
    w = sim.world
    tc = w.limb[TipConstraint]
    hips = w.poses.hips()
    tc.position[:] = hips + (tc.position - hips) * toward_hip
    with sim._active():
        next(s for s in sim.systems if isinstance(s, IK)).process()


def test_a_tight_knee_range_keeps_the_two_bone_knee_inside_it():
    lo, hi = 70.0, 120.0
    sim = Simulation(Terrain.flat(40.0))
    sim.spawn(_crab_with(lambda l: JointLimits([lo], [hi])))
    sim.step(1)
    w = sim.world
    for pull in (0.2, 0.5, 1.0, 3.0):
        _pull_feet(sim, pull)
        limb = w.limb[Limb]
        knee = np.degrees(interior_angle(limb.root, limb.mid, limb.tip))
        assert np.all(knee >= lo - 1e-6) and np.all(knee <= hi + 1e-6), pull
        assert np.all(np.isfinite(w.joints))


def test_the_two_bone_tip_goes_as_near_the_goal_as_the_knee_range_allows():
    sim = Simulation(Terrain.flat(40.0))
    sim.spawn(_crab_with(lambda l: JointLimits([60.0], [150.0])))
    sim.step(1)
    w = sim.world
    _pull_feet(sim, 0.15)
    limb = w.limb[Limb]
    goal = w.limb[TipConstraint].position
    # Folded as far as allowed, on the line from the hip to the goal.
    d_tip = np.linalg.norm(limb.tip - limb.root, axis=1)
    np.testing.assert_allclose(d_tip, w.min_reach, atol=1e-9)
    u_goal = (goal - limb.root) / np.linalg.norm(goal - limb.root, axis=1)[:, None]
    np.testing.assert_allclose((limb.tip - limb.root) / d_tip[:, None], u_goal, atol=1e-9)


def test_the_root_cone_keeps_the_first_bone_near_its_rest_direction():
    cone = 40.0
    sim = Simulation(Terrain.flat(40.0))
    sim.spawn(_crab_with(lambda l: JointLimits([5.0], [180.0], cone_deg=cone)))
    sim.step(1)
    w = sim.world
    from ecs_loco.components import Transform

    w.body[Transform].position[0, 1] += 3.0  # feet far below: legs would point straight down
    with sim._active():
        next(s for s in sim.systems if isinstance(s, IK)).process()
    limb = w.limb[Limb]
    R = w.body[Transform].rotation[0]
    rest_dir = (w.rest_mid - w.rest_root) @ R.T
    up = limb.mid - limb.root
    ang = np.degrees(np.arccos(np.sum(up * rest_dir, 1) / np.linalg.norm(up, axis=1) / np.linalg.norm(rest_dir, axis=1)))
    assert np.all(ang <= cone + 1e-6)
    np.testing.assert_allclose(np.linalg.norm(up, axis=1), np.linalg.norm(w.rest_mid - w.rest_root, axis=1), atol=1e-9)


def _walk(spec, **params):
    sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=10.0, seed=5))
    cid = sim.spawn(spec, x=0.0, z=-10.0)
    if params:
        sim.set_params(cid, **params)
    sim.drive(cid, forward=1.0, turn=0.2)
    sim.run(3.0)
    return sim


@pytest.mark.slow
@pytest.mark.parametrize("name", ["spider", "alien_crab"])
def test_switching_limits_off_walks_exactly_as_a_creature_without_limits(name):
    spec = reference_creature(name)
    bare = replace(spec, limbs=tuple(replace(l, limits=None, solver="two_bone") for l in spec.limbs))
    off = _walk(spec, joint_limits=False, multi_joint_ik=False)
    ref = _walk(bare)
    np.testing.assert_array_equal(off.world.joints, ref.world.joints)
    np.testing.assert_array_equal(off.world.reach, ref.world.reach)
    np.testing.assert_array_equal(off.world.min_reach, ref.world.min_reach)


@pytest.mark.slow
def test_default_limits_do_not_bind_while_the_reference_spider_walks_hills():
    sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=10.0, seed=5), record_metrics=True)
    cid = sim.spawn("spider", x=0.0, z=-10.0)
    sim.drive(cid, forward=1.0, turn=0.2)
    sim.run(5.0)
    m = sim.metrics(cid)
    assert m["reach_error_max_m"] < 1e-9
    assert m["foot_skate_max_m"] == 0.0
    assert sim.world.limits_on.all()


@pytest.mark.slow
def test_a_snapshot_keeps_the_limits_and_a_restored_walk_matches_the_original():
    from ecs_loco.snapshot import dumps

    spec = _crab_with(lambda l: JointLimits([60.0], [150.0], cone_deg=100.0))
    sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=10.0, seed=5))
    cid = sim.spawn(spec, x=0.0, z=-10.0)
    sim.drive(cid, forward=1.0)
    sim.run(1.0)
    snap = dumps(sim.snapshot())
    sim.run(1.0)
    other = Simulation(Terrain.flat(10.0))
    other.restore(snap)
    other.drive(cid, forward=1.0)
    other.run(1.0)
    assert other.world.has_limits.all()
    np.testing.assert_array_equal(other.world.min_reach, sim.world.min_reach)
    np.testing.assert_array_equal(other.world.joints, sim.world.joints)


def test_default_limits_keep_the_two_bone_reach_and_fold_the_knee_no_tighter_than_twelve_degrees():
    for name in ("spider", "mech_spider", "alien_crab", "centipede"):
        sim = Simulation(Terrain.flat(60.0))
        sim.spawn(name)
        sim.step(1)
        w = sim.world
        np.testing.assert_array_equal(w.reach, w.reach_two_bone)
        upper = np.linalg.norm(w.rest_mid - w.rest_root, axis=1)
        lower = np.linalg.norm(w.rest_tip - w.rest_mid, axis=1)
        folded = np.sqrt(upper**2 + lower**2 - 2 * upper * lower * np.cos(np.radians(12.0)))
        np.testing.assert_allclose(w.min_reach, np.maximum(folded, w.min_reach_two_bone), atol=1e-12)
