"""Tests for ecs_loco.core.ik: the batched two-bone solver and chain reach."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ecs_loco.core.ik import chain_reach, solve_two_bone

try:
    from scalar_ik import solve_two_bone_scalar
except ImportError:  # tests/ collected as a package
    from tests.scalar_ik import solve_two_bone_scalar

#: The reference vectors below are given to 6 decimals.
ATOL_SOLVER = 1e-6
#: Pure floating-point agreement (lengths, landing, twin vs kernel).
ATOL_EXACT = 1e-9

# ---------------------------------------------------------------------------
# Reference vectors of Unity Animation Rigging's two-bone solver
# ---------------------------------------------------------------------------

ROOT = (0.0, 1.0, 0.0)
MID = (0.3, 0.6, 0.1)
TIP = (0.3, 0.0, 0.0)
TARGET = (0.5, 0.2, 0.2)
STRAIGHT_MID = (0.0, 0.5, 0.0)
STRAIGHT_TIP = (0.0, 0.0, 0.0)
STRAIGHT_TARGET = (0.0, 0.4, 0.3)

UNITY_CASES = {
    "no hint": (
        dict(root=ROOT, mid=MID, tip=TIP, target=TARGET),
        (0.416128, 0.802185, 0.218418),
        (0.5, 0.2, 0.2),
    ),
    "hint with weight 1": (
        dict(root=ROOT, mid=MID, tip=TIP, target=TARGET, hint=(0.2, 0.6, 1.0)),
        (0.178111, 0.689631, 0.363246),
        (0.5, 0.2, 0.2),
    ),
    "hint with weight 0.5": (
        dict(root=ROOT, mid=MID, tip=TIP, target=TARGET, hint=(0.2, 0.6, 1.0), hint_weight=0.5),
        (0.300232, 0.758669, 0.334096),
        (0.5, 0.2, 0.2),
    ),
    "position weight 0.5": (
        dict(root=ROOT, mid=MID, tip=TIP, target=TARGET, position_weight=0.5),
        (0.377722, 0.703623, 0.171717),
        (0.4, 0.1, 0.1),
    ),
    "unreachable target": (
        dict(root=ROOT, mid=MID, tip=TIP, target=(2.0, 1.0, 0.0)),
        (0.509902, 1.0, 0.0),
        (1.118178, 1.0, 0.0),
    ),
    "straight chain": (
        dict(root=ROOT, mid=STRAIGHT_MID, tip=STRAIGHT_TIP, target=STRAIGHT_TARGET),
        (0.0, 0.865831, 0.481662),
        (0.0, 0.4, 0.3),
    ),
    "straight chain with hint": (
        dict(root=ROOT, mid=STRAIGHT_MID, tip=STRAIGHT_TIP, target=STRAIGHT_TARGET, hint=(0.0, 0.5, -1.0)),
        (0.0, 0.534169, -0.181662),
        (0.0, 0.4, 0.3),
    ),
}


def bone_lengths(root, mid, tip):
    root, mid, tip = (np.asarray(x, dtype=float) for x in (root, mid, tip))
    return np.linalg.norm(mid - root, axis=-1), np.linalg.norm(tip - mid, axis=-1)


@pytest.mark.parametrize("case", list(UNITY_CASES), ids=list(UNITY_CASES))
def test_unity_reference_vector_is_reproduced(case):
    kwargs, want_mid, want_tip = UNITY_CASES[case]
    new_mid, new_tip = solve_two_bone(**kwargs)
    np.testing.assert_allclose(new_mid, want_mid, rtol=0, atol=ATOL_SOLVER)
    np.testing.assert_allclose(new_tip, want_tip, rtol=0, atol=ATOL_SOLVER)
    want_l1, want_l2 = bone_lengths(kwargs["root"], kwargs["mid"], kwargs["tip"])
    got_l1, got_l2 = bone_lengths(kwargs["root"], new_mid, new_tip)
    assert got_l1 == pytest.approx(want_l1, abs=ATOL_EXACT)
    assert got_l2 == pytest.approx(want_l2, abs=ATOL_EXACT)


@pytest.mark.parametrize("case", list(UNITY_CASES), ids=list(UNITY_CASES))
def test_scalar_twin_reproduces_the_unity_reference_vector_too(case):
    kwargs, want_mid, want_tip = UNITY_CASES[case]
    new_mid, new_tip = solve_two_bone_scalar(**kwargs)
    np.testing.assert_allclose(new_mid, want_mid, rtol=0, atol=ATOL_SOLVER)
    np.testing.assert_allclose(new_tip, want_tip, rtol=0, atol=ATOL_SOLVER)


@pytest.mark.slow
def test_all_unity_cases_solve_together_as_one_batch():
    cases = list(UNITY_CASES.values())
    hint_rows = [kw.get("hint", (0.0, 0.0, 0.0)) for kw, _, _ in cases]
    hint_weights = [kw.get("hint_weight", 1.0) if "hint" in kw else 0.0 for kw, _, _ in cases]
    new_mid, new_tip = solve_two_bone(
        [kw["root"] for kw, _, _ in cases],
        [kw["mid"] for kw, _, _ in cases],
        [kw["tip"] for kw, _, _ in cases],
        [kw["target"] for kw, _, _ in cases],
        hint=hint_rows,
        hint_weight=hint_weights,
        position_weight=[kw.get("position_weight", 1.0) for kw, _, _ in cases],
    )
    np.testing.assert_allclose(new_mid, [m for _, m, _ in cases], rtol=0, atol=ATOL_SOLVER)
    np.testing.assert_allclose(new_tip, [t for _, _, t in cases], rtol=0, atol=ATOL_SOLVER)


# ---------------------------------------------------------------------------
# Batched kernel against the literal scalar twin
# ---------------------------------------------------------------------------

def random_limbs(rng, n):
    """Chains of assorted proportions with reachable, unreachable and too-close targets."""
    root = rng.uniform(-3.0, 3.0, (n, 3))
    mid = root + rng.normal(size=(n, 3)) * rng.uniform(0.1, 1.5, (n, 1))
    tip = mid + rng.normal(size=(n, 3)) * rng.uniform(0.1, 1.5, (n, 1))
    l1, l2 = bone_lengths(root, mid, tip)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    kind = rng.integers(0, 3, n)  # 0 reachable, 1 unreachable, 2 too close
    lo, hi = np.abs(l1 - l2), l1 + l2
    dist = np.select(
        [kind == 0, kind == 1, kind == 2],
        [lo + rng.uniform(0, 1, n) * (hi - lo), hi * rng.uniform(1.0, 3.0, n), lo * rng.uniform(0, 1, n)],
    )
    target = root + direction * dist[:, None]
    hint = root + rng.normal(size=(n, 3)) * 2.0
    return root, mid, tip, target, hint


def twin_batch(root, mid, tip, target, hint=None, hint_weight=None, position_weight=None):
    n = len(root)
    hw = np.ones(n) if hint_weight is None else np.broadcast_to(hint_weight, (n,))
    pw = np.ones(n) if position_weight is None else np.broadcast_to(position_weight, (n,))
    mids, tips = [], []
    for i in range(n):
        m, t = solve_two_bone_scalar(
            root[i], mid[i], tip[i], target[i], None if hint is None else hint[i], hw[i], pw[i]
        )
        mids.append(m)
        tips.append(t)
    return np.array(mids), np.array(tips)


def weights(rng, n):
    """Uniform weights with exact 0 and 1 sprinkled in."""
    w = rng.uniform(0.0, 1.0, n)
    w[rng.uniform(size=n) < 0.15] = 0.0
    w[rng.uniform(size=n) < 0.15] = 1.0
    return w


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_solve_matches_scalar_twin_without_hint(seed):
    rng = np.random.default_rng(seed)
    root, mid, tip, target, _ = random_limbs(rng, 300)
    pw = weights(rng, 300)
    got = solve_two_bone(root, mid, tip, target, position_weight=pw)
    want = twin_batch(root, mid, tip, target, position_weight=pw)
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("seed", [10, 11, 12])
def test_batched_solve_matches_scalar_twin_with_hints_and_weights(seed):
    rng = np.random.default_rng(seed)
    root, mid, tip, target, hint = random_limbs(rng, 300)
    hw, pw = weights(rng, 300), weights(rng, 300)
    got = solve_two_bone(root, mid, tip, target, hint, hint_weight=hw, position_weight=pw)
    want = twin_batch(root, mid, tip, target, hint, hw, pw)
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("scalar_weight", [0.0, 0.3, 1.0])
def test_scalar_weights_match_scalar_twin(scalar_weight):
    rng = np.random.default_rng(42)
    root, mid, tip, target, hint = random_limbs(rng, 100)
    got = solve_two_bone(root, mid, tip, target, hint, scalar_weight, scalar_weight)
    want = twin_batch(root, mid, tip, target, hint, scalar_weight, scalar_weight)
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=ATOL_EXACT)


# Hand-made degenerate chains: (root, mid, tip, target, hint).
DEGENERATE = {
    "straight chain, target on its line": ((0, 1, 0), (0, 0.5, 0), (0, 0, 0), (0, 0.2, 0), None),
    "straight vertical chain, hint on its line": ((0, 1, 0), (0, 0.5, 0), (0, 0, 0), (0, 0.2, 0), (0, 3, 0)),
    "straight horizontal chain, target on its line": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (1.5, 0, 0), None),
    "straight slanted chain, target on its line": ((0, 0, 0), (1, 1, 1), (2, 2, 2), (1, 1, 1), None),
    "folded chain, target on its line": ((0, 0, 0), (1, 0, 0), (0.5, 0, 0), (0.8, 0, 0), None),
    "folded chain with hint": ((0, 0, 0), (1, 0, 0), (0.5, 0, 0), (0.8, 0, 0), (0.5, 0, 1)),
    "target at the root": ((0, 0, 0), (0.3, -0.5, 0.1), (0.4, -1, 0), (0, 0, 0), None),
    "target at the root, equal bones": ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 0, 0), (0, 0, 2)),
    "tip at the root": ((0, 0, 0), (1, 0, 0), (0, 0, 0), (0.5, 0.5, 0), None),
    "mid at the root": ((0, 0, 0), (0, 0, 0), (0, -1, 0), (0.3, -0.2, 0), None),
    "tip at the mid": ((0, 0, 0), (0, -1, 0), (0, -1, 0), (0.5, -0.2, 0), (1, 0, 0)),
    "all points equal": ((1, 2, 3), (1, 2, 3), (1, 2, 3), (1, 2, 3), (1, 2, 3)),
    "hint at the root": ((0, 1, 0), (0.3, 0.6, 0.1), (0.3, 0, 0), (0.5, 0.2, 0.2), (0, 1, 0)),
    "hint on the root-target line": ((0, 1, 0), (0.3, 0.6, 0.1), (0.3, 0, 0), (0.5, 0.2, 0.2), (1, -1, 0.4)),
    "hint exactly opposite the knee": ((0, 0, 0), (0, 1, 1), (0, 0, 2), (0, 0, 2), (0, -1, 1)),
    "chain pointing away from the target": ((0, 0, 0), (0, -1, 0), (0, -2, 0), (0, 1.5, 0), None),
    "bent chain pointing away from the target": ((0, 0, 0), (0.5, -1, 0), (0, -2, 0), (0, 1.5, 0), (0, 0, 1)),
}


@pytest.mark.parametrize("case", list(DEGENERATE), ids=list(DEGENERATE))
def test_degenerate_chain_matches_scalar_twin_and_keeps_bones(case):
    root, mid, tip, target, hint = DEGENERATE[case]
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint)
    assert np.all(np.isfinite(new_mid)) and np.all(np.isfinite(new_tip))
    want_mid, want_tip = solve_two_bone_scalar(root, mid, tip, target, hint)
    np.testing.assert_allclose(new_mid, want_mid, rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(new_tip, want_tip, rtol=0, atol=ATOL_EXACT)
    want_l1, want_l2 = bone_lengths(root, mid, tip)
    got_l1, got_l2 = bone_lengths(root, new_mid, new_tip)
    assert got_l1 == pytest.approx(want_l1, abs=ATOL_EXACT)
    assert got_l2 == pytest.approx(want_l2, abs=ATOL_EXACT)


@pytest.mark.slow
def test_degenerate_chains_solved_in_one_batch_match_one_by_one():
    rows = list(DEGENERATE.values())
    hints = [h if h is not None else (0, 0, 0) for *_, h in rows]
    hw = [1.0 if h is not None else 0.0 for *_, h in rows]
    batch = solve_two_bone(*(np.array([r[i] for r in rows], float) for i in range(4)), hints, hw)
    for i, (root, mid, tip, target, hint) in enumerate(rows):
        one = solve_two_bone(root, mid, tip, target, hint)
        np.testing.assert_allclose(batch[0][i], one[0], rtol=0, atol=ATOL_EXACT)
        np.testing.assert_allclose(batch[1][i], one[1], rtol=0, atol=ATOL_EXACT)


# ---------------------------------------------------------------------------
# Behaviour
# ---------------------------------------------------------------------------

def test_unreachable_target_straightens_the_leg_toward_it():
    root, mid, tip = np.zeros(3), np.array([0.4, -0.5, 0.0]), np.array([0.0, -1.0, 0.2])
    target = np.array([5.0, 1.0, -2.0])
    new_mid, new_tip = solve_two_bone(root, mid, tip, target)
    l1, l2 = bone_lengths(root, mid, tip)
    direction = target / np.linalg.norm(target)
    np.testing.assert_allclose(new_mid, direction * l1, rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(new_tip, direction * (l1 + l2), rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("long_first", [True, False])
def test_too_close_target_folds_the_leg_as_far_as_it_goes(long_first):
    a, b = (1.0, 0.4) if long_first else (0.4, 1.0)
    root, mid, tip = np.zeros(3), np.array([0.0, -a, 0.0]), np.array([b, -a, 0.0])
    target = np.array([0.0, -0.1, 0.1])  # much closer than |l1 - l2| = 0.6
    new_mid, new_tip = solve_two_bone(root, mid, tip, target)
    direction = target / np.linalg.norm(target)
    np.testing.assert_allclose(new_tip, direction * abs(a - b), rtol=0, atol=ATOL_EXACT)
    # Fully folded: the knee sits on the root-tip line, beyond the tip or behind the root.
    np.testing.assert_allclose(new_mid, direction * (a if long_first else -a), rtol=0, atol=ATOL_EXACT)


def test_zero_position_weight_leaves_the_chain_where_it_is():
    rng = np.random.default_rng(3)
    root, mid, tip, target, hint = random_limbs(rng, 50)
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, position_weight=0.0)
    np.testing.assert_allclose(new_mid, mid, rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(new_tip, tip, rtol=0, atol=ATOL_EXACT)


def test_zero_hint_weight_is_the_same_as_no_hint():
    rng = np.random.default_rng(4)
    root, mid, tip, target, hint = random_limbs(rng, 50)
    with_zero = solve_two_bone(root, mid, tip, target, hint, hint_weight=0.0)
    without = solve_two_bone(root, mid, tip, target)
    np.testing.assert_array_equal(with_zero[0], without[0])
    np.testing.assert_array_equal(with_zero[1], without[1])


def test_full_hint_puts_the_knee_in_the_plane_of_root_target_and_hint():
    rng = np.random.default_rng(5)
    root, mid, tip, target, hint = random_limbs(rng, 200)
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint)
    axis = new_tip - root
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    knee = new_mid - root
    knee_off = knee - axis * (knee * axis).sum(1, keepdims=True)
    hint_off = (hint - root) - axis * ((hint - root) * axis).sum(1, keepdims=True)
    swung = (knee_off**2).sum(1) > 1e-3 * sum(bone_lengths(root, mid, tip)) ** 2
    assert swung.sum() > 50  # the unreachable and folded thirds are straight
    knee_off, hint_off = knee_off[swung], hint_off[swung]
    cos = (knee_off * hint_off).sum(1) / np.linalg.norm(knee_off, axis=1) / np.linalg.norm(hint_off, axis=1)
    np.testing.assert_allclose(cos, 1.0, rtol=0, atol=ATOL_EXACT)


def test_hint_weight_scales_the_tangent_of_half_the_swing():
    # Case "hint with weight 1" swings the knee by θ about AC, weight 0.5 by
    # 2 atan(0.5 tan(θ/2)) -- not by θ/2.
    kwargs = UNITY_CASES["no hint"][0]
    hint = (0.2, 0.6, 1.0)
    base, _ = solve_two_bone(**kwargs)
    full, _ = solve_two_bone(**kwargs, hint=hint)
    half, tip = solve_two_bone(**kwargs, hint=hint, hint_weight=0.5)
    axis = (tip - np.array(ROOT)) / np.linalg.norm(tip - np.array(ROOT))

    def angle_from_base(p):
        u = base - ROOT - axis * np.dot(base - ROOT, axis)
        v = p - ROOT - axis * np.dot(p - ROOT, axis)
        return np.arctan2(np.dot(axis, np.cross(u, v)), np.dot(u, v))

    theta = angle_from_base(full)
    assert angle_from_base(half) == pytest.approx(2 * np.arctan(0.5 * np.tan(theta / 2)), abs=ATOL_EXACT)
    assert abs(angle_from_base(half) - theta / 2) > 0.01


def test_inputs_are_not_modified():
    rng = np.random.default_rng(6)
    arrays = random_limbs(rng, 20)
    copies = [a.copy() for a in arrays]
    solve_two_bone(*arrays, hint_weight=0.7, position_weight=0.4)
    for a, c in zip(arrays, copies):
        np.testing.assert_array_equal(a, c)


def test_results_of_earlier_calls_survive_later_calls():
    rng = np.random.default_rng(7)
    first = random_limbs(rng, 64)
    second = random_limbs(rng, 64)
    mid1, tip1 = solve_two_bone(*first)
    saved = mid1.copy(), tip1.copy()
    solve_two_bone(*second)
    np.testing.assert_array_equal(mid1, saved[0])
    np.testing.assert_array_equal(tip1, saved[1])


def test_threads_solving_at_once_get_their_own_answers():
    rng = np.random.default_rng(8)
    problems = [random_limbs(rng, 500) for _ in range(4)]
    expected = [solve_two_bone(*p) for p in problems]
    results = [None] * len(problems)

    def work(i):
        for _ in range(20):
            results[i] = solve_two_bone(*problems[i], check=False)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(problems))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for got, want in zip(results, expected):
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


def test_check_false_gives_the_same_answer():
    rng = np.random.default_rng(9)
    root, mid, tip, target, hint = random_limbs(rng, 40)
    a = solve_two_bone(root, mid, tip, target, hint, 0.5, 0.8)
    b = solve_two_bone(root, mid, tip, target, hint, 0.5, 0.8, check=False)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_chain_reach_is_the_sum_of_the_bone_lengths():
    assert chain_reach(ROOT, MID, TIP) == pytest.approx(np.sqrt(0.26) + np.sqrt(0.37), abs=ATOL_EXACT)
    rng = np.random.default_rng(10)
    root, mid, tip, _, _ = random_limbs(rng, 30)
    l1, l2 = bone_lengths(root, mid, tip)
    np.testing.assert_allclose(chain_reach(root, mid, tip), l1 + l2, rtol=0, atol=ATOL_EXACT)
    assert chain_reach(np.zeros(3), np.ones((2, 4, 3)), np.ones(3)).shape == (2, 4)


# ---------------------------------------------------------------------------
# Shapes and broadcasting
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("shape", [(3,), (5, 3), (2, 4, 3)])
def test_results_have_the_broadcast_shape_and_match_one_limb_solves(shape):
    rng = np.random.default_rng(11)
    n = int(np.prod(shape[:-1]))
    root, mid, tip, target, hint = (a.reshape(shape) for a in random_limbs(rng, n))
    hw = rng.uniform(size=shape[:-1])
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint, hint_weight=hw)
    assert new_mid.shape == shape and new_tip.shape == shape
    assert new_mid.dtype == np.float64 and new_tip.dtype == np.float64
    for index in np.ndindex(shape[:-1]):
        one = solve_two_bone(root[index], mid[index], tip[index], target[index], hint[index], hw[index])
        np.testing.assert_allclose(new_mid[index], one[0], rtol=0, atol=ATOL_EXACT)
        np.testing.assert_allclose(new_tip[index], one[1], rtol=0, atol=ATOL_EXACT)


def test_hint_and_root_broadcast_from_a_single_point():
    rng = np.random.default_rng(12)
    root, mid, tip, target, _ = random_limbs(rng, 8)
    root = root[0]
    mid, tip, target = (a.reshape(2, 4, 3) for a in (mid, tip, target))
    hint = np.array([0.0, 5.0, 1.0])
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint, hint_weight=np.full(4, 0.6))
    assert new_mid.shape == (2, 4, 3) and new_tip.shape == (2, 4, 3)
    for index in np.ndindex(2, 4):
        one = solve_two_bone(root, mid[index], tip[index], target[index], hint, 0.6)
        np.testing.assert_allclose(new_mid[index], one[0], rtol=0, atol=ATOL_EXACT)
        np.testing.assert_allclose(new_tip[index], one[1], rtol=0, atol=ATOL_EXACT)


def test_weights_alone_can_widen_the_batch():
    new_mid, new_tip = solve_two_bone(ROOT, MID, TIP, TARGET, position_weight=[0.0, 0.5, 1.0])
    assert new_mid.shape == (3, 3)
    np.testing.assert_allclose(new_tip, [TIP, (0.4, 0.1, 0.1), TARGET], rtol=0, atol=ATOL_EXACT)


def test_an_empty_batch_gives_empty_results():
    empty = np.zeros((0, 3))
    new_mid, new_tip = solve_two_bone(empty, empty, empty, empty, empty)
    assert new_mid.shape == (0, 3) and new_tip.shape == (0, 3)


# ---------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------

GOOD = dict(root=ROOT, mid=MID, tip=TIP, target=TARGET, hint=(0.2, 0.6, 1.0))


@pytest.mark.parametrize("name", ["root", "mid", "tip", "target", "hint"])
@pytest.mark.parametrize("bad", [(1.0, 2.0), np.zeros((4, 2)), 1.0])
def test_a_point_without_three_coordinates_is_rejected_by_name(name, bad):
    with pytest.raises(ValueError, match=rf"{name} must have shape \(\.\.\., 3\), got shape"):
        solve_two_bone(**{**GOOD, name: bad})


@pytest.mark.parametrize("name", ["mid", "tip", "target", "hint"])
def test_shapes_that_do_not_broadcast_are_rejected_by_name(name):
    args = {**GOOD, "root": np.zeros((4, 3)), name: np.zeros((5, 3))}
    with pytest.raises(ValueError, match=rf"{name} with shape \(5, 3\) does not broadcast"):
        solve_two_bone(**args)


def test_a_weight_array_that_does_not_broadcast_is_rejected_by_name():
    with pytest.raises(ValueError, match=r"hint_weight with shape \(3,\) does not broadcast"):
        solve_two_bone(np.zeros((4, 3)), MID, TIP, TARGET, hint_weight=np.ones(3))


@pytest.mark.parametrize("name", ["hint_weight", "position_weight"])
@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_a_weight_outside_zero_one_is_rejected_with_its_value(name, value):
    with pytest.raises(ValueError, match=rf"{name} must lie in \[0, 1\], got {value!r}"):
        solve_two_bone(**{**GOOD, name: value})


def test_a_bad_entry_in_a_weight_array_is_reported():
    with pytest.raises(ValueError, match=r"position_weight must lie in \[0, 1\], got 2\.0"):
        solve_two_bone(ROOT, MID, TIP, TARGET, position_weight=[0.5, 2.0, 1.0])


@pytest.mark.parametrize("name", ["root", "mid", "tip", "target", "hint"])
def test_a_non_finite_point_is_rejected_by_name_when_checking(name):
    with pytest.raises(ValueError, match=rf"{name} contains non-finite values"):
        solve_two_bone(**{**GOOD, name: (0.0, float("inf"), 0.0)})


def test_check_false_skips_the_weight_range_check():
    solve_two_bone(**GOOD, hint_weight=1.5, check=False)  # no exception


def test_chain_reach_rejects_bad_shapes_by_name():
    with pytest.raises(ValueError, match=r"mid must have shape"):
        chain_reach(ROOT, (1.0, 2.0), TIP)
    with pytest.raises(ValueError, match=r"tip with shape \(5, 3\) does not broadcast"):
        chain_reach(np.zeros((4, 3)), MID, np.zeros((5, 3)))


# ---------------------------------------------------------------------------
# Properties (hypothesis)
# ---------------------------------------------------------------------------

coordinate = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)
point = st.tuples(coordinate, coordinate, coordinate)
# Points on a coarse grid hit collinear, coincident and axis-aligned chains often.
grid = st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0])
grid_point = st.tuples(grid, grid, grid)
any_point = st.one_of(point, grid_point)
weight = st.one_of(st.sampled_from([0.0, 1.0]), st.floats(min_value=0.0, max_value=1.0))


def scale_of(*points):
    return 1.0 + max(float(np.max(np.abs(p))) for p in points)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(
    root=point,
    mid=point,
    tip=point,
    direction=point,
    fraction=st.floats(min_value=0.0, max_value=1.0),
    hint=st.one_of(st.none(), any_point),
    hint_weight=weight,
)
def test_reachable_target_is_hit(root, mid, tip, direction, fraction, hint, hint_weight):
    l1, l2 = bone_lengths(root, mid, tip)
    assume(l1 > 1e-3 and l2 > 1e-3)
    norm = np.linalg.norm(direction)
    assume(norm > 1e-3)
    dist = abs(l1 - l2) + fraction * (l1 + l2 - abs(l1 - l2))
    target = np.asarray(root) + np.asarray(direction) / norm * dist
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint, hint_weight)
    tol = ATOL_EXACT * scale_of(root, mid, tip, target)
    np.testing.assert_allclose(new_tip, target, rtol=0, atol=tol)
    got_l1, got_l2 = bone_lengths(root, new_mid, new_tip)
    assert abs(got_l1 - l1) <= tol and abs(got_l2 - l2) <= tol


@pytest.mark.slow
@settings(max_examples=400, deadline=None)
@given(
    root=any_point,
    mid=any_point,
    tip=any_point,
    target=any_point,
    hint=st.one_of(st.none(), any_point),
    hint_weight=weight,
    position_weight=weight,
)
def test_bone_lengths_are_kept_and_nothing_is_nan_for_any_input(
    root, mid, tip, target, hint, hint_weight, position_weight
):
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint, hint_weight, position_weight)
    assert np.all(np.isfinite(new_mid)) and np.all(np.isfinite(new_tip))
    l1, l2 = bone_lengths(root, mid, tip)
    got_l1, got_l2 = bone_lengths(root, new_mid, new_tip)
    tol = ATOL_EXACT * scale_of(root, mid, tip, target)
    assert abs(got_l1 - l1) <= tol
    assert abs(got_l2 - l2) <= tol


# A 1/16 lattice: exact coincidences and collinear chains are common, but no
# distance is a tiny non-zero number. (For, say, a target 1e-58 from the root
# the kernel still gets the 90° knee of a thin triangle while the twin's
# acos rounds the fold to 0, so the two are only compared on this lattice.)
lattice = st.integers(-64, 64).map(lambda i: i / 16.0)
lattice_point = st.tuples(lattice, lattice, lattice)
lattice_weight = st.one_of(st.sampled_from([0.0, 0.25, 0.5, 1.0]), st.floats(min_value=0.05, max_value=1.0))


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(
    root=lattice_point,
    mid=lattice_point,
    tip=lattice_point,
    target=lattice_point,
    hint=st.one_of(st.none(), lattice_point),
    hint_weight=lattice_weight,
    position_weight=lattice_weight,
)
def test_kernel_matches_scalar_twin_on_lattice_inputs_including_degenerate_ones(
    root, mid, tip, target, hint, hint_weight, position_weight
):
    got = solve_two_bone(root, mid, tip, target, hint, hint_weight, position_weight)
    want = solve_two_bone_scalar(root, mid, tip, target, hint, hint_weight, position_weight)
    # The twin's acos loses half the digits next to a straight or folded leg.
    tol = 1e3 * ATOL_EXACT * scale_of(root, mid, tip, target)
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=tol)
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=tol)


@pytest.mark.slow
@settings(max_examples=100, deadline=None)
@given(
    limbs=st.lists(
        st.tuples(any_point, any_point, any_point, any_point, any_point, weight), min_size=1, max_size=12
    ),
    batch_shape=st.sampled_from(["flat", "grid"]),
)
def test_a_batch_equals_its_limbs_solved_one_by_one(limbs, batch_shape):
    cols = [np.array([limb[i] for limb in limbs], dtype=float) for i in range(6)]
    n = len(limbs)
    shape = (n,) if batch_shape == "flat" or n % 2 else (2, n // 2)
    root, mid, tip, target, hint = (c.reshape(shape + (3,)) for c in cols[:5])
    hw = cols[5].reshape(shape)
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint, hw)
    assert new_mid.shape == shape + (3,)
    for index in np.ndindex(shape):
        one = solve_two_bone(root[index], mid[index], tip[index], target[index], hint[index], hw[index])
        np.testing.assert_allclose(new_mid[index], one[0], rtol=0, atol=ATOL_EXACT)
        np.testing.assert_allclose(new_tip[index], one[1], rtol=0, atol=ATOL_EXACT)


def test_an_upper_bone_vanishingly_short_beside_the_lower_gives_no_nan():
    # Found by hypothesis: l1 = 2.5e-148 m beside l2 = 1 m leaves both terms of the root angle
    # to rounding (both came out 0, and the knee NaN); the angle is then taken as 0.
    root, mid, tip = np.zeros(3), np.array([0.0, 0.0, 2.5003726631828444e-148]), np.array([0.0, 0.0, 1.0])
    new_mid, new_tip = solve_two_bone(root, mid, tip, np.zeros(3), None, 0.0, 1.0)
    assert np.all(np.isfinite(new_mid)) and np.all(np.isfinite(new_tip))
    assert np.linalg.norm(new_mid - root) == pytest.approx(2.5003726631828444e-148, rel=1e-12)
    assert np.linalg.norm(new_tip - new_mid) == pytest.approx(1.0, abs=1e-12)
