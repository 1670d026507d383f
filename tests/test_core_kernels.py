"""Tests of the small numpy kernels in ecs_loco.core.

Each batched kernel is checked against a slow scalar twin written here in
plain Python (``math`` per element) on seeded random inputs of a couple of
batch shapes, plus the conventions and laws it promises.

Modules: arc, reach, frames, gait, arclimit, footing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ATOL_EXACT, ATOL_SOLVER
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ecs_loco.core.arc import UP, arc_height, arc_point
from ecs_loco.core.arclimit import blocked_arcs, direction_blocked, nearest_blocked_angle, sample_angles
from ecs_loco.core.footing import MAX_FOOTHOLD_SLOPE_DEG, foothold
from ecs_loco.core.frames import body_rotation, heading_vector, rotate, to_body_yaw, wrap_angle, yaw_rotation
from ecs_loco.core.gait import (contact_point, contact_weight, fit_plane, pair_tilt, plane_tilt, starting_displacement,
                               weighted_mean_by_group)
from ecs_loco.core.reach import max_fraction_within
from ecs_loco.core.terrain import Terrain

#: Batch shapes every twin comparison runs on.
BATCH_SHAPES = [(7,), (3, 5)]
#: Distances in metres for inputs of a few metres (round-off only).
ATOL_METRES = 1e-9
#: Angular margin (radians) that keeps random test angles off arc boundaries.
ANGLE_MARGIN = 1e-6

TWO_PI = 2.0 * math.pi

finite = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False, allow_infinity=False)
angles = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite)


def _random_points(rng, shape, scale=5.0):
    return rng.uniform(-scale, scale, shape + (3,))


def _for_each(shape):
    """Every index of a batch shape, in order."""
    return list(np.ndindex(*shape))


# ==========================================================================
# arc.py
# ==========================================================================


def arc_height_scalar(s, h):
    s = min(1.0, max(0.0, s))
    return 4.0 * h * s * (1.0 - s)


def arc_point_scalar(lift_off, destination, s, h, up=(0.0, 1.0, 0.0)):
    if s >= 1.0:
        return list(destination)
    sc = min(1.0, max(0.0, s))
    lift = arc_height_scalar(s, h)
    return [lift_off[k] + (destination[k] - lift_off[k]) * sc + up[k] * lift for k in range(3)]


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_arc_height_matches_its_scalar_twin_on_random_progress_including_out_of_range(shape):
    rng = np.random.default_rng(11)
    s = rng.uniform(-0.5, 1.5, shape)
    h = rng.uniform(0.0, 0.6, shape)
    got = arc_height(s, h)
    assert got.shape == shape
    for idx in _for_each(shape):
        assert got[idx] == pytest.approx(arc_height_scalar(float(s[idx]), float(h[idx])), abs=ATOL_EXACT)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_arc_point_matches_its_scalar_twin_on_random_steps_with_a_tilted_up_vector(shape):
    rng = np.random.default_rng(12)
    a = _random_points(rng, shape)
    b = _random_points(rng, shape)
    s = rng.uniform(-0.5, 1.5, shape)
    h = rng.uniform(0.0, 0.6, shape)
    up = np.array([0.3, 0.9, -0.1])
    up /= np.linalg.norm(up)
    got = arc_point(a, b, s, h, up)
    assert got.shape == shape + (3,)
    for idx in _for_each(shape):
        want = arc_point_scalar(a[idx].tolist(), b[idx].tolist(), float(s[idx]), float(h[idx]), up.tolist())
        np.testing.assert_allclose(got[idx], want, rtol=0, atol=ATOL_METRES)


def test_the_foot_lands_exactly_on_the_destination_bit_for_bit_whenever_progress_reaches_one():
    rng = np.random.default_rng(13)
    a = rng.uniform(-1e3, 1e3, (40, 3))
    b = rng.uniform(-1e3, 1e3, (40, 3)) + rng.uniform(0, 1e-7, (40, 3))
    s = np.concatenate([np.ones(10), 1.0 + rng.uniform(0, 1e-12, 10), rng.uniform(1.0, 50.0, 20)])
    h = rng.uniform(0.0, 2.0, 40)
    got = arc_point(a, b, s, h)
    assert np.array_equal(got, b)


def test_progress_just_below_one_is_not_snapped_to_the_destination():
    a = np.array([[0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0, 0.0]])
    s = np.array([0.999])
    got = arc_point(a, b, s, np.array([0.25]))
    assert got[0, 0] == pytest.approx(0.999, abs=ATOL_EXACT)
    assert got[0, 1] == pytest.approx(4 * 0.25 * 0.999 * 0.001, abs=ATOL_EXACT)


def test_the_lift_peaks_at_exactly_h_at_mid_step_and_the_tip_is_above_the_midpoint():
    h = np.array([0.0, 0.1, 0.35, 2.0])
    assert np.array_equal(arc_height(np.full(4, 0.5), h), h)
    a = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [-4.0, 0.5, 2.0], [0.0, -1.0, 0.0]])
    b = np.array([[1.0, 0.0, 1.0], [3.0, 2.0, 1.0], [-2.0, 1.5, 0.0], [0.0, -1.0, 4.0]])
    got = arc_point(a, b, np.full(4, 0.5), h)
    np.testing.assert_allclose(got, 0.5 * (a + b) + UP * h[:, None], rtol=0, atol=ATOL_EXACT)


def test_the_lift_is_largest_at_mid_step_among_a_fine_sweep_of_progress():
    s = np.linspace(0.0, 1.0, 1001)
    lift = arc_height(s, 0.3)
    assert int(np.argmax(lift)) == 500
    assert np.all(lift <= 0.3 + ATOL_EXACT)


def test_there_is_no_lift_at_either_end_of_the_step():
    h = np.array([0.2, 1.0])
    assert np.array_equal(arc_height(np.zeros(2), h), np.zeros(2))
    assert np.array_equal(arc_height(np.ones(2), h), np.zeros(2))
    a = np.array([[1.0, 2.0, 3.0], [-1.0, 0.0, 5.0]])
    b = np.array([[2.0, 2.0, 3.0], [0.0, 1.0, 6.0]])
    assert np.array_equal(arc_point(a, b, np.zeros(2), h), a)


def test_progress_outside_zero_to_one_is_clipped_so_the_tip_never_leaves_the_segment_ends():
    s = np.array([-3.0, -1e-9, 1.0 + 1e-9, 7.0])
    assert np.array_equal(arc_height(s, np.full(4, 0.5)), np.zeros(4))
    a = np.array([[0.0, 0.0, 0.0]] * 2)
    b = np.array([[2.0, 0.0, 0.0]] * 2)
    got = arc_point(a, b, np.array([-0.5, -10.0]), np.array([1.0, 1.0]))
    assert np.array_equal(got, a)


@given(st.floats(0.0, 1.0), st.floats(0.0, 5.0))
def test_the_lift_is_symmetric_about_mid_step_and_never_above_h(s, h):
    up = float(arc_height(s, h))
    down = float(arc_height(1.0 - s, h))
    assert up == pytest.approx(down, abs=ATOL_EXACT * max(1.0, h))
    assert 0.0 <= up <= h + ATOL_EXACT * max(1.0, h)


@given(vec3, vec3, st.floats(0.0, 1.0), st.floats(0.0, 3.0))
def test_the_arc_only_adds_lift_along_up_to_the_straight_interpolation(a, b, s, h):
    a, b = np.array(a), np.array(b)
    p = arc_point(a, b, s, h)
    straight = a + (b - a) * s if s < 1.0 else b
    # x and z are exactly the straight path; y is the straight path plus the lift.
    np.testing.assert_allclose(p[[0, 2]], straight[[0, 2]], rtol=0, atol=ATOL_METRES)
    assert p[1] - straight[1] == pytest.approx(4.0 * h * s * (1.0 - s), abs=ATOL_METRES)


# ==========================================================================
# reach.py
# ==========================================================================


def max_fraction_scalar(h0, h1, p, radius):
    e = [h0[k] - p[k] for k in range(3)]
    f = [h1[k] - h0[k] for k in range(3)]
    a = sum(x * x for x in f)
    b = 2.0 * sum(e[k] * f[k] for k in range(3))
    c = sum(x * x for x in e) - radius * radius
    if c > 0.0:  # starts outside: only moving inward is allowed
        return 1.0 if b < 0.0 else 0.0
    end = sum((e[k] + f[k]) ** 2 for k in range(3)) - radius * radius
    if end <= 0.0:
        return 1.0
    # a > 0 here. c <= 0, so the roots have opposite signs: take the larger,
    # with the cancellation-free form of the quadratic formula.
    disc = max(b * b - 4.0 * a * c, 0.0)
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    if q == 0.0:
        return 0.0
    t = max(q / a, c / q)
    return min(1.0, max(0.0, t))


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_max_fraction_within_matches_its_scalar_twin_on_random_hip_moves(shape):
    rng = np.random.default_rng(21)
    p = _random_points(rng, shape, 1.0)
    h0 = p + rng.uniform(-1.3, 1.3, shape + (3,))
    h1 = h0 + rng.uniform(-1.5, 1.5, shape + (3,))
    radius = rng.uniform(0.6, 1.4, shape)
    got = max_fraction_within(h0, h1, p, radius)
    assert got.shape == shape
    starts_inside = 0
    for idx in _for_each(shape):
        want = max_fraction_scalar(h0[idx].tolist(), h1[idx].tolist(), p[idx].tolist(), float(radius[idx]))
        assert got[idx] == pytest.approx(want, abs=ATOL_SOLVER)
        starts_inside += np.linalg.norm(h0[idx] - p[idx]) <= radius[idx]
    assert 0 < starts_inside < got.size  # both branches were exercised


def test_a_hip_leaving_the_ball_stops_exactly_on_its_surface():
    # From the centre, moving 2 along +x with radius 1: exit at t = 0.5.
    t = max_fraction_within(np.zeros((1, 3)), np.array([[2.0, 0.0, 0.0]]), np.zeros((1, 3)), np.array([1.0]))
    assert t[0] == pytest.approx(0.5, abs=ATOL_SOLVER)


def test_a_move_that_stays_inside_the_ball_is_allowed_entirely():
    h0 = np.array([[0.2, 0.0, 0.0], [0.0, 0.0, 0.0]])
    h1 = np.array([[-0.5, 0.3, 0.1], [0.0, 0.0, 0.0]])
    assert np.array_equal(max_fraction_within(h0, h1, np.zeros((2, 3)), np.ones(2)), np.ones(2))


def test_a_move_that_passes_through_the_ball_is_allowed_once_it_ends_inside():
    # Starts on the surface, crosses the interior and ends inside.
    t = max_fraction_within(np.array([1.0, 0.0, 0.0]), np.array([-0.5, 0.0, 0.0]), np.zeros(3), 1.0)
    assert float(t) == 1.0


def test_a_hip_starting_outside_may_move_only_if_the_move_brings_it_closer():
    p = np.zeros((3, 3))
    h0 = np.array([[2.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    h1 = np.array([[1.9, 0.0, 0.0], [2.5, 0.0, 0.0], [2.0, 0.0, 0.3]])  # closer, farther, tangent-ish away
    got = max_fraction_within(h0, h1, p, np.ones(3))
    assert got.tolist() == [1.0, 0.0, 0.0]


def test_a_hip_on_the_surface_moving_outward_may_not_move_at_all():
    t = max_fraction_within(np.array([1.0, 0.0, 0.0]), np.array([1.5, 0.0, 0.0]), np.zeros(3), 1.0)
    assert float(t) == pytest.approx(0.0, abs=ATOL_SOLVER)


def test_a_hip_that_does_not_move_is_always_fine_inside_the_ball():
    t = max_fraction_within(np.array([0.3, 0.2, 0.1]), np.array([0.3, 0.2, 0.1]), np.zeros(3), 1.0)
    assert float(t) == 1.0


@settings(max_examples=200)
@given(vec3, vec3, vec3, st.floats(0.1, 30.0))
def test_the_fraction_is_the_largest_that_keeps_the_hip_within_reach(h0, h1, p, radius):
    h0, h1, p = np.array(h0), np.array(h1), np.array(p)
    t = float(max_fraction_within(h0, h1, p, radius))
    assert 0.0 <= t <= 1.0
    scale = max(1.0, radius, float(np.abs(h0 - p).max()), float(np.abs(h1 - h0).max()))
    tol = ATOL_SOLVER * scale
    d0 = float(np.linalg.norm(h0 - p))
    assume(abs(d0 - radius) > tol)  # stay off the exact boundary
    if d0 > radius:
        assert t in (0.0, 1.0)
        return
    dist = float(np.linalg.norm(h0 + t * (h1 - h0) - p))
    assert dist <= radius + tol
    if t < 1.0:
        assert dist == pytest.approx(radius, abs=tol)


# ==========================================================================
# frames.py
# ==========================================================================


def _matmul3(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def body_rotation_scalar(yaw, pitch, roll):
    return _matmul3(_matmul3(_ry(yaw), _rx(-pitch)), _rz(roll))


def matvec_scalar(R, v):
    return [sum(R[i][k] * v[k] for k in range(3)) for i in range(3)]


def wrap_angle_scalar(a):
    r = math.fmod(a + math.pi, TWO_PI)
    if r < 0.0:
        r += TWO_PI
    return r - math.pi


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_body_rotation_matches_the_product_of_elementary_rotations(shape):
    rng = np.random.default_rng(31)
    yaw, pitch, roll = (rng.uniform(-4.0, 4.0, shape) for _ in range(3))
    got = body_rotation(yaw, pitch, roll)
    assert got.shape == shape + (3, 3)
    for idx in _for_each(shape):
        want = body_rotation_scalar(float(yaw[idx]), float(pitch[idx]), float(roll[idx]))
        np.testing.assert_allclose(got[idx], want, rtol=0, atol=ATOL_EXACT)


def test_body_rotation_broadcasts_its_three_angles_against_each_other():
    yaw = np.array([[0.1], [0.7]])
    pitch = np.array([0.2, -0.3, 0.4])
    got = body_rotation(yaw, pitch, 0.5)
    assert got.shape == (2, 3, 3, 3)
    np.testing.assert_allclose(got[1, 2], body_rotation_scalar(0.7, 0.4, 0.5), rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_body_rotations_are_orthonormal_with_determinant_plus_one(shape):
    rng = np.random.default_rng(32)
    R = body_rotation(*(rng.uniform(-10.0, 10.0, shape) for _ in range(3)))
    eye = np.broadcast_to(np.eye(3), R.shape)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), eye, rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(np.linalg.det(R), np.ones(shape), rtol=0, atol=ATOL_EXACT)


def test_a_yaw_of_ninety_degrees_turns_forward_into_the_creatures_left():
    R = yaw_rotation(math.pi / 2)
    np.testing.assert_allclose(R @ [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(R @ [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], rtol=0, atol=ATOL_EXACT)


def test_yaw_rotation_is_body_rotation_without_pitch_or_roll():
    yaw = np.random.default_rng(33).uniform(-7, 7, (4, 2))
    np.testing.assert_array_equal(yaw_rotation(yaw), body_rotation(yaw, 0.0, 0.0))
    for idx in _for_each(yaw.shape):
        np.testing.assert_allclose(yaw_rotation(yaw)[idx], _ry(float(yaw[idx])), rtol=0, atol=ATOL_EXACT)


def test_positive_pitch_raises_the_nose_whatever_the_heading():
    for yaw in (0.0, 1.0, -2.5):
        for pitch in (0.1, 0.6, 1.2):
            nose = body_rotation(yaw, pitch, 0.0) @ [0.0, 0.0, 1.0]
            assert nose[1] == pytest.approx(math.sin(pitch), abs=ATOL_EXACT)
            # Pitching keeps the heading: the nose's ground projection is along heading_vector.
            np.testing.assert_allclose(
                nose[[0, 2]], math.cos(pitch) * heading_vector(yaw)[[0, 2]], rtol=0, atol=ATOL_EXACT
            )


def test_positive_roll_lowers_the_right_side_which_is_minus_x():
    for roll in (0.1, 0.5, 1.0):
        R = body_rotation(0.7, 0.0, roll)
        right = R @ [-1.0, 0.0, 0.0]
        left = R @ [1.0, 0.0, 0.0]
        assert right[1] == pytest.approx(-math.sin(roll), abs=ATOL_EXACT)
        assert left[1] == pytest.approx(math.sin(roll), abs=ATOL_EXACT)
        # Roll leaves the nose where it was.
        np.testing.assert_allclose(R @ [0.0, 0.0, 1.0], heading_vector(0.7), rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_heading_vector_matches_sin_zero_cos_and_the_rotated_forward_axis(shape):
    yaw = np.random.default_rng(34).uniform(-7, 7, shape)
    got = heading_vector(yaw)
    assert got.shape == shape + (3,)
    forward = rotate(yaw_rotation(yaw), np.broadcast_to([0.0, 0.0, 1.0], shape + (3,)))
    np.testing.assert_allclose(got, forward, rtol=0, atol=ATOL_EXACT)
    for idx in _for_each(shape):
        y = float(yaw[idx])
        np.testing.assert_allclose(got[idx], [math.sin(y), 0.0, math.cos(y)], rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_rotate_matches_a_plain_matrix_vector_product(shape):
    rng = np.random.default_rng(35)
    R = rng.normal(size=shape + (3, 3))
    v = rng.normal(size=shape + (3,))
    got = rotate(R, v)
    assert got.shape == shape + (3,)
    for idx in _for_each(shape):
        np.testing.assert_allclose(got[idx], matvec_scalar(R[idx].tolist(), v[idx].tolist()), rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_to_body_yaw_matches_the_transposed_yaw_rotation_per_element(shape):
    rng = np.random.default_rng(36)
    yaw = rng.uniform(-7, 7, shape)
    v = _random_points(rng, shape)
    got = to_body_yaw(yaw, v)
    assert got.shape == shape + (3,)
    for idx in _for_each(shape):
        Rt = [list(row) for row in zip(*_ry(float(yaw[idx])))]
        np.testing.assert_allclose(got[idx], matvec_scalar(Rt, v[idx].tolist()), rtol=0, atol=ATOL_METRES)


@given(angles, vec3)
def test_to_body_yaw_undoes_the_yaw_rotation(yaw, v):
    v = np.array(v)
    np.testing.assert_allclose(to_body_yaw(yaw, rotate(yaw_rotation(yaw), v)), v, rtol=0, atol=ATOL_METRES)
    np.testing.assert_allclose(rotate(yaw_rotation(yaw), to_body_yaw(yaw, v)), v, rtol=0, atol=ATOL_METRES)


def test_the_heading_expressed_in_the_body_frame_is_forward():
    yaw = np.linspace(-6, 6, 13)
    np.testing.assert_allclose(
        to_body_yaw(yaw, heading_vector(yaw)), np.broadcast_to([0.0, 0.0, 1.0], (13, 3)), rtol=0, atol=ATOL_EXACT
    )


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_wrap_angle_matches_its_scalar_twin_and_lands_in_minus_pi_to_pi(shape):
    a = np.random.default_rng(37).uniform(-100.0, 100.0, shape)
    got = wrap_angle(a)
    assert got.shape == shape
    assert np.all(got >= -math.pi) and np.all(got < math.pi)
    for idx in _for_each(shape):
        assert got[idx] == pytest.approx(wrap_angle_scalar(float(a[idx])), abs=ATOL_EXACT * 100)


def test_wrap_angle_maps_plus_pi_to_minus_pi_and_keeps_minus_pi():
    assert float(wrap_angle(math.pi)) == -math.pi
    assert float(wrap_angle(-math.pi)) == -math.pi
    assert float(wrap_angle(3 * math.pi)) == pytest.approx(-math.pi, abs=ATOL_EXACT)
    assert float(wrap_angle(0.0)) == 0.0
    assert float(wrap_angle(TWO_PI + 0.25)) == pytest.approx(0.25, abs=ATOL_EXACT)


def test_wrap_angle_never_returns_plus_pi_even_just_below_minus_pi():
    a = np.nextafter(-math.pi, -math.inf)
    assert float(wrap_angle(a)) < math.pi


@given(st.floats(-1e4, 1e4))
def test_wrap_angle_is_congruent_to_its_input_and_idempotent(a):
    w = float(wrap_angle(a))
    assert -math.pi <= w <= math.pi
    k = (a - w) / TWO_PI
    assert k == pytest.approx(round(k), abs=1e-9)
    if -math.pi <= a < math.pi - 1e-9:
        assert w == pytest.approx(a, abs=ATOL_EXACT)


# ==========================================================================
# gait.py
# ==========================================================================


def starting_displacement_scalar(n, step):
    """Signs by position in the repeating block of four (− + + −)."""
    out = []
    for i in range(n):
        sign = 1.0 if i % 4 in (1, 2) else -1.0
        out.append(sign * (step / (2.0 * n) + step / (4.0 * n) * i))
    return out


def pair_tilt_scalar(a, b, yaw, axis, threshold):
    dx, dy, dz = (a[k] - b[k] for k in range(3))
    c, s = math.cos(yaw), math.sin(yaw)
    left = c * dx - s * dz
    forward = s * dx + c * dz
    along = forward if axis == "pitch" else left
    spread = abs(along)
    if abs(dy) < threshold:
        return 0.0, spread
    return math.atan(dy / along), spread  # along != 0 for random inputs


def weighted_sums_scalar(values, weights, group, n_groups):
    d = len(values[0])
    sums = [[0.0] * d for _ in range(n_groups)]
    total = [0.0] * n_groups
    for v, w, g in zip(values, weights, group):
        total[g] += w
        for k in range(d):
            sums[g][k] += w * v[k]
    return sums, total


def test_starting_displacement_of_four_limbs_is_the_thesis_appendix_ii_table():
    assert starting_displacement(4, 1.0).tolist() == [-0.125, 0.1875, 0.25, -0.3125]


def test_starting_displacement_of_eight_limbs_has_signs_minus_plus_plus_minus_twice():
    signs = np.sign(starting_displacement(8, 0.7)).tolist()
    assert signs == [-1, 1, 1, -1, -1, 1, 1, -1]


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6, 8, 11, 16])
@pytest.mark.parametrize("step", [0.4, 1.0, 2.5])
def test_starting_displacement_matches_its_scalar_twin(n, step):
    got = starting_displacement(n, step)
    assert got.shape == (n,)
    np.testing.assert_allclose(got, starting_displacement_scalar(n, step), rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("n", [2, 4, 6, 8, 10, 12, 20])
def test_the_two_limbs_of_every_left_right_pair_start_moving_opposite_ways(n):
    d = starting_displacement(n, 1.3)
    assert np.all(d[0::2] * d[1::2] < 0.0)


@pytest.mark.parametrize("n", [3, 6, 8])
def test_starting_displacement_magnitudes_grow_by_a_quarter_step_over_n(n):
    step = 0.9
    mag = np.abs(starting_displacement(n, step))
    np.testing.assert_allclose(mag, step / (2 * n) + step / (4 * n) * np.arange(n), rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(np.diff(mag), step / (4 * n), rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_pair_tilt_matches_its_scalar_twin(shape, axis):
    rng = np.random.default_rng(41)
    a = _random_points(rng, shape, 2.0)
    b = _random_points(rng, shape, 2.0)
    yaw = rng.uniform(-4, 4, shape)
    threshold = rng.uniform(0.0, 1.0, shape)
    angle, spread = pair_tilt(a, b, yaw, axis, threshold)
    assert angle.shape == shape and spread.shape == shape
    levelled = 0
    for idx in _for_each(shape):
        want_angle, want_spread = pair_tilt_scalar(
            a[idx].tolist(), b[idx].tolist(), float(yaw[idx]), axis, float(threshold[idx])
        )
        assert angle[idx] == pytest.approx(want_angle, abs=ATOL_EXACT)
        assert spread[idx] == pytest.approx(want_spread, abs=ATOL_EXACT)
        levelled += want_angle == 0.0
    assert 0 < levelled < angle.size  # the threshold branch and the slope branch both ran


@settings(max_examples=200)
@given(vec3, vec3, angles, st.sampled_from(["pitch", "roll"]), st.floats(0.0, 2.0))
def test_the_order_of_the_two_tips_does_not_matter(a, b, yaw, axis, threshold):
    a, b = np.array(a), np.array(b)
    ab, spread_ab = pair_tilt(a, b, yaw, axis, threshold)
    assume(float(spread_ab) > 1e-9)  # a pair with no spread says nothing about the axis
    ba, spread_ba = pair_tilt(b, a, yaw, axis, threshold)
    assert float(ab) == pytest.approx(float(ba), abs=ATOL_EXACT)
    assert float(spread_ab) == pytest.approx(float(spread_ba), abs=ATOL_EXACT)


def test_the_order_of_the_two_tips_does_not_matter_even_with_no_spread_along_the_axis():
    a = np.array([0.0, 1.0, 0.0])
    b = np.array([0.0, 0.0, 0.0])
    ab, _ = pair_tilt(a, b, 0.0, "pitch", 0.01)
    ba, _ = pair_tilt(b, a, 0.0, "pitch", 0.01)
    assert float(ab) == float(ba)


def test_height_differences_below_the_threshold_count_as_level():
    a = np.array([[0.0, 0.009, 1.0], [0.0, -0.009, 1.0], [0.0, 0.011, 1.0]])
    b = np.zeros((3, 3))
    angle, spread = pair_tilt(a, b, 0.0, "pitch", 0.01)
    assert angle[0] == 0.0 and angle[1] == 0.0
    assert angle[2] == pytest.approx(math.atan(0.011), abs=ATOL_EXACT)
    np.testing.assert_allclose(spread, [1.0, 1.0, 1.0], rtol=0, atol=ATOL_EXACT)


def test_a_height_difference_equal_to_the_threshold_is_not_level():
    a = np.array([0.0, 0.5, 1.0])
    angle, _ = pair_tilt(a, np.zeros(3), 0.0, "pitch", 0.5)
    assert float(angle) == pytest.approx(math.atan(0.5), abs=ATOL_EXACT)


def test_the_threshold_broadcasts_per_pair():
    a = np.array([[0.0, 0.5, 1.0], [0.0, 0.5, 1.0]])
    angle, _ = pair_tilt(a, np.zeros((2, 3)), 0.0, "pitch", np.array([0.6, 0.4]))
    assert angle[0] == 0.0
    assert angle[1] == pytest.approx(math.atan(0.5), abs=ATOL_EXACT)


def test_pitch_is_positive_nose_up_when_the_front_tip_is_higher():
    front = np.array([0.0, 0.3, 1.0])
    back = np.array([0.0, 0.0, -1.0])
    angle, spread = pair_tilt(front, back, 0.0, "pitch", 0.0)
    assert float(angle) == pytest.approx(math.atan2(0.3, 2.0), abs=ATOL_EXACT)
    assert float(spread) == pytest.approx(2.0, abs=ATOL_EXACT)
    lower_front = np.array([0.0, -0.3, 1.0])
    assert float(pair_tilt(lower_front, back, 0.0, "pitch", 0.0)[0]) < 0.0


def test_roll_is_positive_when_the_left_plus_x_tip_is_higher():
    left = np.array([1.0, 0.2, 0.0])
    right = np.array([-1.0, 0.0, 0.0])
    angle, spread = pair_tilt(left, right, 0.0, "roll", 0.0)
    assert float(angle) == pytest.approx(math.atan2(0.2, 2.0), abs=ATOL_EXACT)
    assert float(spread) == pytest.approx(2.0, abs=ATOL_EXACT)
    # With the right tip higher the right side is up: negative roll.
    assert float(pair_tilt(left - [0, 0.4, 0], right, 0.0, "roll", 0.0)[0]) < 0.0
    # Turned to face +X, the creature's left is world -Z.
    left_turned = np.array([0.0, 0.2, -1.0])
    right_turned = np.array([0.0, 0.0, 1.0])
    turned = float(pair_tilt(left_turned, right_turned, math.pi / 2, "roll", 0.0)[0])
    assert turned == pytest.approx(math.atan2(0.2, 2.0), abs=ATOL_EXACT)


@given(
    st.floats(-1.2, 1.2),
    st.floats(-1.2, 1.2),
    angles,
    st.floats(0.2, 3.0),
)
def test_tips_placed_by_a_body_rotation_report_back_its_pitch_and_roll(pitch, roll, yaw, half):
    R_pitch = body_rotation(yaw, pitch, 0.0)
    front = R_pitch @ [0.0, 0.0, half]
    back = R_pitch @ [0.0, 0.0, -half]
    assert float(pair_tilt(front, back, yaw, "pitch", 0.0)[0]) == pytest.approx(pitch, abs=ATOL_EXACT * 10)
    R_roll = body_rotation(yaw, 0.0, roll)
    left = R_roll @ [half, 0.0, 0.0]
    right = R_roll @ [-half, 0.0, 0.0]
    assert float(pair_tilt(left, right, yaw, "roll", 0.0)[0]) == pytest.approx(roll, abs=ATOL_EXACT * 10)


@settings(max_examples=200)
@given(vec3, vec3, angles, angles, st.sampled_from(["pitch", "roll"]))
def test_turning_both_tips_and_the_heading_together_leaves_the_tilt_unchanged(a, b, yaw, turn, axis):
    a, b = np.array(a), np.array(b)
    angle, spread = pair_tilt(a, b, yaw, axis, 0.0)
    assume(float(spread) > 1e-6)
    Rt = yaw_rotation(turn)
    turned, turned_spread = pair_tilt(Rt @ a, Rt @ b, yaw + turn, axis, 0.0)
    scale = max(1.0, float(np.abs(a - b).max()))
    tol = ATOL_EXACT * 100 * scale / float(spread)
    assert float(turned) == pytest.approx(float(angle), abs=tol)
    assert float(turned_spread) == pytest.approx(float(spread), abs=ATOL_EXACT * 100 * scale)


def test_pair_tilt_rejects_an_unknown_axis():
    with pytest.raises(ValueError, match="axis"):
        pair_tilt(np.zeros(3), np.ones(3), 0.0, "yaw", 0.0)


def fit_plane_scalar(points, weights, groups, centre, min_spread):
    """One group at a time: the weighted normal equations about the centre, solved by Cramer's rule."""
    out, ok = [], []
    for g, (cx, _cy, cz) in enumerate(centre):
        rows = [(p[0] - cx, p[2] - cz, p[1], w) for p, w, k in zip(points, weights, groups) if k == g]
        sw = sum(w for *_, w in rows)
        if sw <= 0.0:
            out.append([0.0, 0.0, 0.0])
            ok.append(False)
            continue
        mean = [sum(r[i] * r[3] for r in rows) / sw for i in range(3)]
        cov = [[sum((r[i] - mean[i]) * (r[j] - mean[j]) * r[3] for r in rows) / sw for j in range(3)] for i in range(3)]
        sxx, szz, sxz, sxy, szy = cov[0][0], cov[1][1], cov[0][1], cov[0][2], cov[1][2]
        det = sxx * szz - sxz * sxz
        half = 0.5 * (sxx + szz)
        narrow = half - math.sqrt(max(half * half - det, 0.0))
        if det <= 0.0 or narrow < min_spread[g] ** 2:
            out.append([0.0, 0.0, 0.0])
            ok.append(False)
            continue
        a = (sxy * szz - szy * sxz) / det
        b = (szy * sxx - sxy * sxz) / det
        out.append([a, b, mean[2] - a * mean[0] - b * mean[1]])
        ok.append(True)
    return out, ok


@pytest.mark.parametrize("n,g", [(30, 5), (64, 9)])
def test_fit_plane_matches_its_scalar_twin_on_seeded_groups_some_degenerate(n, g):
    rng = np.random.default_rng(43)
    points = _random_points(rng, (n,), 3.0)
    weights = rng.uniform(0.0, 2.0, n)
    groups = rng.integers(0, g - 2, n)
    # Group g-2: three points on a line (no plane); g-1: empty.
    line = np.array([[0.0, 0.1, 0.0], [1.0, 0.3, 1.0], [2.0, 0.2, 2.0]])
    points = np.concatenate([points, line])
    weights = np.concatenate([weights, np.ones(3)])
    groups = np.concatenate([groups, np.full(3, g - 2)])
    centre = _random_points(rng, (g,), 1.0)
    spread = rng.uniform(0.0, 0.5, g)
    coef, ok = fit_plane(points, weights, groups, centre, spread)
    assert coef.shape == (g, 3) and ok.shape == (g,)
    want, want_ok = fit_plane_scalar(points.tolist(), weights.tolist(), groups.tolist(), centre.tolist(), spread.tolist())
    assert ok.tolist() == want_ok
    assert not ok[-1] and not ok[-2] and ok.sum() >= 3
    np.testing.assert_allclose(coef, want, rtol=0, atol=1e-9)


def test_feet_on_a_plane_are_fitted_exactly_and_their_weights_do_not_matter():
    rng = np.random.default_rng(44)
    xz = rng.uniform(-2.0, 2.0, (8, 2))
    y = 0.7 + 0.3 * (xz[:, 0] - 1.0) - 0.2 * (xz[:, 1] + 0.5)
    points = np.column_stack([xz[:, 0], y, xz[:, 1]])
    for weights in (np.ones(8), rng.uniform(0.1, 5.0, 8)):
        coef, ok = fit_plane(points, weights, np.zeros(8, np.int64), np.array([[1.0, 9.0, -0.5]]), 0.1)
        assert ok[0]
        np.testing.assert_allclose(coef[0], [0.3, -0.2, 0.7], rtol=0, atol=1e-12)


@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), angles)
def test_plane_tilt_puts_the_body_up_axis_on_the_plane_normal(a, b, yaw):
    pitch, roll = plane_tilt(a, b, math.cos(yaw), math.sin(yaw))
    up = body_rotation(yaw, pitch, roll)[:, 1]
    normal = np.array([-a, 1.0, -b]) / math.sqrt(1.0 + a * a + b * b)
    np.testing.assert_allclose(up, normal, rtol=0, atol=1e-12)


def test_plane_tilt_pitches_nose_up_on_a_rise_ahead_and_rolls_right_side_down_on_a_rise_to_the_left():
    # Facing +Z (yaw 0) the left is +X.
    pitch, roll = plane_tilt(0.0, 0.5, 1.0, 0.0)
    assert float(pitch) == pytest.approx(math.atan(0.5)) and float(roll) == 0.0
    pitch, roll = plane_tilt(0.5, 0.0, 1.0, 0.0)
    assert float(pitch) == 0.0 and float(roll) == pytest.approx(math.atan(0.5))


def test_a_foot_counts_fully_when_planted_and_least_at_mid_swing_without_a_jump_at_either_end():
    s = np.array([0.0, 0.25, 0.5, 1.0, 1.5])
    w = contact_weight(np.zeros(5, bool), s, 0.25)
    np.testing.assert_allclose(w, [1.0, 1.0 - 0.75 * math.sin(math.pi / 4), 0.25, 1.0, 1.0], rtol=0, atol=1e-15)
    assert np.all(contact_weight(np.ones(5, bool), s, 0.25) == 1.0)
    lift, dest = np.array([[0.0, 0.0, 0.0]] * 5), np.array([[1.0, 0.5, 2.0]] * 5)
    here = np.full((5, 3), 9.0)
    p = contact_point(np.array([False, False, False, False, True]), here, lift, dest, s)
    np.testing.assert_allclose(p, [[0, 0, 0], [0.25, 0.125, 0.5], [0.5, 0.25, 1.0], [1.0, 0.5, 2.0], [9, 9, 9]],
                               rtol=0, atol=1e-15)


@pytest.mark.parametrize("n,d,g", [(12, 3, 4), (40, 2, 7)])
def test_weighted_mean_by_group_matches_its_scalar_twin(n, d, g):
    rng = np.random.default_rng(42)
    values = rng.normal(size=(n, d))
    weights = rng.uniform(0.1, 3.0, n)
    group = rng.integers(0, g - 1, n)  # the last group stays empty
    sums, total = weighted_mean_by_group(values, weights, group, g)
    assert sums.shape == (g, d) and total.shape == (g,)
    want_sums, want_total = weighted_sums_scalar(values.tolist(), weights.tolist(), group.tolist(), g)
    np.testing.assert_allclose(sums, want_sums, rtol=0, atol=ATOL_EXACT * n)
    np.testing.assert_allclose(total, want_total, rtol=0, atol=ATOL_EXACT * n)
    assert total[-1] == 0.0 and np.all(sums[-1] == 0.0)


@given(
    st.lists(st.tuples(finite, finite, finite, st.floats(0.0, 10.0), st.integers(0, 4)), min_size=1, max_size=30)
)
def test_the_group_sums_add_up_to_the_overall_weighted_sum(rows):
    values = np.array([r[:3] for r in rows])
    weights = np.array([r[3] for r in rows])
    group = np.array([r[4] for r in rows])
    sums, total = weighted_mean_by_group(values, weights, group, 5)
    np.testing.assert_allclose(sums.sum(0), (weights[:, None] * values).sum(0), rtol=1e-9, atol=1e-9)
    assert total.sum() == pytest.approx(weights.sum(), rel=1e-12, abs=1e-12)


# ==========================================================================
# arclimit.py
# ==========================================================================


def circular_distance_scalar(a, b):
    d = math.fmod(abs(a - b), TWO_PI)
    return min(d, TWO_PI - d)


def direction_blocked_scalar(mask, angle, half_width):
    k = len(mask)
    return any(mask[i] and circular_distance_scalar(angle, TWO_PI * i / k) <= half_width for i in range(k))


def nearest_blocked_scalar(mask, angle):
    k = len(mask)
    best, best_d = angle, math.inf
    for i in range(k):
        if mask[i]:
            d = circular_distance_scalar(angle, TWO_PI * i / k)
            if d < best_d:
                best, best_d = TWO_PI * i / k, d
    return best


def _in_arcs(arcs, angle):
    """Whether ``angle`` lies in any ``(start, end)`` arc, modulo 2 pi."""
    for lo, hi in arcs:
        if hi - lo >= TWO_PI:
            return True
        x = lo + math.fmod(angle - lo, TWO_PI) % TWO_PI
        if lo <= x <= hi:
            return True
    return False


def blocked_arcs_scalar(mask, half_width):
    """The union of ``[a - w, a + w]`` over blocked samples, merged on the circle.

    Arcs start in [-pi, pi) and are sorted by start; an arc crossing +-pi
    ends past pi; an arc set covering the circle is ``[(-pi, pi)]``.
    """
    k = len(mask)
    pieces = []
    for i in range(k):
        if mask[i]:
            lo = wrap_angle_scalar(TWO_PI * i / k - half_width)
            pieces.append([lo, lo + 2.0 * half_width])
    if not pieces:
        return []
    pieces.sort()
    merged = [pieces[0]]
    for lo, hi in pieces[1:]:
        if lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    # The last arc may run past +pi into the first ones.
    while len(merged) > 1 and merged[-1][1] - TWO_PI >= merged[0][0]:
        first = merged.pop(0)
        merged[-1][1] = max(merged[-1][1], first[1] + TWO_PI)
    if merged[-1][1] - merged[-1][0] >= TWO_PI:
        return [(-math.pi, math.pi)]
    return sorted((lo, hi) for lo, hi in merged)


@pytest.mark.parametrize("k", [1, 5, 8, 36])
def test_sample_angles_are_evenly_spaced_from_forward(k):
    got = sample_angles(k)
    assert got.shape == (k,)
    np.testing.assert_allclose(got, [TWO_PI * i / k for i in range(k)], rtol=0, atol=ATOL_EXACT)
    assert got[0] == 0.0 and np.all(got < TWO_PI)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@pytest.mark.parametrize("k", [8, 16])
def test_direction_blocked_matches_its_scalar_twin(shape, k):
    rng = np.random.default_rng(51)
    mask = rng.random(shape + (k,)) < 0.25
    angle = rng.uniform(-7.0, 7.0, shape)
    half_width = rng.uniform(0.05, 0.8, shape)
    got = direction_blocked(mask, angle, half_width)
    assert got.shape == shape
    for idx in _for_each(shape):
        assert bool(got[idx]) == direction_blocked_scalar(mask[idx].tolist(), float(angle[idx]), float(half_width[idx]))
    assert 0 < got.sum() < got.size


def test_a_blocked_forward_sample_blocks_directions_on_both_sides_of_the_seam():
    k, w = 12, 0.2
    mask = np.zeros(k, bool)
    mask[0] = True
    inside = np.array([0.0, w - ANGLE_MARGIN, -(w - ANGLE_MARGIN), TWO_PI - (w - ANGLE_MARGIN), TWO_PI - 1e-9])
    outside = np.array([w + ANGLE_MARGIN, TWO_PI - (w + ANGLE_MARGIN), -(w + ANGLE_MARGIN), math.pi])
    assert direction_blocked(np.broadcast_to(mask, (5, k)), inside, np.full(5, w)).all()
    assert not direction_blocked(np.broadcast_to(mask, (4, k)), outside, np.full(4, w)).any()


def test_the_half_width_bounds_the_blocked_arc_around_a_sample():
    k = 8
    mask = np.zeros(k, bool)
    mask[2] = True  # pointing at pi/2, the creature's left
    a = TWO_PI * 2 / k
    for w in (0.05, 0.3, 0.7):
        assert bool(direction_blocked(mask, a + w - ANGLE_MARGIN, w))
        assert bool(direction_blocked(mask, a - w + ANGLE_MARGIN, w))
        assert not bool(direction_blocked(mask, a + w + ANGLE_MARGIN, w))
        assert not bool(direction_blocked(mask, a - w - ANGLE_MARGIN, w))


def test_nothing_is_blocked_by_an_empty_mask():
    assert not direction_blocked(np.zeros((3, 8), bool), np.array([0.0, 1.0, 4.0]), np.full(3, math.pi)).any()


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_nearest_blocked_angle_matches_its_scalar_twin(shape):
    rng = np.random.default_rng(52)
    k = 12
    mask = rng.random(shape + (k,)) < 0.2
    mask[(0,) * len(shape)] = False  # at least one creature with nothing blocked
    angle = rng.uniform(-7.0, 7.0, shape)
    got = nearest_blocked_angle(mask, angle)
    assert got.shape == shape
    for idx in _for_each(shape):
        assert got[idx] == pytest.approx(nearest_blocked_scalar(mask[idx].tolist(), float(angle[idx])), abs=ATOL_EXACT)


def test_the_nearest_blocked_sample_is_found_across_the_seam():
    k = 8
    mask = np.zeros(k, bool)
    mask[0] = mask[5] = True
    assert float(nearest_blocked_angle(mask, TWO_PI - 0.3)) == 0.0
    assert float(nearest_blocked_angle(mask, -0.3)) == 0.0
    assert float(nearest_blocked_angle(mask, 3.6)) == pytest.approx(TWO_PI * 5 / k, abs=ATOL_EXACT)


def test_with_nothing_blocked_the_nearest_blocked_angle_is_the_query_itself():
    angle = np.array([-1.0, 0.5, 9.0])
    assert np.array_equal(nearest_blocked_angle(np.zeros((3, 6), bool), angle), angle)


def test_an_empty_mask_has_no_blocked_arcs_and_a_full_one_is_the_whole_circle():
    assert blocked_arcs(np.zeros(8, bool), 0.1) == []
    # Arcs that just touch (half-width = half the sample spacing) close the circle.
    assert blocked_arcs(np.ones(8, bool), math.pi / 8) == [(-math.pi, math.pi)]
    assert len(blocked_arcs(np.ones(8, bool), 0.1)) == 8


def test_a_half_width_of_pi_or_more_blocks_the_whole_circle_from_one_sample():
    mask = np.zeros(8, bool)
    mask[3] = True
    assert blocked_arcs(mask, math.pi) == [(-math.pi, math.pi)]


def test_a_blocked_forward_sample_gives_one_arc_straddling_zero():
    mask = np.zeros(8, bool)
    mask[0] = True
    (lo, hi), = blocked_arcs(mask, 0.25)
    assert lo == pytest.approx(-0.25, abs=ATOL_EXACT)
    assert hi == pytest.approx(0.25, abs=ATOL_EXACT)


def test_a_blocked_backward_sample_starts_inside_minus_pi_to_pi_and_may_end_past_pi():
    mask = np.zeros(8, bool)
    mask[4] = True  # straight back, at pi
    (lo, hi), = blocked_arcs(mask, 0.25)
    assert -math.pi <= lo < math.pi
    assert lo == pytest.approx(math.pi - 0.25, abs=ATOL_EXACT)
    assert hi == pytest.approx(math.pi + 0.25, abs=ATOL_EXACT)


def test_a_run_across_the_sample_seam_is_one_arc():
    k = 8
    step = TWO_PI / k
    w = 0.6 * step  # neighbouring samples' arcs overlap
    mask = np.zeros(k, bool)
    mask[[7, 0, 1]] = True
    (lo, hi), = blocked_arcs(mask, w)
    assert lo == pytest.approx(-step - w, abs=ATOL_EXACT)
    assert hi == pytest.approx(step + w, abs=ATOL_EXACT)


def test_separate_runs_whose_arcs_overlap_are_merged():
    k = 8
    step = TWO_PI / k
    mask = np.zeros(k, bool)
    mask[[1, 3]] = True  # one unblocked sample between them
    w = 1.1 * step  # the arcs reach past sample 2 from both sides
    (lo, hi), = blocked_arcs(mask, w)
    assert lo == pytest.approx(step - w, abs=ATOL_EXACT)
    assert hi == pytest.approx(3 * step + w, abs=ATOL_EXACT)
    # With a half-width under the spacing they stay apart.
    assert len(blocked_arcs(mask, 0.9 * step)) == 2


def _assert_same_arcs(got, want):
    assert len(got) == len(want), (got, want)
    for (glo, ghi), (wlo, whi) in zip(got, want):
        assert glo == pytest.approx(wlo, abs=ATOL_EXACT * 10)
        assert ghi == pytest.approx(whi, abs=ATOL_EXACT * 10)


@pytest.mark.parametrize("seed", range(8))
def test_blocked_arcs_match_their_scalar_twin_when_neighbours_touch_but_runs_do_not(seed):
    # half_width in (step/2, step): the arcs of neighbouring blocked samples
    # overlap, and runs separated by a free sample stay apart.
    rng = np.random.default_rng(60 + seed)
    k = int(rng.integers(3, 24))
    mask = rng.random(k) < 0.5
    w = float(rng.uniform(0.51, 0.99)) * TWO_PI / k
    _assert_same_arcs(blocked_arcs(mask, w), blocked_arcs_scalar(mask.tolist(), w))


def test_blocked_arcs_leave_the_gap_between_narrow_arcs_of_neighbouring_samples():
    mask = np.zeros(16, bool)
    mask[[8, 9]] = True
    got = blocked_arcs(mask, 0.1)
    assert not bool(direction_blocked(mask, 3.34, 0.1))
    assert not _in_arcs(got, 3.34)
    _assert_same_arcs(got, blocked_arcs_scalar(mask.tolist(), 0.1))


@pytest.mark.parametrize("seed", range(8))
def test_blocked_arcs_cover_exactly_the_blocked_directions(seed):
    rng = np.random.default_rng(70 + seed)
    k = int(rng.integers(3, 24))
    mask = rng.random(k) < 0.4
    # At least half the spacing, so each run's arc is really covered (see the xfail below).
    w = float(rng.uniform(0.5, 1.5)) * TWO_PI / k
    arcs = blocked_arcs(mask, w)
    for lo, hi in arcs:
        assert -math.pi <= lo < math.pi and hi > lo
    probes = rng.uniform(-math.pi, math.pi, 400)
    blocked = direction_blocked(np.broadcast_to(mask, (400, k)), probes, np.full(400, w))
    for theta, is_blocked in zip(probes.tolist(), blocked.tolist()):
        # Skip probes within round-off of an arc end.
        near_edge = any(
            abs(wrap_angle_scalar(theta - TWO_PI * i / k)) - w == pytest.approx(0.0, abs=ANGLE_MARGIN)
            for i in range(k)
        )
        if not near_edge:
            assert _in_arcs(arcs, theta) == is_blocked == direction_blocked_scalar(mask.tolist(), theta, w)


def test_arcs_that_overlap_across_plus_minus_pi_are_merged():
    mask = np.zeros(8, bool)
    mask[[3, 6]] = True
    arcs = blocked_arcs(mask, 0.4 * math.pi)
    _assert_same_arcs(arcs, blocked_arcs_scalar(mask.tolist(), 0.4 * math.pi))
    assert len(arcs) == 1
    (lo, hi), = arcs
    assert lo == pytest.approx(0.35 * math.pi, abs=ATOL_EXACT)
    assert hi == pytest.approx(1.9 * math.pi, abs=ATOL_EXACT)


def test_arcs_that_cover_the_whole_circle_are_reported_as_minus_pi_to_pi():
    mask = np.ones(8, bool)
    mask[2] = False
    assert blocked_arcs(mask, 1.2 * TWO_PI / 8) == [(-math.pi, math.pi)]


def test_no_reported_arc_is_longer_than_the_circle_when_a_gap_remains():
    step = TWO_PI / 8
    mask = np.ones(8, bool)
    mask[2] = False
    (lo, hi), = blocked_arcs(mask, 0.7 * step)
    assert lo == pytest.approx(3 * step - 0.7 * step, abs=ATOL_EXACT)
    assert hi - lo == pytest.approx(6 * step + 1.4 * step, abs=ATOL_EXACT)
    assert hi - lo < TWO_PI


# ==========================================================================
# footing.py
# ==========================================================================


def _bilinear_scalar(heights, cell, origin, x, z):
    """Height and upward normal of the bilinear patch under (x, z), plain Python."""
    nz, nx = len(heights), len(heights[0])
    u = (min(max(x, origin[0]), origin[0] + (nx - 1) * cell) - origin[0]) / cell
    v = (min(max(z, origin[1]), origin[1] + (nz - 1) * cell) - origin[1]) / cell
    j = min(int(u), nx - 2)
    i = min(int(v), nz - 2)
    tx, tz = u - j, v - i
    h00, h01 = heights[i][j], heights[i][j + 1]
    h10, h11 = heights[i + 1][j], heights[i + 1][j + 1]
    y = (1 - tz) * ((1 - tx) * h00 + tx * h01) + tz * ((1 - tx) * h10 + tx * h11)
    gx = ((1 - tz) * (h01 - h00) + tz * (h11 - h10)) / cell
    gz = ((1 - tx) * (h10 - h00) + tx * (h11 - h01)) / cell
    ny = 1.0 / math.sqrt(1.0 + gx * gx + gz * gz)
    return y, ny


def foothold_scalar(heights, cell, origin, boxes, x, z):
    """``(height, ok)`` with ``boxes`` a list of walkable (center, size, yaw_deg)."""
    nz, nx = len(heights), len(heights[0])
    inside = origin[0] <= x <= origin[0] + (nx - 1) * cell and origin[1] <= z <= origin[1] + (nz - 1) * cell
    y, ny = _bilinear_scalar(heights, cell, origin, x, z)
    top = -math.inf
    for (cx, cy, cz), (sx, sy, sz), yaw_deg in boxes:
        c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
        dx, dz = x - cx, z - cz
        lx, lz = c * dx - s * dz, s * dx + c * dz
        if abs(lx) <= sx / 2 and abs(lz) <= sz / 2:
            top = max(top, cy + sy / 2)
    if top > y:
        return top, inside
    steep = ny < math.cos(math.radians(MAX_FOOTHOLD_SLOPE_DEG))
    return y, inside and not steep


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@pytest.mark.parametrize("with_boxes", [False, True])
def test_foothold_matches_its_scalar_twin_on_a_rough_random_heightfield(shape, with_boxes):
    rng = np.random.default_rng(81)
    cell, origin = 0.5, (-3.0, -2.0)
    heights = rng.uniform(-0.6, 0.6, (13, 15))
    terrain = Terrain.from_heights(heights, cell, origin)
    boxes = []
    if with_boxes:
        boxes = [((0.5, 0.2, 1.0), (1.5, 0.8, 1.0), 30.0), ((-1.5, 0.4, 0.0), (1.0, 0.6, 2.0), 0.0)]
        for center, size, yaw_deg in boxes:
            terrain.add_box(center, size, yaw_deg, untraversable=False)
        terrain.add_box((2.0, 0.0, 2.0), (1.0, 5.0, 1.0))  # a wall: not ground
    # Points over the field and a margin beyond it on every side.
    x = rng.uniform(-3.5, 4.5, shape)
    z = rng.uniform(-2.5, 4.5, shape)
    y, ok = foothold(terrain, x, z)
    assert y.shape == shape and ok.shape == shape
    for idx in _for_each(shape):
        want_y, want_ok = foothold_scalar(heights.tolist(), cell, origin, boxes, float(x[idx]), float(z[idx]))
        assert y[idx] == pytest.approx(want_y, abs=ATOL_METRES)
        assert bool(ok[idx]) == want_ok


def test_foothold_twin_sees_both_steep_and_gentle_cells_of_the_random_field():
    # Guards the twin comparison above against a field that is all one or the other.
    rng = np.random.default_rng(81)
    heights = rng.uniform(-0.6, 0.6, (13, 15))
    terrain = Terrain.from_heights(heights, 0.5, (-3.0, -2.0))
    xs, zs = np.meshgrid(np.linspace(-2.9, 3.9, 40), np.linspace(-1.9, 3.9, 40))
    _, ok = foothold(terrain, xs, zs)
    assert 0.1 < ok.mean() < 0.9


def test_flat_ground_is_a_foothold_everywhere_on_it():
    terrain = Terrain.flat(20.0)
    x, z = np.meshgrid(np.linspace(-9.9, 9.9, 9), np.linspace(-9.9, 9.9, 9))
    y, ok = foothold(terrain, x, z)
    assert ok.all()
    assert np.array_equal(y, np.zeros_like(x))


def test_a_seventy_degree_face_is_not_a_foothold():
    terrain = Terrain.slope(20.0, 70.0)
    x = np.array([0.0, 1.0, -2.0])
    z = np.array([0.0, 0.5, -0.7])
    y, ok = foothold(terrain, x, z)
    assert not ok.any()
    np.testing.assert_allclose(y, z * math.tan(math.radians(70.0)), rtol=0, atol=ATOL_METRES)


def test_a_thirty_degree_slope_is_a_foothold():
    terrain = Terrain.slope(20.0, 30.0, axis="x")
    x = np.array([0.0, 3.0, -4.0])
    z = np.array([0.0, -1.0, 2.0])
    y, ok = foothold(terrain, x, z)
    assert ok.all()
    np.testing.assert_allclose(y, x * math.tan(math.radians(30.0)), rtol=0, atol=ATOL_METRES)


@pytest.mark.parametrize("angle_deg,want_ok", [(MAX_FOOTHOLD_SLOPE_DEG - 1.0, True), (MAX_FOOTHOLD_SLOPE_DEG + 1.0, False)])
def test_the_steepness_limit_sits_at_max_foothold_slope_deg(angle_deg, want_ok):
    _, ok = foothold(Terrain.slope(20.0, angle_deg), 0.3, 0.2)
    assert bool(ok) == want_ok


def test_ground_beyond_the_edge_of_the_terrain_is_not_a_foothold():
    terrain = Terrain.flat(20.0)
    x = np.array([10.5, -10.01, 0.0, 0.0, 30.0])
    z = np.array([0.0, 0.0, 10.2, -11.0, 30.0])
    _, ok = foothold(terrain, x, z)
    assert not ok.any()
    assert bool(foothold(terrain, 10.0, 10.0)[1])  # the closed edge itself is still ground


def test_a_walkable_box_top_on_a_steep_face_is_a_foothold_at_its_height():
    terrain = Terrain.slope(20.0, 70.0)
    terrain.add_box((0.0, 1.0, 0.0), (1.0, 2.0, 0.2), untraversable=False)  # top at y = 2
    y, ok = foothold(terrain, np.array([0.0, 0.4, 3.0]), np.array([0.0, 0.05, 0.0]))
    assert ok.tolist() == [True, True, False]  # on the box, on the box, beside it on the face
    assert y[0] == 2.0 and y[1] == 2.0


def test_a_box_buried_below_a_steep_face_does_not_make_it_a_foothold():
    terrain = Terrain.slope(20.0, 70.0)
    terrain.add_box((0.0, 0.0, 2.0), (1.0, 1.0, 1.0), untraversable=False)  # top 0.5, field about 5.5
    y, ok = foothold(terrain, 0.0, 2.0)
    assert not bool(ok)
    assert float(y) == pytest.approx(2.0 * math.tan(math.radians(70.0)), abs=ATOL_METRES)


def test_feet_out_of_step_on_a_slope_read_as_no_roll_once_the_pitch_is_taken_out():
    slope = math.radians(20.0)
    # Left foot half a metre ahead of the right one on a plane rising along +Z.
    left = np.array([1.0, 0.5 * math.tan(slope), 0.5])
    right = np.array([-1.0, 0.0, 0.0])
    raw, _ = pair_tilt(left, right, 0.0, "roll", 0.0)
    corrected, spread = pair_tilt(left, right, 0.0, "roll", 0.0, pitch=slope)
    assert abs(float(raw)) > math.radians(5.0)
    assert float(corrected) == pytest.approx(0.0, abs=ATOL_EXACT)
    assert float(spread) == pytest.approx(2.0, abs=ATOL_EXACT)


def test_transform_rows_equals_gathering_each_rows_matrix():
    from ecs_loco.core.frames import body_rotation, transform_rows

    rng = np.random.default_rng(42)
    B, N = 7, 40
    R = body_rotation(rng.uniform(-3, 3, B), rng.uniform(-1, 1, B), rng.uniform(-1, 1, B))
    p = rng.normal(size=(B, 3))
    index = rng.integers(0, B, N)
    v = rng.normal(size=(N, 3))
    got = transform_rows(R, p, index, v)
    for n in range(N):
        b = index[n]
        expected = [p[b][i] + sum(R[b][i][j] * v[n][j] for j in range(3)) for i in range(3)]
        assert got[n] == pytest.approx(expected, abs=ATOL_EXACT)
