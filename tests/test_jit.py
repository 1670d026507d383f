"""The optional compiled kernels (numba) against their numpy twins: equal bit for bit.

Skipped where numba is not installed; the numpy kernels are tested on their own everywhere else.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco.components import TipConstraint, Transform  # noqa: E402
from ecs_loco.bench import crowd  # noqa: E402
from ecs_loco.core import (  # noqa: E402
    arc,
    chain,
    foothold_score,
    footing,
    frames,
    gait,
    ik,
    jit,
    limits,
    reach,
    schedule,
    support,
    trigger,
    turning,
    vec,
)
from ecs_loco.core.jit import ik as jit_ik  # noqa: E402
from ecs_loco.core.jit import support as jit_support  # noqa: E402
from ecs_loco.core.terrain import Terrain  # noqa: E402


def _both(fn, *args, **kwargs):
    with jit.use(False):
        want = fn(*args, **kwargs)
    with jit.use(True):
        got = fn(*args, **kwargs)
    return want, got


def _same(want, got):
    if isinstance(want, (tuple, list)):
        return len(want) == len(got) and all(_same(a, b) for a, b in zip(want, got))
    return want.shape == got.shape and np.array_equal(want, got)


def _chains(rng, n):
    """Random two-bone chains with every degenerate corner the solver guards, each in a tenth of the rows."""
    A = rng.normal(size=(n, 3))
    B = A + rng.normal(size=(n, 3))
    C = B + rng.normal(size=(n, 3))
    T = A + 1.5 * rng.normal(size=(n, 3))
    H = A + rng.normal(size=(n, 3))
    k = n // 10
    C[:k] = B[:k] + (B[:k] - A[:k]) * rng.uniform(-2, 2, (k, 1))  # straight or folded flat
    B[k : 2 * k] = A[k : 2 * k]  # no upper bone
    T[2 * k : 3 * k] = A[2 * k : 3 * k]  # target on the root
    H[3 * k : 4 * k] = A[3 * k : 4 * k] + 0.5 * (T[3 * k : 4 * k] - A[3 * k : 4 * k])  # hint on the aim line
    C[4 * k : 5 * k] = B[4 * k : 5 * k]  # no lower bone
    T[5 * k : 6 * k] = A[5 * k : 6 * k] + 10.0 * (T[5 * k : 6 * k] - A[5 * k : 6 * k])  # out of reach
    B[6 * k : 7 * k] = A[6 * k : 7 * k] + 1e-150 * rng.normal(size=(k, 3))  # vanishing upper bone
    return A, B, C, T, H


@pytest.mark.parametrize(
    "case",
    ["no hint", "hint", "hint weights per row", "hint and position weights per row", "hint weight zero", "position weight"],
)
def test_the_compiled_two_bone_solve_equals_the_numpy_one_bit_for_bit(case):
    rng = np.random.default_rng(11)
    n = 5000
    A, B, C, T, H = _chains(rng, n)
    hw = rng.uniform(0, 1, n)
    hw[::7] = 0.0
    pw = rng.uniform(0, 1, n)
    pw[::3] = 1.0
    kwargs = {
        "no hint": {},
        "hint": {"hint": H},
        "hint weights per row": {"hint": H, "hint_weight": hw},
        "hint and position weights per row": {"hint": H, "hint_weight": hw, "position_weight": pw},
        "hint weight zero": {"hint": H, "hint_weight": 0.0},
        "position weight": {"position_weight": 0.5},
    }[case]
    want, got = _both(ik.solve_two_bone, A, B, C, T, **kwargs)
    assert _same(want, got)
    assert np.isfinite(got[0]).all() and np.isfinite(got[1]).all()


def test_the_compiled_two_bone_solve_keeps_the_numpy_thresholds():
    for name in ("_SIN2_PARALLEL", "_FLOOR2", "_FLOOR_L12", "_ANTIPARALLEL2", "_HINT_MIN_ARM2", "_HALF_TURN2"):
        assert getattr(jit_ik, name) == getattr(ik, name), name


def test_batches_the_compiled_solve_does_not_take_still_go_through_numpy_and_agree():
    rng = np.random.default_rng(12)
    A, B, C, T, H = _chains(rng, 60)
    # A (2, 30) batch and a broadcast root are numpy's path whatever the switch says.
    want, got = _both(ik.solve_two_bone, A[:1], B.reshape(2, 30, 3), C.reshape(2, 30, 3), T.reshape(2, 30, 3))
    assert _same(want, got)


def test_the_compiled_body_rotation_equals_the_numpy_one_bit_for_bit():
    rng = np.random.default_rng(13)
    yaw, pitch, roll = rng.uniform(-7, 7, (3, 4000))
    yaw[:5] = [0.0, -0.0, np.pi, -np.pi, 1e-300]
    pitch[5:10] = 1e5 * rng.normal(size=5)
    assert _same(*_both(frames.body_rotation, yaw, pitch, roll))
    trig = (np.cos(yaw), np.sin(yaw), np.cos(pitch), -np.sin(pitch), np.cos(roll), np.sin(roll))
    assert _same(*_both(frames.rotation_from_trig, *trig))
    assert _same(frames.rotation_from_trig(*trig), frames.body_rotation(yaw, pitch, roll))


def test_the_compiled_row_transforms_equal_the_numpy_ones_bit_for_bit():
    rng = np.random.default_rng(14)
    R = frames.body_rotation(*rng.uniform(-3, 3, (3, 300)))
    p = rng.normal(size=(300, 3))
    index = rng.integers(0, 300, 2400)
    vs = [rng.normal(size=(2400, 3)) for _ in range(3)]
    assert _same(*_both(frames.transform_rows, R, p, index, vs[0]))
    assert _same(*_both(frames.transform_rows_many, R, p, index, vs))


def test_the_compiled_row_transform_refuses_an_index_past_the_bodies():
    R = np.tile(np.eye(3), (2, 1, 1))
    with jit.use(True), pytest.raises(IndexError):
        frames.transform_rows(R, np.zeros((2, 3)), np.array([0, 2]), np.zeros((2, 3)))


@pytest.mark.parametrize(("J", "mid"), [(3, 1), (4, 1), (4, 2), (6, 2)])
def test_the_compiled_joint_placement_equals_the_numpy_one_bit_for_bit(J, mid):
    rng = np.random.default_rng(15 + J)
    L = 400
    root = rng.normal(size=(L, 3))
    mid_p = root + rng.normal(size=(L, 3))
    tip = mid_p + rng.normal(size=(L, 3))
    tip[:5] = root[:5] + 2.0 * (mid_p[:5] - root[:5])  # straight: the fallback normal
    slots = np.array([q for q in range(1, J - 1) if q != mid], np.int64)
    segments = (slots > mid).astype(np.int64)
    local = rng.normal(size=(L, len(slots), 3))
    fallback = rng.normal(size=(L, 3))
    args = (root, mid_p, tip, mid, J, slots, segments, local)
    assert _same(*_both(chain.place_joints_uniform, *args, fallback))
    assert _same(*_both(chain.place_joints_uniform, *args, lambda rows: fallback[rows]))


def _feet(rng, B, N):
    """Random feet with duplicates, collinear sets, nothing planted, a COM on a foot and NaN in unplanted slots."""
    pts = rng.normal(size=(B, N, 2))
    planted = rng.random((B, N)) < 0.75
    com = 0.5 * rng.normal(size=(B, 2))
    pts[:20, -1] = pts[:20, 0]
    pts[20:40, :, 1] = 2.0 * pts[20:40, :, 0]
    planted[40:45] = False
    com[45:50] = pts[45:50, 0]
    pts[50:55, 0] = np.nan
    planted[50:55, 0] = False
    return pts, planted, com


@pytest.mark.parametrize(("B", "N"), [(300, 8), (200, 4), (100, 3), (60, 2), (60, 1), (60, 16)])
def test_the_compiled_support_margin_and_its_floor_equal_the_numpy_ones_bit_for_bit(B, N):
    pts, planted, com = _feet(np.random.default_rng(20 + N), B, N)
    assert _same(*_both(support.support_margin, pts, planted, com))
    assert _same(*_both(support.margin_floor, pts, planted, com))


def test_a_centre_of_mass_far_off_is_measured_by_the_numpy_path_on_either_switch():
    pts, planted, com = _feet(np.random.default_rng(30), 60, 6)
    com[7] = (1e30, -1e30)
    want, got = _both(support.support_margin, pts, planted, com)
    assert _same(want, got)
    assert got[7] < -1e29


def test_the_compiled_intact_groups_equal_the_numpy_ones():
    rng = np.random.default_rng(65)
    L, G = 3000, 400
    was = rng.random(L) < 0.7
    now = was & (rng.random(L) < 0.97)
    x, z = rng.normal(size=(2, L))
    was_x, was_z = x.copy(), z.copy()
    was_x[rng.random(L) < 0.01] += 1e-3
    group = np.sort(rng.integers(0, G, L))
    want, got = _both(support.groups_intact, was, now, x, z, was_x, was_z, group, G)
    assert _same(want, got)
    assert 0 < got.sum() < G


def test_the_compiled_support_kernels_keep_the_numpy_constants():
    assert (jit_support.REL_EPS, jit_support._BIG, jit_support._FLOOR) == (support.REL_EPS, support._BIG, support._FLOOR)


@pytest.mark.parametrize("terrain", ["hills", "fine hills"])
def test_the_compiled_heightfield_lookups_equal_the_numpy_ones_bit_for_bit(terrain):
    T = Terrain.hills(40, 0.5, 6.0, seed=1) if terrain == "hills" else Terrain.hills(10, 1.0, 2.0, seed=3)
    rng = np.random.default_rng(31)
    x, z = rng.uniform(-30, 30, (2, 4000))  # beyond the grid too: clamped reads
    x[:3] = np.nan
    z[5] = np.inf
    x[6] = -np.inf
    want, got = _both(lambda: (T.height_at(x, z), *T.ground_and_field(x, z), T.ground_at(x, z)[0]))
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(want, got))


def _moves(rng, n):
    """Hip moves from still (and almost still) to long, against anchors and reach bands of every kind."""
    p = rng.normal(size=(n, 3))
    h0 = p + 0.5 * rng.normal(size=(n, 3))
    h1 = h0 + rng.normal(size=(n, 3)) * rng.choice([0.0, 1e-10, 0.05, 0.5], (n, 1))
    r_min = rng.uniform(0.0, 0.4, n)
    return h0, h1, p, r_min, r_min + rng.uniform(0.0, 0.8, n)


def test_the_compiled_reach_fractions_equal_the_numpy_ones_bit_for_bit():
    h0, h1, p, r_min, r_max = _moves(np.random.default_rng(40), 8000)
    assert _same(*_both(reach.max_fraction_in_annulus, h0, h1, p, r_min, r_max))
    assert _same(*_both(reach.max_fraction_in_annulus, h0, h1, p, 0.1, 0.7))
    assert _same(*_both(reach.max_fraction_within, h0, h1, p, r_max))
    assert _same(*_both(reach.max_fraction_within, h0, h1, p, 0.6))
    t = reach.max_fraction_in_annulus(h0, h1, p, r_min, r_max)
    assert 0.2 < np.mean(t < 1.0) < 0.8  # both branches ran


@pytest.mark.parametrize("axis", ["pitch", "roll"])
@pytest.mark.parametrize("with_pitch", [False, True])
def test_the_compiled_body_tilt_equals_the_numpy_one_bit_for_bit(axis, with_pitch):
    rng = np.random.default_rng(50)
    L, B, P = 800, 100, 1600
    anchors = rng.normal(size=(L, 3))
    anchors[:40, 1] = anchors[40:80, 1]  # level pairs
    pairs = np.stack([rng.integers(0, L, P), rng.integers(0, L, P), np.sort(rng.integers(0, B, P))], axis=1)
    pairs[:10, 1] = pairs[:10, 0]  # no spread
    yaw = rng.uniform(-3, 3, B)
    pitch_cs = (np.cos(0.1 * yaw), np.sin(0.1 * yaw)) if with_pitch else None
    args = (anchors, pairs, np.cos(yaw), np.sin(yaw), axis, rng.uniform(0, 0.1, B), rng.uniform(0.5, 2, L), 1e-3, pitch_cs)
    want, got = _both(gait.tilt_by_body, *args)
    assert _same(want, got)
    assert np.count_nonzero(got) > B // 2


def test_the_compiled_centre_of_mass_equals_the_numpy_one_bit_for_bit():
    rng = np.random.default_rng(60)
    L, B = 900, 120
    root, mid, tip = rng.normal(size=(3, L, 3))
    limb_weight = rng.uniform(0.0, 2.0, L)
    body_weight = rng.uniform(0.0, 5.0, B)
    body_weight[:3] = 0.0
    limb_body = np.sort(rng.integers(3, B, L))  # bodies 0-2: no limbs, no weight
    pos = rng.normal(size=(B, 3))
    want, got = _both(gait.centre_of_mass, root, mid, tip, limb_weight, limb_body, body_weight, pos)
    assert _same(want, got)
    assert np.array_equal(got[:3], pos[:3])


@pytest.mark.slow
@pytest.mark.parametrize("ground", ["hills", "steps and rocks"])
def test_the_compiled_foothold_terms_equal_the_numpy_ones_bit_for_bit(ground):
    T = Terrain.hills(20, 0.6, 4.0, seed=2)
    if ground == "steps and rocks":
        T.add_box((1.0, 0.3, 1.0), (1.0, 0.6, 1.0), untraversable=False)
        T.add_sphere((-2.0, 0.0, 0.5), 0.6)
    rng = np.random.default_rng(61)
    n = 1500
    x, z = rng.uniform(-11, 11, (2, n))  # some rings run off the terrain
    y = T.ground_at(x, z)[0]
    reach = rng.uniform(0.3, 1.2, n)
    assert _same(*_both(foothold_score.edge_term, T, x, z, y, reach))
    hips = np.stack([x, y + 0.5, z], -1) + rng.normal(size=(n, 3)) * 0.4
    points = np.stack([x, y, z], -1)
    args = (rng.uniform(0.3, 1.0, n), points, hips, reach, rng.uniform(0, 1, n))
    assert _same(*_both(foothold_score.foothold_product, *args))


def test_the_compiled_distance_equals_the_numpy_norm_of_the_difference_bit_for_bit():
    rng = np.random.default_rng(62)
    a, b = rng.normal(size=(2, 5000, 3)) * rng.uniform(1e-8, 1e8, (5000, 1))
    want, got = _both(vec.distance, a, b)
    assert _same(want, got)
    assert np.array_equal(got, vec.norm(a - b))


def test_the_compiled_row_select_equals_numpys_where():
    rng = np.random.default_rng(69)
    a, b = rng.normal(size=(2, 3000, 3))
    mask = rng.random(3000) < 0.5
    want, got = _both(vec.where_rows, mask, a, b)
    assert _same(want, got) and _same(got, np.where(mask[:, None], a, b))


def test_the_compiled_equality_is_numpys_for_values_shapes_nan_and_signed_zero():
    rng = np.random.default_rng(63)
    a = rng.normal(size=(300, 3, 3))
    cases = [(a, a.copy()), (a, a.reshape(900, 3).copy()), (a, np.where(a > 2.5, a + 1e-16 * a, a))]
    nan = a.copy()
    nan[4, 1, 2] = np.nan
    zero = a.copy()
    zero[0, 0, 0] = 0.0
    signed = zero.copy()
    signed[0, 0, 0] = -0.0
    cases += [(nan, nan.copy()), (zero, signed)]
    for x, y in cases:
        want, got = _both(vec.equal, x, y)
        assert want is got
    assert [vec.equal(x, y) for x, y in cases] == [True, False, False, False, True]


def test_the_compiled_arc_kernels_equal_the_numpy_ones_bit_for_bit():
    rng = np.random.default_rng(64)
    n, S = 700, 33
    lift_off, dest = rng.normal(size=(2, n, 3))
    progress = rng.uniform(-0.2, 1.2, n)  # before, during and after the step
    h = rng.uniform(0.0, 0.3, n)
    assert _same(*_both(arc.arc_point, lift_off, dest, progress, h))
    s = np.arange(S) / (S - 1)
    assert _same(*_both(arc.path_samples, lift_off, dest, s))
    ground = rng.normal(size=(n, S)) * 0.2
    hit = rng.random((n, S)) < 0.9
    path_y = rng.normal(size=(n, S)) * 0.1
    args = (ground, hit, path_y, s, rng.uniform(0.3, 1.0, n), rng.random(n) < 0.5, rng.uniform(0.05, 0.2, n),
            rng.uniform(0.4, 2.0, n), 0.02, 0.06, 0.25, 0.2)
    want, got = _both(arc.clearing_lift, *args)
    assert _same(want, got)
    assert np.mean(got > args[6]) > 0.3  # the ground raised many arcs


def test_the_compiled_turning_terms_equal_the_numpy_ones_bit_for_bit():
    rng = np.random.default_rng(66)
    B, L = 200, 1600
    lb = np.sort(rng.integers(0, B, L))
    omega = rng.normal(size=B)
    omega[:20] = 0.0
    omega[20:25] = -0.0
    speed = np.abs(rng.normal(size=B))
    speed[:10] = 0.0
    radius = rng.uniform(0.0, 1.0, L)
    assert _same(*_both(turning.turn_share, omega, speed, lb, radius))
    ahead = rng.normal(size=B)
    touched = rng.random(B) < 0.7
    want, got = _both(turning.stagger_fade, omega, ahead, speed, touched, lb, radius, 0.5)
    assert _same(want[0], got[0]) and want[1] is got[1] is True
    base, lead = rng.normal(size=(2, L, 3))
    position = rng.normal(size=(B, 3))
    angle = rng.uniform(-0.5, 0.5, L)
    angle[:30] = 0.0
    assert _same(*_both(turning.turn_lead, base, position, lb, lead, angle, rng.uniform(0.1, 0.5, B), 0.75))


def test_the_compiled_limit_tests_equal_the_numpy_ones():
    rng = np.random.default_rng(67)
    n = 3000
    d, lo = rng.uniform(0, 1, (2, n))
    hi = lo + rng.uniform(0, 0.5, n)
    d[:5] = lo[:5]  # on the band's edges: inside
    d[5:10] = hi[5:10]
    want, got = _both(limits.outside_band, d, lo, hi)
    assert _same(want, got) and 0 < got.sum() < n and not got[:10].any()
    root, mid, rest_mid = rng.normal(size=(3, n, 3))
    want, got = _both(limits.outside_cone, root, mid, rest_mid, rng.uniform(-1, 1, n))
    assert _same(want, got) and 0 < got.sum() < n


def test_the_compiled_step_trigger_equals_the_numpy_one_bit_for_bit():
    rng = np.random.default_rng(68)
    L = 4000
    hips = rng.normal(size=(L, 3))
    tip = hips + rng.normal(size=(L, 3)) * 0.5
    target = tip + rng.normal(size=(L, 3)) * 0.2
    reach = rng.uniform(0.5, 1.0, L)
    min_reach = reach * rng.uniform(0.0, 0.4, L)
    want, got = _both(trigger.step_trigger, tip, target, hips, reach, min_reach, rng.uniform(0.1, 0.4, L), 0.15, 0.9)
    assert _same(want, got)
    assert 0.1 < got[2].mean() < 0.9


@pytest.mark.slow
def test_the_compiled_target_placement_equals_the_numpy_one_bit_for_bit():
    rng = np.random.default_rng(70)
    B, L = 150, 1200
    lb = np.sort(rng.integers(0, B, L))
    yaw = rng.uniform(-3, 3, B)
    args = (rng.normal(size=(B, 3)), np.cos(yaw), np.sin(yaw), lb, rng.normal(size=(L, 3)), 0.1 * rng.normal(size=(L, 3)),
            rng.normal(size=L))
    want, got = _both(footing.rest_targets, *args)
    assert _same(want, got)
    hips = got + 0.6 * rng.normal(size=(L, 3))
    lead = 0.3 * rng.normal(size=(L, 3))
    lead[:50] = 0.0
    want, got = _both(footing.led_targets, want, lead, hips, rng.uniform(0.4, 1.0, L))
    assert _same(want, got)


def test_the_compiled_gate_bookkeeping_equals_the_numpy_one():
    rng = np.random.default_rng(71)
    n, N, L = 400, 8, 900
    group = np.sort(rng.integers(0, 60, n))
    slots = rng.integers(-1, L, (n, N))
    rows = np.where(rng.random(n) < 0.8, slots[np.arange(n), rng.integers(0, N, n)], rng.integers(0, L, n))
    rows = np.maximum(rows, 0)
    lifting = rng.random(L) < 0.2
    want, got = _both(schedule.stays_after_claims, slots, rows, group, lifting)
    assert _same(want, got)
    assert 0 < got[0].sum() < got[0].size
    refused = rng.random(n) < 0.3
    want, got = _both(schedule.queue_fronts, refused, got[1])
    assert _same(want, got)
    assert got[0].any() and got[1].any()


def _walk(creature, n, ticks):
    sim, _ = crowd(n, 0, creature=creature)
    states = []
    for _ in range(ticks // 30):
        sim.step(30)
        w = sim.world
        states.append([np.array(a) for a in (
            w.joints, w.body[Transform].position, w.body[Transform].rotation,
            w.limb[TipConstraint].position, w.limb[TipConstraint].planted,
        )])
    sim.close()
    return states


@pytest.mark.slow
@pytest.mark.parametrize(("creature", "n"), [("spider", 12), ("mech_spider", 3), ("alien_crab", 3), ("centipede", 2)])
def test_a_crowd_walks_the_same_bits_on_either_kernels(creature, n):
    want, got = _both(_walk, creature, n, 180)
    assert _same(want, got)


def test_the_switch_takes_only_a_bool_and_restores_itself():
    before = jit.ENABLED
    with pytest.raises(TypeError, match="flag must be a bool, got 1"):
        jit.set_enabled(1)
    with jit.use(not before):
        assert jit.ENABLED is (not before)
        assert jit.backend() == ("numba" if not before else "numpy")
    assert jit.ENABLED is before
