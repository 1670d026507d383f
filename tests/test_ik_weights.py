"""Property tests for the two-bone solver's hint and position weights (as Unity Animation Rigging defines them).

The reference vectors themselves (hint weight 1 and 0.5, position weight 0.5,
unreachable and straight chains, with and without hint) are in tests/test_ik.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ecs_loco.core.ik import _SIN2_PARALLEL, solve_two_bone

coord = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord, coord).map(np.array)
weight = st.floats(0.0, 1.0)

EXACT = 1e-9


def chain_ok(root, mid, tip):
    l1, l2 = np.linalg.norm(mid - root), np.linalg.norm(tip - mid)
    return l1 > 0.05 and l2 > 0.05


def not_straight(root, mid, tip):
    """Bent by more than the solver's parallel threshold (with room for rounding)."""
    a, b = mid - root, tip - mid
    sin2 = np.dot(np.cross(a, b), np.cross(a, b)) / (np.dot(a, a) * np.dot(b, b))
    return sin2 > 100.0 * _SIN2_PARALLEL


def swing_angle(root, tip, knee_a, knee_b):
    """Angle (radians) between two knees seen along root→tip."""
    n = (tip - root) / np.linalg.norm(tip - root)
    a = knee_a - root - n * np.dot(knee_a - root, n)
    b = knee_b - root - n * np.dot(knee_b - root, n)
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)))


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(root=point, mid=point, tip=point, target=point, hint=point, hw=weight)
def test_position_weight_zero_leaves_the_chain_where_it_is(root, mid, tip, target, hint, hw):
    # Known corners, left out: a chain folded shut with its tip on its root (nothing to aim
    # along, no bend plane) has its knee turned onto the fallback bend axis; and a chain bent
    # by less than the solver's parallel threshold (sin² below _SIN2_PARALLEL, 1e-5 rad) counts
    # as straight, so its knee is put on the root-tip line (hypothesis found one bent 8e-9 rad,
    # knee moved 8e-9 m).
    assume(chain_ok(root, mid, tip) and np.linalg.norm(tip - root) > 1e-6)
    assume(not_straight(root, mid, tip))
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, None, position_weight=0.0)
    np.testing.assert_allclose(new_tip, tip, atol=EXACT)
    np.testing.assert_allclose(new_mid, mid, atol=EXACT)
    # With a hint the tip still stays; the knee may only swing about root→tip.
    h_mid, h_tip = solve_two_bone(root, mid, tip, target, hint, hint_weight=hw, position_weight=0.0)
    np.testing.assert_allclose(h_tip, tip, atol=EXACT)
    assert abs(np.linalg.norm(h_mid - root) - np.linalg.norm(mid - root)) < EXACT


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(root=point, mid=point, tip=point, target=point, hint=point, pw=weight, hw=weight)
def test_position_weight_aims_at_the_point_that_far_from_the_tip_to_the_target(root, mid, tip, target, hint, pw, hw):
    assume(chain_ok(root, mid, tip))
    aim = tip + pw * (target - tip)
    # A point on the root gives no direction to aim along; rounding in the lerp then decides.
    assume(np.linalg.norm(aim - root) > 1e-6 and np.linalg.norm(target - root) > 1e-6)
    got = solve_two_bone(root, mid, tip, target, hint, hint_weight=hw, position_weight=pw)
    want = solve_two_bone(root, mid, tip, aim, hint, hint_weight=hw)
    np.testing.assert_allclose(got[0], want[0], atol=1e-7)
    np.testing.assert_allclose(got[1], want[1], atol=1e-7)
    l1, l2 = np.linalg.norm(mid - root), np.linalg.norm(tip - mid)
    d = np.linalg.norm(aim - root)
    if abs(l1 - l2) + 1e-6 < d < l1 + l2 - 1e-6:
        np.testing.assert_allclose(got[1], aim, atol=1e-7)


@settings(max_examples=150, deadline=None)
@given(root=point, mid=point, tip=point, target=point, hint=point, pw=weight)
def test_hint_weight_zero_is_exactly_no_hint(root, mid, tip, target, hint, pw):
    assume(chain_ok(root, mid, tip))
    with_zero = solve_two_bone(root, mid, tip, target, hint, hint_weight=0.0, position_weight=pw)
    without = solve_two_bone(root, mid, tip, target, None, position_weight=pw)
    np.testing.assert_array_equal(with_zero[0], without[0])
    np.testing.assert_array_equal(with_zero[1], without[1])


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(root=point, mid=point, tip=point, target=point, hint=point, weights=st.lists(weight, min_size=2, max_size=6))
def test_the_hint_swing_shrinks_steadily_as_the_hint_weight_falls(root, mid, tip, target, hint, weights):
    # Folded-shut and collinear chains are the degenerate cases of tests/test_ik.py.
    assume(chain_ok(root, mid, tip) and np.linalg.norm(tip - root) > 0.05)
    base_mid, base_tip = solve_two_bone(root, mid, tip, target, None)
    assume(np.linalg.norm(base_tip - root) > 0.05)
    ws = np.sort(np.asarray(weights + [0.0, 1.0]))
    mids, tips = solve_two_bone(root, mid, tip, target, hint, hint_weight=ws)
    np.testing.assert_allclose(tips, np.broadcast_to(base_tip, tips.shape), atol=EXACT)
    swings = np.array([swing_angle(root, base_tip, base_mid, m) for m in mids])
    assert swings[0] == 0.0 or swings[0] < 1e-7
    assert np.all(np.diff(swings) >= -1e-7)  # rounding in the projections


@settings(max_examples=150, deadline=None)
@given(root=point, mid=point, tip=point, target=point, hint=point, pw=weight, hw=weight)
def test_bone_lengths_are_kept_for_any_weights(root, mid, tip, target, hint, pw, hw):
    assume(chain_ok(root, mid, tip))
    new_mid, new_tip = solve_two_bone(root, mid, tip, target, hint, hint_weight=hw, position_weight=pw)
    assert abs(np.linalg.norm(new_mid - root) - np.linalg.norm(mid - root)) < EXACT
    assert abs(np.linalg.norm(new_tip - new_mid) - np.linalg.norm(tip - mid)) < EXACT


@settings(max_examples=150, deadline=None)
@given(
    root=point, mid=point, tip=point, direction=point, fraction=st.floats(0.02, 0.98), hint=point, hw=weight
)
def test_a_reachable_target_is_reached_at_full_position_weight_whatever_the_hint_weight(
    root, mid, tip, direction, fraction, hint, hw
):
    assume(chain_ok(root, mid, tip))
    assume(np.linalg.norm(direction) > 0.1)
    l1, l2 = np.linalg.norm(mid - root), np.linalg.norm(tip - mid)
    lo, hi = abs(l1 - l2), l1 + l2
    target = root + direction / np.linalg.norm(direction) * (lo + fraction * (hi - lo))
    _, new_tip = solve_two_bone(root, mid, tip, target, hint, hint_weight=hw, position_weight=1.0)
    np.testing.assert_allclose(new_tip, target, atol=1e-7)
