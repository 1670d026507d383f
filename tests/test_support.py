"""Tests of the stability margin kernel (ecs_loco.core.support).

The batched kernel is checked against a scalar twin written here: a plain
Python monotone-chain hull per creature and a direct signed distance.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecs_loco.core.support import NO_SUPPORT, margin_floor, support_margin

ATOL = 1e-9  # metres; inputs in these tests stay within a few tens of metres
RTOL_SCALED = 1e-12  # relative, for creatures far from metre size

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


# --------------------------------------------------------------------------
# Scalar twin
# --------------------------------------------------------------------------


def _turn(o, a, b):
    """Twice the signed area of triangle o, a, b (> 0 for a left turn)."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def hull_monotone_chain(feet):
    """Counter-clockwise convex hull without repeated or collinear vertices."""
    pts = sorted(set(feet))
    if len(pts) <= 2:
        return pts
    lower = []
    for p in pts:
        while len(lower) >= 2 and _turn(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper = []
    for p in reversed(pts):
        while len(upper) >= 2 and _turn(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def _segment_distance(c, a, b):
    ax, az = b[0] - a[0], b[1] - a[1]
    cx, cz = c[0] - a[0], c[1] - a[1]
    length2 = ax * ax + az * az
    # A segment so short its squared length underflows is a point.
    t = min(1.0, max(0.0, (cx * ax + cz * az) / length2)) if length2 > 0.0 else 0.0
    return math.hypot(cx - t * ax, cz - t * az)


def margin_scalar(points, planted, com):
    """Signed margin of one creature, the slow and obvious way."""
    feet = [(float(p[0]), float(p[1])) for p, on in zip(points, planted) if on]
    c = (float(com[0]), float(com[1]))
    if not feet:
        return NO_SUPPORT
    hull = hull_monotone_chain(feet)
    if len(hull) == 1:
        return -math.dist(c, hull[0])
    if len(hull) == 2:
        return -_segment_distance(c, hull[0], hull[1])
    edges = list(zip(hull, hull[1:] + hull[:1]))
    lefts = [_turn(a, b, c) / math.dist(a, b) for a, b in edges]
    if min(lefts) >= 0.0:
        return min(lefts)
    return -min(_segment_distance(c, a, b) for a, b in edges)


def margins_scalar(points, planted, com):
    return np.array([margin_scalar(p, m, c) for p, m, c in zip(points, planted, com)])


def one(feet, com, planted=None):
    """Margin of a single creature given as lists."""
    pts = np.asarray(feet, dtype=float).reshape(1, -1, 2)
    mask = np.ones(pts.shape[:2], bool) if planted is None else np.asarray([planted], bool)
    return support_margin(pts, mask, np.asarray([com], dtype=float))[0]


SQUARE = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]


def random_batch(rng, batch, feet, grid=False):
    if grid:  # small integers: many duplicates and exactly collinear feet
        points = rng.integers(-3, 4, (batch, feet, 2)).astype(float)
        com = rng.integers(-4, 5, (batch, 2)).astype(float) / 2
    else:
        points = rng.uniform(-2.0, 2.0, (batch, feet, 2))
        com = rng.uniform(-3.0, 3.0, (batch, 2))
    planted = rng.random((batch, feet)) < rng.uniform(0.0, 1.0, (batch, 1))
    return points, planted, com


# --------------------------------------------------------------------------
# Worked examples
# --------------------------------------------------------------------------


def test_square_with_com_at_centre_has_margin_of_half_the_side():
    assert one(SQUARE, (1.0, 1.0)) == pytest.approx(1.0, abs=ATOL)


def test_com_inside_off_centre_measures_to_the_nearest_edge():
    assert one(SQUARE, (1.5, 0.25)) == pytest.approx(0.25, abs=ATOL)


def test_com_outside_beside_an_edge_is_minus_the_distance_to_that_edge():
    assert one(SQUARE, (1.0, -0.75)) == pytest.approx(-0.75, abs=ATOL)
    assert one(SQUARE, (2.5, 1.9)) == pytest.approx(-0.5, abs=ATOL)


def test_com_outside_beyond_a_corner_is_minus_the_distance_to_the_corner():
    assert one(SQUARE, (3.0, 4.0)) == pytest.approx(-math.hypot(1.0, 2.0), abs=ATOL)
    assert one(SQUARE, (-0.3, -0.4)) == pytest.approx(-0.5, abs=ATOL)


def test_com_on_an_edge_or_a_corner_has_zero_margin():
    assert one(SQUARE, (2.0, 1.2)) == pytest.approx(0.0, abs=ATOL)
    assert one(SQUARE, (0.0, 0.0)) == pytest.approx(0.0, abs=ATOL)


def test_feet_order_and_interior_feet_do_not_matter():
    feet = [SQUARE[2], (1.0, 1.5), SQUARE[0], SQUARE[3], (0.5, 0.5), SQUARE[1]]
    assert one(feet, (1.0, 1.0)) == pytest.approx(1.0, abs=ATOL)
    assert one(feet, (1.0, -0.75)) == pytest.approx(-0.75, abs=ATOL)


def test_triangle_margin_is_its_inradius_at_the_incentre():
    # 3-4-5 right triangle: inradius 1, incentre (1, 1).
    assert one([(0, 0), (4, 0), (0, 3)], (1.0, 1.0)) == pytest.approx(1.0, abs=ATOL)


def test_two_feet_give_minus_the_distance_to_their_segment():
    feet = [(0.0, 0.0), (4.0, 0.0)]
    assert one(feet, (1.0, 0.5)) == pytest.approx(-0.5, abs=ATOL)
    assert one(feet, (7.0, 4.0)) == pytest.approx(-5.0, abs=ATOL)
    assert one(feet, (-1.0, 0.0)) == pytest.approx(-1.0, abs=ATOL)
    assert one(feet, (2.5, 0.0)) == pytest.approx(0.0, abs=ATOL)


def test_one_foot_gives_minus_the_distance_to_it():
    assert one([(1.0, 1.0)], (4.0, 5.0)) == pytest.approx(-5.0, abs=ATOL)
    assert one([(1.0, 1.0)], (1.0, 1.0)) == pytest.approx(0.0, abs=ATOL)


def test_no_planted_foot_gives_the_no_support_sentinel():
    assert NO_SUPPORT == -1e9
    got = one(SQUARE, (1.0, 1.0), planted=[False] * 4)
    assert got == NO_SUPPORT
    empty_feet = support_margin(np.zeros((3, 0, 2)), np.zeros((3, 0), bool), np.zeros((3, 2)))
    assert np.array_equal(empty_feet, np.full(3, NO_SUPPORT))


def test_empty_batch_gives_an_empty_result():
    got = support_margin(np.zeros((0, 5, 2)), np.zeros((0, 5), bool), np.zeros((0, 2)))
    assert got.shape == (0,) and got.dtype == np.float64


def test_duplicate_feet_change_nothing():
    doubled = SQUARE + [SQUARE[0], SQUARE[2], SQUARE[2]]
    assert one(doubled, (1.0, 1.0)) == pytest.approx(1.0, abs=ATOL)
    assert one(doubled, (3.0, 4.0)) == pytest.approx(-math.sqrt(5.0), abs=ATOL)
    # Two distinct spots, each doubled: still a segment.
    assert one([(0, 0), (0, 0), (2, 0), (2, 0)], (1.0, 3.0)) == pytest.approx(-3.0, abs=ATOL)


def test_feet_all_on_one_spot_act_as_a_single_foot():
    assert one([(1.0, 2.0)] * 5, (4.0, 6.0)) == pytest.approx(-5.0, abs=ATOL)
    assert one([(1.0, 2.0)] * 5, (1.0, 2.0)) == pytest.approx(0.0, abs=ATOL)


def test_collinear_feet_act_as_the_segment_between_the_outermost():
    feet = [(1.0, 1.0), (3.0, 3.0), (0.0, 0.0), (2.0, 2.0)]
    # Beside the line: minus the perpendicular distance, never positive.
    assert one(feet, (2.0, 0.0)) == pytest.approx(-math.sqrt(2.0), abs=ATOL)
    # On the line between the ends: zero.
    assert one(feet, (1.5, 1.5)) == pytest.approx(0.0, abs=ATOL)
    # On the line past an end: minus the distance to that end.
    assert one(feet, (6.0, 7.0)) == pytest.approx(-5.0, abs=ATOL)


def test_nearly_coincident_and_nearly_collinear_feet_stay_stable():
    # Corners doubled within 1e-13 m, and a foot 1e-13 m off an edge.
    feet = SQUARE + [(2.0 + 1e-13, 2.0 - 1e-13), (1e-13, 0.0), (1.0, -1e-13)]
    assert one(feet, (1.0, 1.0)) == pytest.approx(1.0, abs=ATOL)
    assert one(feet, (1.0, -0.5)) == pytest.approx(-0.5, abs=ATOL)
    # Three feet almost on a line: a sliver, margin near zero either side.
    sliver = [(0.0, 0.0), (1.0, 1e-14), (2.0, 0.0)]
    assert one(sliver, (1.0, 0.0)) == pytest.approx(0.0, abs=ATOL)
    assert one(sliver, (1.0, 1.0)) == pytest.approx(-1.0, abs=ATOL)


def test_unplanted_slots_are_ignored_whatever_they_hold():
    feet = SQUARE + [(np.nan, np.inf), (100.0, 100.0), (-np.inf, 0.0)]
    planted = [True] * 4 + [False] * 3
    assert one(feet, (1.0, 1.0), planted=planted) == pytest.approx(1.0, abs=ATOL)


def test_far_from_the_world_origin_keeps_full_precision():
    offset = np.array([1e6, -3e6])
    feet = np.asarray(SQUARE) + offset
    assert one(feet, offset + (1.0, 0.25)) == pytest.approx(0.25, abs=ATOL)
    assert one(feet, offset + (3.0, 4.0)) == pytest.approx(-math.sqrt(5.0), abs=ATOL)


@pytest.mark.parametrize("power", [-900, -30, 30, 900])
def test_tiny_and_huge_creatures_scale_exactly(power):
    rng = np.random.default_rng(7)
    points, planted, com = random_batch(rng, 64, 7)
    factor = 2.0**power
    base = support_margin(points, planted, com)
    scaled = support_margin(points * factor, planted, com * factor)
    has = planted.any(axis=1)
    np.testing.assert_allclose(scaled[has], base[has] * factor, rtol=RTOL_SCALED, atol=0.0)
    assert np.all(scaled[~has] == NO_SUPPORT)


def test_com_far_from_tiny_feet_gives_a_finite_margin():
    feet = np.asarray(SQUARE) * 1e-200
    got = one(feet, (1e200, 0.0))
    assert np.isfinite(got)
    assert got == pytest.approx(-1e200, rel=RTOL_SCALED)


def test_result_is_a_fresh_float64_array_and_inputs_are_untouched():
    rng = np.random.default_rng(3)
    points, planted, com = random_batch(rng, 10, 6)
    copies = points.copy(), planted.copy(), com.copy()
    got = support_margin(points, planted, com)
    assert got.shape == (10,) and got.dtype == np.float64
    for before, after in zip(copies, (points, planted, com)):
        assert np.array_equal(before, after)
    again = support_margin(points, planted, com)
    got[:] = 0.0
    assert not np.array_equal(got, again)


def test_accepts_lists_and_float32():
    got = support_margin([[list(p) for p in SQUARE]], [[True] * 4], [[1.0, 1.0]])
    assert got[0] == pytest.approx(1.0, abs=ATOL)
    got32 = support_margin(
        np.asarray([SQUARE], np.float32), np.ones((1, 4), bool), np.asarray([[1, 1]], np.float32)
    )
    assert got32[0] == pytest.approx(1.0, abs=ATOL)


# --------------------------------------------------------------------------
# Batched kernel against the scalar twin
# --------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("grid", [False, True], ids=["uniform", "grid"])
def test_batched_equals_scalar_twin_on_random_creatures(seed, grid):
    rng = np.random.default_rng(seed)
    for feet in range(1, 17):
        points, planted, com = random_batch(rng, 40, feet, grid=grid)
        got = support_margin(points, planted, com)
        want = margins_scalar(points, planted, com)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=ATOL, err_msg=f"N={feet}")


def test_com_close_to_the_hull_matches_the_scalar_twin():
    # COM on, or 1e-7 m off, the chord between two planted feet: often a hull
    # edge, where the sign of the margin flips.
    rng = np.random.default_rng(11)
    points, planted, com = random_batch(rng, 300, 8)
    planted[:, :3] = True
    a, b = points[:, 0], points[:, 1]
    t = rng.uniform(0.0, 1.0, (300, 1))
    step = rng.choice([-1e-7, 0.0, 1e-7], (300, 2))
    com = a + t * (b - a) + step
    got = support_margin(points, planted, com)
    want = margins_scalar(points, planted, com)
    np.testing.assert_allclose(got, want, rtol=0.0, atol=ATOL)


def test_reusing_the_kernel_with_other_shapes_gives_consistent_results():
    rng = np.random.default_rng(5)
    batches = [random_batch(rng, b, n) for b, n in [(200, 16), (3, 2), (50, 9), (200, 16)]]
    first = [support_margin(*args) for args in batches]
    second = [support_margin(*args) for args in reversed(batches)][::-1]
    for a, b in zip(first, second):
        assert np.array_equal(a, b)


def test_threads_get_the_same_results_as_one_thread():
    rng = np.random.default_rng(9)
    jobs = [random_batch(rng, 150, n) for n in (4, 8, 12, 16)]
    want = [support_margin(*job) for job in jobs]
    got = [None] * len(jobs)

    def run(i):
        for _ in range(5):
            got[i] = support_margin(*jobs[i])

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(jobs))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for a, b in zip(got, want):
        assert np.array_equal(a, b)


# --------------------------------------------------------------------------
# Properties
# --------------------------------------------------------------------------

COORD = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False, allow_subnormal=False)
GRID = st.integers(-3, 3).map(float)


@st.composite
def creatures(draw):
    """(points, planted, com) for a small batch with at least one planted foot each."""
    batch = draw(st.integers(1, 3))
    feet = draw(st.integers(1, 10))
    coord = draw(st.sampled_from([COORD, GRID]))
    points = np.array(
        [[[draw(coord), draw(coord)] for _ in range(feet)] for _ in range(batch)], dtype=float
    )
    planted = np.array(
        [[draw(st.booleans()) for _ in range(feet)] for _ in range(batch)], dtype=bool
    )
    planted[:, 0] |= ~planted.any(axis=1)
    com = np.array([[draw(COORD), draw(COORD)] for _ in range(batch)], dtype=float)
    return points, planted, com


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(creatures())
def test_property_matches_scalar_twin_and_is_finite(data):
    points, planted, com = data
    got = support_margin(points, planted, com)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, margins_scalar(points, planted, com), rtol=0.0, atol=ATOL)


@settings(max_examples=150, deadline=None)
@given(creatures(), COORD, COORD)
def test_property_translation_changes_nothing(data, tx, tz):
    points, planted, com = data
    shift = np.array([tx, tz])
    base = support_margin(points, planted, com)
    moved = support_margin(points + shift, planted, com + shift)
    np.testing.assert_allclose(moved, base, rtol=0.0, atol=ATOL)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(creatures(), st.randoms(use_true_random=False))
def test_property_permuting_feet_changes_nothing(data, random):
    points, planted, com = data
    order = list(range(points.shape[1]))
    random.shuffle(order)
    base = support_margin(points, planted, com)
    permuted = support_margin(points[:, order], planted[:, order], com)
    np.testing.assert_allclose(permuted, base, rtol=0.0, atol=ATOL)


@settings(max_examples=150, deadline=None)
@given(creatures())
def test_property_quarter_turns_and_mirroring_change_nothing(data):
    points, planted, com = data
    base = support_margin(points, planted, com)

    def quarter(a):  # (x, z) -> (-z, x), exact in floating point
        return np.stack([-a[..., 1], a[..., 0]], axis=-1)

    def mirror(a):  # (x, z) -> (-x, z): flips orientation
        return a * np.array([-1.0, 1.0])

    for move in (quarter, mirror):
        got = support_margin(move(points), planted, move(com))
        np.testing.assert_allclose(got, base, rtol=0.0, atol=ATOL)


@settings(max_examples=150, deadline=None)
@given(creatures())
def test_property_margin_is_bounded_by_distances_to_feet(data):
    points, planted, com = data
    got = support_margin(points, planted, com)
    for b in range(points.shape[0]):
        feet = points[b][planted[b]]
        dist = np.hypot(*(feet - com[b]).T)
        # Outside, the hull is no farther than any foot.
        assert got[b] >= -dist.min() - ATOL
        # Inside, an extreme foot lies on the boundary, so the boundary is no
        # farther than it. (Interior feet may be closer than the boundary.)
        extreme = [feet[:, 0].argmin(), feet[:, 0].argmax(), feet[:, 1].argmin(), feet[:, 1].argmax()]
        assert got[b] <= dist[extreme].min() + ATOL


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(creatures(), st.data())
def test_property_planting_another_foot_never_lowers_the_margin(data, draw):
    points, planted, com = data
    if planted.all():
        return
    b, n = draw.draw(st.sampled_from(list(zip(*np.nonzero(~planted)))))
    more = planted.copy()
    more[b, n] = True
    assert support_margin(points, more, com)[b] >= support_margin(points, planted, com)[b] - ATOL


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "points_shape, planted_shape, com_shape, name, shape",
    [
        ((4, 2), (1, 4), (1, 2), "points", "(4, 2)"),
        ((1, 4, 3), (1, 4), (1, 2), "points", "(1, 4, 3)"),
        ((2, 4, 2), (2, 5), (2, 2), "planted", "(2, 5)"),
        ((2, 4, 2), (4,), (2, 2), "planted", "(4,)"),
        ((2, 4, 2), (2, 4), (3, 2), "com", "(3, 2)"),
        ((2, 4, 2), (2, 4), (2, 3), "com", "(2, 3)"),
        ((2, 4, 2), (2, 4), (2,), "com", "(2,)"),
    ],
)
def test_wrong_shapes_raise_value_error_naming_argument_and_shape(
    points_shape, planted_shape, com_shape, name, shape
):
    with pytest.raises(ValueError) as err:
        support_margin(np.zeros(points_shape), np.ones(planted_shape, bool), np.zeros(com_shape))
    assert name in str(err.value) and shape in str(err.value)


def test_non_boolean_planted_raises_type_error():
    with pytest.raises(TypeError, match="planted"):
        support_margin(np.zeros((1, 4, 2)), np.ones((1, 4)), np.zeros((1, 2)))


def test_non_finite_com_or_planted_foot_raises_value_error():
    with pytest.raises(ValueError, match="com"):
        one(SQUARE, (np.nan, 0.0))
    with pytest.raises(ValueError, match="points"):
        one(SQUARE[:3] + [(np.inf, 0.0)], (1.0, 1.0))


# --------------------------------------------------------------------------
# margin_floor: the cheap lower bound the stability gate screens with
# --------------------------------------------------------------------------


def _ring(rng, batch, feet, wobble):
    """Feet round their body (a walking creature's), some lifted."""
    angle = np.sort(rng.uniform(0.0, 2.0 * np.pi, (batch, feet)), axis=1)
    radius = rng.uniform(1.0 - wobble, 1.0 + wobble, (batch, feet))
    pts = np.stack([radius * np.cos(angle), radius * np.sin(angle)], -1) + rng.normal(size=(batch, 1, 2)) * 20.0
    planted = rng.random((batch, feet)) < 0.8
    com = pts.mean(axis=1) + rng.normal(size=(batch, 2)) * 0.4
    return pts, planted, com


@pytest.mark.parametrize("seed", range(4))
def test_the_margin_floor_is_never_above_the_margin(seed):
    rng = np.random.default_rng(seed)
    for pts, planted, com in (_ring(rng, 3000, 8, 0.3), random_batch(rng, 3000, 8), _ring(rng, 500, 14, 0.5)):
        floor = margin_floor(pts, planted, com)
        exact = support_margin(pts, planted, com)
        assert np.all(floor <= exact + 1e-12)


def test_the_margin_floor_is_the_margin_when_the_feet_in_order_are_the_hulls_corners():
    rng = np.random.default_rng(7)
    pts, planted, com = _ring(rng, 2000, 8, 0.0)  # on a circle: every planted foot is a corner
    floor = margin_floor(pts, planted, com)
    exact = support_margin(pts, planted, com)
    inside = exact > 0.0
    assert inside.mean() > 0.5  # the case is really exercised
    np.testing.assert_allclose(floor[inside], exact[inside], atol=1e-12)


def test_the_margin_floor_ignores_the_feet_order_and_gives_up_outside_or_on_fewer_than_three_feet():
    square = np.array([[[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]]])
    all_down = np.ones((1, 4), bool)
    assert margin_floor(square, all_down, [[0.0, 0.0]])[0] == pytest.approx(1.0)
    assert margin_floor(square[:, ::-1], all_down, [[0.0, 0.0]])[0] == pytest.approx(1.0)
    assert margin_floor(square[:, [0, 2, 1, 3]], all_down, [[0.0, 0.0]])[0] == pytest.approx(1.0)
    assert margin_floor(square, all_down, [[3.0, 0.0]])[0] == -np.inf  # COM outside
    assert margin_floor(square, all_down, [[1.0, 0.0]])[0] == -np.inf  # COM on an edge
    two = np.array([[True, False, True, False]])
    assert margin_floor(square, two, [[0.0, 0.0]])[0] == -np.inf


def test_the_margin_floor_rejects_what_support_margin_rejects():
    with pytest.raises(ValueError, match="points"):
        margin_floor(np.zeros((2, 4, 3)), np.ones((2, 4), bool), np.zeros((2, 2)))
    with pytest.raises(TypeError, match="planted"):
        margin_floor(np.zeros((2, 4, 2)), np.ones((2, 4)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="com"):
        margin_floor(np.zeros((2, 4, 2)), np.ones((2, 4), bool), np.full((2, 2), np.nan))
