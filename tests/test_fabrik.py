"""FABRIK for long limbs: the batched kernel, and whole creatures walking on it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecs_loco.components import Limb, TipConstraint
from ecs_loco import Simulation, Terrain
from ecs_loco.core.fabrik import solve_fabrik
from ecs_loco.core.limits import interior_angle
from ecs_loco.creatures import reference_creature

try:
    from conftest import SHARED
except ImportError:  # tests/ collected as a package
    from tests.conftest import SHARED

#: The issue's requirement for reachable targets.
REACH_ERROR = 1e-3
BONE_TOL = 1e-9


def bent_chains(rng, n, joints):
    """``(n, J, 3)`` chains hanging down from the origin, bending toward +x, of assorted bone lengths."""
    lengths = rng.uniform(0.1, 0.6, (n, joints - 1))
    bend = rng.uniform(0.1, 0.5, (n, 1)) * np.linspace(1.0, -1.0, joints - 1)[None, :]
    ang = -math.pi / 2 + bend
    steps = np.stack([np.cos(ang), np.sin(ang), rng.normal(0, 0.05, ang.shape)], -1)
    steps /= np.linalg.norm(steps, axis=-1, keepdims=True)
    P = np.zeros((n, joints, 3))
    P[:, 1:] = np.cumsum(steps * lengths[..., None], axis=1)
    return P, lengths


def nearest_reach(lengths):
    """How near the root a free chain's tip can come: 0 unless one bone outweighs all the others."""
    return np.maximum(2.0 * lengths.max(-1) - lengths.sum(-1), 0.0)


def reachable_targets(rng, P, lengths, lo=0.3, hi=0.98):
    n = len(P)
    direction = rng.normal(size=(n, 3))
    direction[:, 1] -= 1.0  # mostly below the hip, as feet are
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    total = lengths.sum(1)
    near = np.maximum(lo * total, nearest_reach(lengths) + 0.02 * total)
    return P[:, 0] + direction * rng.uniform(near, hi * total)[:, None]


def bones(P):
    return np.linalg.norm(np.diff(P, axis=-2), axis=-1)


HINT = np.array([1.0, 0.0, 0.0])


@pytest.mark.parametrize("joints", [4, 5, 6, 7])
@pytest.mark.parametrize("seed", range(3))
def test_a_reachable_target_is_hit_within_a_millimetre_and_bones_keep_their_length(joints, seed):
    rng = np.random.default_rng(100 * joints + seed)
    P, lengths = bent_chains(rng, 400, joints)
    T = reachable_targets(rng, P, lengths)
    res = solve_fabrik(P, T, HINT)
    tip_error = np.linalg.norm(res.joints[:, -1] - T, axis=1)
    assert tip_error.max() < REACH_ERROR
    assert res.error.max() < REACH_ERROR
    np.testing.assert_allclose(bones(res.joints), lengths, atol=BONE_TOL)
    np.testing.assert_array_equal(res.joints[:, 0], P[:, 0])
    assert res.iterations <= 40


@settings(max_examples=60, deadline=None)
@given(
    joints=st.integers(4, 7),
    seed=st.integers(0, 2**31 - 1),
    fraction=st.floats(0.0, 1.0),
)
def test_any_reachable_target_is_hit_within_a_millimetre(joints, seed, fraction):
    rng = np.random.default_rng(seed)
    P, lengths = bent_chains(rng, 1, joints)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    total = lengths.sum()
    near = nearest_reach(lengths)[0] + 0.02 * total
    T = P[:, 0] + direction * (near + fraction * (0.99 * total - near))
    res = solve_fabrik(P, T, HINT)
    assert np.linalg.norm(res.joints[0, -1] - T[0]) < REACH_ERROR
    np.testing.assert_allclose(bones(res.joints), lengths, atol=BONE_TOL)


@pytest.mark.parametrize("joints", [3, 4, 6])
def test_an_unreachable_target_gets_the_chain_pointing_straight_at_it_without_nan(joints):
    rng = np.random.default_rng(joints)
    P, lengths = bent_chains(rng, 50, joints)
    T = P[:, 0] + rng.normal(size=(50, 3)) * 10.0
    res = solve_fabrik(P, T, HINT)
    assert np.all(np.isfinite(res.joints))
    u = (T - P[:, 0]) / np.linalg.norm(T - P[:, 0], axis=1)[:, None]
    # Every joint on the ray toward the target, at its distance along the chain.
    along = np.concatenate([np.zeros((50, 1)), np.cumsum(lengths, 1)], 1)
    np.testing.assert_allclose(res.joints, P[:, :1] + along[..., None] * u[:, None, :], atol=1e-9)


def test_degenerate_targets_and_hints_give_no_nan():
    rng = np.random.default_rng(3)
    P, lengths = bent_chains(rng, 4, 5)
    T = np.array([P[0, 0], P[1, -1], P[2, 0] + [0, -1e-13, 0], P[3, 2]])  # on the root, on the tip, ...
    H = np.array([P[0, 0], P[1, 0], P[2, -1], P[3, 0] + [0, -1.0, 0]])  # hints on the root or the line
    res = solve_fabrik(P, T, H)
    assert np.all(np.isfinite(res.joints))
    np.testing.assert_allclose(bones(res.joints), lengths, atol=BONE_TOL)


def test_the_overall_bend_follows_the_hint_whichever_side_it_is_on():
    rng = np.random.default_rng(5)
    P, lengths = bent_chains(rng, 200, 5)
    T = reachable_targets(rng, P, lengths, 0.5, 0.9)
    offsets = []
    for hint in ([3.0, 0.0, 0.0], [-3.0, 0.0, 0.0]):
        res = solve_fabrik(P, T, np.array(hint))
        A = res.joints[:, 0]
        u = (T - A) / np.linalg.norm(T - A, axis=1)[:, None]
        h = np.array(hint) - A
        side = h - u * np.sum(h * u, 1)[:, None]
        side /= np.linalg.norm(side, axis=1)[:, None]
        off = np.sum((res.joints[:, 1:-1] - A[:, None]) * side[:, None], -1)
        # The chain bows toward the hint: its inner joints lie on the hint's side on the whole.
        # Free FABRIK may leave a joint near an end a little across the line, and (1 chain in
        # 200 here, a target up beside the hip) settle into an S.
        assert np.mean(off.sum(1) > 0.0) >= 0.99
        assert np.mean(off.max(1) > np.abs(off.min(1))) >= 0.99
        offsets.append(off)
    # A hint mirrored through the chain's plane mirrors the solve.
    np.testing.assert_allclose(offsets[0], offsets[1], atol=1e-9)


def test_the_iteration_cap_is_respected_and_reported():
    rng = np.random.default_rng(9)
    P, lengths = bent_chains(rng, 100, 6)
    T = reachable_targets(rng, P, lengths)
    res = solve_fabrik(P, T, HINT, max_iterations=1, tolerance=1e-12)
    assert res.iterations == 1
    assert np.all(np.isfinite(res.joints))


def test_limits_are_respected_exactly_by_every_returned_pose():
    rng = np.random.default_rng(11)
    n, J = 300, 6
    P, lengths = bent_chains(rng, n, J)
    T = P[:, 0] + rng.normal(size=(n, 3)) * lengths.sum(1)[:, None] * 0.7
    lo = np.full((n, J - 2), math.radians(90.0))
    hi = np.full((n, J - 2), math.radians(175.0))
    axis = np.tile([0.0, -1.0, 0.0], (n, 1))
    cone = np.full(n, math.radians(50.0))
    res = solve_fabrik(P, T, HINT, hinge_min=lo, hinge_max=hi, cone_axis=axis, cone=cone)
    j = res.joints
    ang = interior_angle(j[:, :-2], j[:, 1:-1], j[:, 2:])
    assert np.all(ang >= lo - 1e-7) and np.all(ang <= hi + 1e-7)
    first = j[:, 1] - j[:, 0]
    c = np.sum(first * axis, 1) / np.linalg.norm(first, axis=1)
    # The cone holds where the plane through root, target and hint cuts it; elsewhere the first
    # bone takes the in-plane direction nearest the cone's axis.
    normal = np.cross(T - P[:, 0], HINT - P[:, 0])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    nearest = np.degrees(np.arccos(np.sqrt(1.0 - np.sum(normal * axis, 1) ** 2)))
    angle = np.degrees(np.arccos(np.clip(c, -1, 1)))
    cuts = nearest < 50.0 - 1e-6
    assert cuts.mean() > 0.3
    assert np.all(angle[cuts] <= 50.0 + 1e-6)
    np.testing.assert_allclose(angle[~cuts], nearest[~cuts], atol=1e-6)
    np.testing.assert_allclose(bones(j), lengths, atol=BONE_TOL)
    assert np.all(np.isfinite(j))


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"joints": np.zeros((2, 2, 3))}, "J >= 3"),
        ({"target": np.zeros((3, 2))}, "target"),
        ({"hint": np.zeros((5, 3))}, "hint"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"hinge_min": np.zeros((2, 2))}, "hinge_min and hinge_max"),
        ({"cone": np.ones(2)}, "cone_axis and cone"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, words):
    args = {"joints": np.zeros((2, 4, 3)) + np.arange(4)[None, :, None], "target": np.zeros((2, 3)), "hint": HINT}
    args.update(kwargs)
    with pytest.raises(ValueError, match=words):
        solve_fabrik(args.pop("joints"), args.pop("target"), args.pop("hint"), **args)


# ---------------------------------------------------------------------------
# Whole creatures
# ---------------------------------------------------------------------------

def long_legged_spider(bones_per_leg=6):
    """The reference spider with each lower leg split into ``bones_per_leg - 1`` bones bowed outward."""
    spec = reference_creature("spider")
    limbs = []
    for limb in spec.limbs:
        j = np.asarray(limb.rest_joints)
        hip, knee, foot = j[0], j[1], j[-1]
        out = knee - hip
        out[1] = 0.0
        out /= np.linalg.norm(out)
        s = np.linspace(0.0, 1.0, bones_per_leg)[1:-1]
        lower = knee + (foot - knee) * s[:, None] + out * (0.25 * np.sin(np.pi * s))[:, None]
        limbs.append(replace(limb, rest_joints=np.vstack([hip, knee, lower, foot])))
    return replace(spec, name="long_spider", limbs=tuple(limbs))


def _walk_hills(spec, seconds=6.0, **params):
    sim = Simulation(Terrain.hills(80.0, amplitude=1.5, wavelength=14.0, seed=3), record_metrics=True)
    cid = sim.spawn(spec, x=0.0, z=-20.0)
    if params:
        sim.set_params(cid, **params)
    sim.drive(cid, forward=1.0, turn=0.15)
    joints = []
    for _ in range(int(seconds * 60)):
        sim.step(1)
        joints.append(sim.world.joints.copy())
    return sim, cid, np.array(joints)


@pytest.mark.slow
@pytest.mark.parametrize("limits", [True, False])
def test_a_spider_with_six_bone_legs_walks_hills_on_fabrik_within_a_millimetre(limits):
    spec = long_legged_spider(6)
    assert len(spec.limbs[0].rest_joints) == 7
    sim, cid, joints = _walk_hills(spec, joint_limits=limits)
    w = sim.world
    assert w.use_fabrik.all() and [J for J, _ in w.fabrik_groups] == [7]
    m = sim.metrics(cid)
    assert m["reach_error_max_m"] < REACH_ERROR
    assert m["foot_skate_max_m"] == 0.0
    assert m["progress_m"] > 4.0
    assert np.all(np.isfinite(joints))
    # Every drawn bone keeps its rest length on every tick.
    rest = np.linalg.norm(np.diff(w.rest_joints, axis=1), axis=-1)
    drawn = np.linalg.norm(np.diff(joints, axis=2), axis=-1)
    np.testing.assert_allclose(drawn, np.broadcast_to(rest, drawn.shape), atol=1e-9)
    # reach is what the chain can really reach (all bones), not the two-bone span.
    np.testing.assert_allclose(w.reach, w.chain_length)
    limb = w.limb[Limb]
    np.testing.assert_array_equal(limb.tip, w.joints[:, -1])
    np.testing.assert_array_equal(limb.mid, w.joints[np.arange(w.L), w.mid_row])


def test_the_long_legged_spider_on_two_bone_when_multi_joint_ik_is_off():
    sim, cid, _ = _walk_hills(long_legged_spider(6), seconds=2.0, multi_joint_ik=False)
    w = sim.world
    assert not w.use_fabrik.any() and w.fabrik_groups == []
    # The two-bone span: default limits let the leg open to straight.
    np.testing.assert_array_equal(w.reach, w.reach_two_bone)
    m = sim.metrics(cid)
    assert m["foot_skate_max_m"] == 0.0 and m["reach_error_max_m"] < 1e-9


def test_switching_multi_joint_ik_at_run_time_changes_the_solver_and_the_reach_next_tick():
    sim = Simulation(Terrain.flat(40.0))
    cid = sim.spawn(long_legged_spider(5))
    sim.step(1)
    w = sim.world
    assert w.use_fabrik.all()
    sim.set_params(cid, multi_joint_ik=False)
    sim.step(1)
    assert not w.use_fabrik.any()
    np.testing.assert_array_equal(w.reach, w.reach_two_bone)
    sim.set_params(cid, multi_joint_ik=True)
    sim.step(2)
    assert w.use_fabrik.all()


def test_the_reference_spider_stays_on_two_bone_by_default():
    sim = Simulation(Terrain.flat(40.0))
    sim.spawn("spider")
    sim.step(1)
    assert not sim.world.use_fabrik.any()


@pytest.mark.slow
def test_a_limb_can_ask_for_fabrik_or_two_bone_explicitly():
    spec = reference_creature("alien_crab")
    spec = replace(spec, limbs=tuple(replace(l, solver="fabrik") for l in spec.limbs))
    sim = Simulation(Terrain.flat(40.0), record_metrics=True)
    cid = sim.spawn(spec)
    sim.drive(cid, forward=1.0)
    sim.run(2.0)
    assert sim.world.use_fabrik.all()
    m = sim.metrics(cid)
    assert m["reach_error_max_m"] < REACH_ERROR and m["foot_skate_max_m"] == 0.0
    with pytest.raises(ValueError, match="solver"):
        Limb(0, np.eye(3), "left", solver="ccd")


def test_the_fox_walks_with_fabrik_on_its_hind_legs():
    fox = SHARED / "models" / "fox" / "Fox.glb"
    if not fox.is_file():
        pytest.skip(f"test model {fox} not found (not part of the repository)")
    import ecs_loco

    spec = ecs_loco.load_gltf(fox, scale=0.01)
    solvers = {l.name: l.solver for l in spec.limbs}
    assert solvers["b_LeftLeg01_015"] == solvers["b_RightLeg01_019"] == "fabrik"
    assert solvers["b_LeftUpperArm_09"] == "auto"
    sim = Simulation(Terrain.hills(40.0, amplitude=0.3, wavelength=8.0, seed=2), record_metrics=True)
    cid = sim.spawn(spec, x=0.0, z=-8.0)
    sim.drive(cid, forward=1.0)
    sim.run(5.0)
    w = sim.world
    assert w.use_fabrik.sum() == 2
    m = sim.metrics(cid)
    assert m["reach_error_max_m"] < REACH_ERROR
    assert m["foot_skate_max_m"] == 0.0
    assert m["progress_m"] > 2.0
    assert np.all(np.isfinite(w.joints))
    assert np.all(np.isfinite(w.limb[TipConstraint].position))
