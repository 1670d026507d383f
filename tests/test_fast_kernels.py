"""Kernels written for speed agree with their scalar twins and with the plain versions they replace.

Seeded random inputs; where a fast kernel promises the same bits as a plain one,
the comparison is exact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecs_loco.components import Transform
from ecs_loco.core.chain import place_joints, place_joints_uniform
from ecs_loco.core.frames import body_rotation, transform_rows
from ecs_loco.core.gait import pair_tilt, pair_tilt_cs
from ecs_loco.core.reach import (
    max_fraction_in_annulus,
    max_fraction_outside,
    max_fraction_within,
)
from ecs_loco.core.obstacles import Obstacles
from ecs_loco.core.terrain import Terrain
from ecs_loco.core.vec import dot, norm
from ecs_loco.simulation import Simulation
from ecs_loco.systems.stepping.trigger import outranked


def test_dot_and_norm_match_their_scalar_twins_and_broadcast():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(6, 4, 3))
    b = rng.normal(size=(4, 3))
    got_dot, got_norm = dot(a, b), norm(a)
    assert got_dot.shape == got_norm.shape == (6, 4)
    for i, j in np.ndindex(6, 4):
        assert got_dot[i, j] == pytest.approx(sum(a[i, j, k] * b[j, k] for k in range(3)), abs=1e-12)
        assert got_norm[i, j] == pytest.approx(math.sqrt(sum(a[i, j, k] ** 2 for k in range(3))), abs=1e-12)
    # Other lengths of the last axis, and plain lists, still work.
    assert dot([1.0, 2.0], [3.0, 4.0]) == 11.0
    assert norm([3.0, 4.0, 12.0]) == 13.0


def _outside_scalar(h0, h1, p, r):
    e = [h0[k] - p[k] for k in range(3)]
    f = [h1[k] - h0[k] for k in range(3)]
    a = sum(x * x for x in f)
    b = 2.0 * sum(e[k] * f[k] for k in range(3))
    c = sum(x * x for x in e) - r * r
    if c < 0.0:
        return 1.0 if b > 0.0 else 0.0
    disc = b * b - 4.0 * a * c
    if a <= 1e-18 or disc <= 0.0:
        return 1.0
    t = (-b - math.sqrt(disc)) / (2.0 * a)
    return t if 0.0 <= t <= 1.0 else 1.0


def _within_scalar(h0, h1, p, r):
    e = [h0[k] - p[k] for k in range(3)]
    f = [h1[k] - h0[k] for k in range(3)]
    a = sum(x * x for x in f)
    b = 2.0 * sum(e[k] * f[k] for k in range(3))
    c = sum(x * x for x in e) - r * r
    if c > 0.0:
        return 1.0 if b < 0.0 else 0.0
    if sum((e[k] + f[k]) ** 2 for k in range(3)) - r * r <= 0.0 or a <= 1e-18:
        return 1.0
    t = (-b + math.sqrt(max(b * b - 4.0 * a * c, 0.0))) / (2.0 * a)
    return min(1.0, max(0.0, t))


def test_the_fused_annulus_kernel_is_bit_for_bit_the_minimum_of_the_two_kernels():
    rng = np.random.default_rng(2)
    n = 4000
    h0 = rng.normal(size=(n, 3))
    step = rng.choice([0.0, 1e-10, 0.1, 1.0], size=(n, 1))
    h1 = h0 + rng.normal(size=(n, 3)) * step
    p = rng.normal(size=(n, 3))
    r_min = rng.uniform(0.0, 1.0, n)
    r_max = r_min + rng.uniform(0.0, 2.0, n)
    got = max_fraction_in_annulus(h0, h1, p, r_min, r_max)
    want = np.minimum(max_fraction_within(h0, h1, p, r_max), max_fraction_outside(h0, h1, p, r_min))
    assert np.array_equal(got, want)
    assert 0 < np.count_nonzero(got < 1.0) < n  # both outcomes were exercised


def test_the_annulus_shortcut_for_legs_well_inside_their_band_changes_no_bit():
    # The hot case: most hips move a little with the foot well inside the band (the
    # kernel answers those without the quadratics); some rows sit on the edges.
    rng = np.random.default_rng(4)
    n = 8000
    p = rng.normal(size=(n, 3))
    r_min = rng.uniform(0.1, 0.3, n)
    r_max = r_min + rng.uniform(0.5, 1.0, n)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    edge = rng.random(n)
    radius = np.where(edge < 0.1, r_max * rng.uniform(0.99, 1.01, n),
                      np.where(edge < 0.2, r_min * rng.uniform(0.99, 1.01, n), 0.5 * (r_min + r_max)))
    h0 = p + direction * radius[:, None]
    h1 = h0 + rng.normal(size=(n, 3)) * 0.02
    got = max_fraction_in_annulus(h0, h1, p, r_min, r_max)
    want = np.minimum(max_fraction_within(h0, h1, p, r_max), max_fraction_outside(h0, h1, p, r_min))
    assert np.array_equal(got, want)
    assert 0.5 < np.mean(got == 1.0) < 1.0  # the shortcut ran, and the quadratics too


def test_the_within_shortcut_for_moves_that_stay_inside_changes_no_bit_against_the_scalar_twin():
    rng = np.random.default_rng(5)
    n = 3000
    p = rng.normal(size=(n, 3))
    radius = rng.uniform(0.5, 1.5, n)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    h0 = p + direction * (radius * np.where(rng.random(n) < 0.8, 0.6, rng.uniform(0.95, 1.05, n)))[:, None]
    h1 = h0 + rng.normal(size=(n, 3)) * 0.05
    got = max_fraction_within(h0, h1, p, radius)
    for i in range(n):
        want = _within_scalar(h0[i].tolist(), h1[i].tolist(), p[i].tolist(), radius[i])
        assert got[i] == pytest.approx(want, abs=1e-9)
    assert 0.5 < np.mean(got == 1.0) < 1.0


def test_the_fused_annulus_kernel_matches_its_scalar_twin():
    rng = np.random.default_rng(3)
    n = 500
    p = rng.normal(size=(n, 3))
    h0 = p + rng.uniform(-1.5, 1.5, (n, 3))
    h1 = h0 + rng.uniform(-1.0, 1.0, (n, 3))
    r_min = rng.uniform(0.2, 0.8, n)
    r_max = r_min + rng.uniform(0.2, 1.2, n)
    got = max_fraction_in_annulus(h0, h1, p, r_min, r_max)
    for i in range(n):
        a, b, q = h0[i].tolist(), h1[i].tolist(), p[i].tolist()
        want = min(_within_scalar(a, b, q, r_max[i]), _outside_scalar(a, b, q, r_min[i]))
        assert got[i] == pytest.approx(want, abs=1e-9)


def _random_layout(rng, L, J, mid):
    """Random chains of one layout: root, mid, tip, inner slots and their segment-frame coordinates."""
    root = rng.normal(size=(L, 3))
    mid_p = root + rng.normal(size=(L, 3))
    tip = mid_p + rng.normal(size=(L, 3))
    tip[:3] = root[:3] + 2.0 * (mid_p[:3] - root[:3])  # three straight legs take the fallback normal
    slots = np.array([q for q in range(1, J - 1) if q != mid], np.int64)
    segments = (slots > mid).astype(np.int64)
    local = rng.normal(size=(L, len(slots), 3))
    return root, mid_p, tip, slots, segments, local


@pytest.mark.parametrize(("J", "mid"), [(3, 1), (4, 1), (4, 2), (6, 2)])
def test_uniform_joint_placement_is_bit_for_bit_the_general_one(J, mid):
    rng = np.random.default_rng(4 + J + mid)
    L = 50
    root, mid_p, tip, slots, segments, local = _random_layout(rng, L, J, mid)
    fallback = rng.normal(size=(L, 3))
    got = place_joints_uniform(root, mid_p, tip, mid, J, slots, segments, local, fallback)
    Q = len(slots)
    want = place_joints(root, mid_p, tip, np.full(L, mid), J, np.repeat(np.arange(L), Q), np.tile(slots, L),
                        np.tile(segments, L), local.reshape(-1, 3), fallback)
    assert np.array_equal(got, want)
    called = []
    got2 = place_joints_uniform(root, mid_p, tip, mid, J, slots, segments, local,
                                lambda rows: called.append(rows) or fallback[rows])
    assert np.array_equal(got2, got)
    if Q:
        assert called[0].tolist() == [0, 1, 2]


def _place_scalar(r, m, t, mid, J, slots, segments, local, fb):
    def sub(a, b):
        return [a[k] - b[k] for k in range(3)]

    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    def unit(v):
        n = math.sqrt(sum(x * x for x in v))
        return [x / max(n, 1e-12) for x in v], n

    n, n_len = unit(cross(sub(m, r), sub(t, m)))
    if n_len <= 1e-9:
        n = list(fb)
    out = [list(t) for _ in range(J)]
    out[0], out[mid] = list(r), list(m)
    for q, seg, (a, b, c) in zip(slots, segments, local):
        s0, s1 = (r, m) if seg == 0 else (m, t)
        u, _ = unit(sub(s1, s0))
        v = cross(n, u)
        out[q] = [s0[k] + a * u[k] + b * v[k] + c * n[k] for k in range(3)]
    return out


def test_uniform_joint_placement_matches_its_scalar_twin():
    rng = np.random.default_rng(5)
    L, J, mid = 40, 5, 2
    root, mid_p, tip, slots, segments, local = _random_layout(rng, L, J, mid)
    fallback = rng.normal(size=(L, 3))
    got = place_joints_uniform(root, mid_p, tip, mid, J, slots, segments, local, fallback)
    for i in range(L):
        want = _place_scalar(root[i].tolist(), mid_p[i].tolist(), tip[i].tolist(), mid, J, slots.tolist(),
                             segments.tolist(), local[i].tolist(), fallback[i].tolist())
        np.testing.assert_allclose(got[i], want, atol=1e-12)


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_pair_tilt_from_given_sines_is_bit_for_bit_pair_tilt(axis):
    rng = np.random.default_rng(6)
    n = 300
    a, b = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    b[:10, [0, 2]] = a[:10, [0, 2]]  # no spread: level
    yaw, pitch = rng.uniform(-4, 4, n), rng.uniform(-1, 1, n)
    threshold = rng.uniform(0.0, 0.5, n)
    for p in (None, pitch):
        want = pair_tilt(a, b, yaw, axis, threshold, p)
        pcs = None if p is None else (np.cos(p), np.sin(p))
        got = pair_tilt_cs(a, b, np.cos(yaw), np.sin(yaw), axis, threshold, pcs)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    with pytest.raises(ValueError, match="axis"):
        pair_tilt_cs(a, b, np.cos(yaw), np.sin(yaw), "yaw", threshold)


def test_one_cell_lookup_gives_the_ground_height_and_normal_of_the_separate_queries():
    rng = np.random.default_rng(7)
    t = Terrain.from_heights(rng.uniform(-1.0, 1.0, (17, 23)), cell_size=0.5)
    t.add_box([0.5, 0.2, 0.3], [1.0, 1.0, 1.5], yaw_deg=20.0, untraversable=False)
    t.add_sphere([-1.0, 0.0, -1.0], 0.8)
    x = rng.uniform(-7.0, 7.0, (40, 5))
    z = rng.uniform(-6.0, 6.0, (40, 5))
    ground, hit, field, normal = t.ground_and_field(x, z)
    g2, h2 = t.ground_at(x, z)
    assert np.array_equal(ground, g2) and np.array_equal(hit, h2)
    assert np.array_equal(field, t.height_at(x, z))
    assert np.array_equal(normal, t.normal_at(x, z))
    assert np.any(ground > field) and not hit.all()  # obstacles and the edge were both sampled


def test_a_terrain_knows_whether_anything_can_block_a_segment():
    t = Terrain.flat(10.0)
    assert not t.can_block()
    t.add_box([0, 0, 0], [1, 1, 1], untraversable=False)
    assert not t.can_block()
    t.add_sphere([2, 0, 2], 0.5, untraversable=True)
    assert t.can_block()


def test_remembered_hips_and_rotations_follow_every_change_of_the_pose():
    sim = Simulation(Terrain.hills(40.0, amplitude=1.0, wavelength=10.0, seed=1), record_metrics=False)
    for k in range(3):
        sim.drive(sim.spawn("spider", x=4.0 * k - 4.0, heading_deg=40.0 * k), forward=1.0, turn=0.2)
    sim.step(5)
    w = sim.world
    T = w.body[Transform]
    with sim._active():
        first = w.poses.hips()
        assert np.array_equal(first, transform_rows(T.rotation, T.position, w.limb_body, w.rest_root))
        assert w.poses.hips() is first  # the same pose: remembered
        with pytest.raises(ValueError):
            first[0, 0] = 1.0  # shared results are read-only
        T.position[1, 0] += 0.25  # a change in place is seen
        moved = w.poses.hips()
        assert np.array_equal(moved, transform_rows(T.rotation, T.position, w.limb_body, w.rest_root))
        assert not np.array_equal(moved, first)
        R = w.poses.rotation(T.yaw, T.pitch + 0.1, T.roll)
        assert np.array_equal(R, body_rotation(T.yaw, T.pitch + 0.1, T.roll))
        T.yaw[0] += 0.5
        assert np.array_equal(w.poses.rotation(T.yaw, T.pitch + 0.1, T.roll), body_rotation(T.yaw, T.pitch + 0.1, T.roll))
    # A repack (a fourth spider) forgets everything: the rows mean other limbs now.
    sim.spawn("spider", x=8.0)
    with sim._active():
        assert w.sync()
        T = w.body[Transform]
        assert np.array_equal(w.poses.hips(), transform_rows(T.rotation, T.position, w.limb_body, w.rest_root))
        assert w.poses.hips().shape == (32, 3)
    sim.close()


def test_only_candidates_are_outranked_as_the_dense_rule_says():
    sim = Simulation(Terrain.flat(40.0), record_metrics=False)
    for k in range(4):
        sim.spawn("spider", x=4.0 * k - 6.0)
    sim.step(1)
    w = sim.world
    rng = np.random.default_rng(8)
    nb = w.conflicts
    rows = np.arange(w.L)
    for _ in range(20):
        cand = rng.random(w.L) < 0.4
        claim = rng.choice([0.5, 1.0, 1.5], w.L)  # ties too
        o = np.maximum(nb, 0)
        beats = (claim[o] > claim[:, None]) | ((claim[o] == claim[:, None]) & (o < rows[:, None]))
        dense = np.any((nb >= 0) & cand[o] & beats, axis=1)
        assert np.array_equal(outranked(w, cand, claim), dense & cand)
    sim.close()


def _arc_blocked_reference(w, angles):
    """ArcLimit as first written: a sine and cosine per sample."""
    from ecs_loco.components import AwarenessCircle, Body

    T = w.body[Transform]
    pos, yaw = T.position, T.yaw
    ang = yaw[:, None] + angles[None, :]
    r = w.body[AwarenessCircle].radius[:, None]
    sx = pos[:, 0:1] + r * np.sin(ang)
    sz = pos[:, 2:3] + r * np.cos(ang)
    g0, _ = w.terrain.ground_at(pos[:, 0], pos[:, 2])
    g, hit = w.terrain.ground_at(sx, sz)
    blocked = ~hit | (np.abs(g - g0[:, None]) > w.max_chain[:, None])
    probe = w.tuning.arc_limit.probe_height * w.body[Body].ride_height
    a = np.stack(np.broadcast_arrays(pos[:, 0:1], (g0 + probe)[:, None], pos[:, 2:3]), axis=-1)
    b = np.stack([sx, g + probe[:, None], sz], axis=-1)
    return blocked | w.terrain.segment_blocked(a, b)


def _arc_limit_and_reference(sim) -> tuple[np.ndarray, np.ndarray]:
    """After two ticks, ArcLimit run once more: its blocked arcs and per-sample probing's, each ``(bodies, samples)``
    bool; the simulation is closed."""
    from ecs_loco.components import AwarenessCircle
    from ecs_loco.systems.arc_limit import ArcLimit

    sim.step(2)
    w = sim.world
    system = next(s for s in sim.systems if isinstance(s, ArcLimit))
    with sim.esper_world():
        system.run(w)
    got = w.body[AwarenessCircle].blocked.copy()
    want = _arc_blocked_reference(w, system._angles)
    sim.close()
    return got, want


@pytest.mark.parametrize("walls", [False, True])
def test_arc_limit_probes_by_angle_sums_block_what_a_sine_per_sample_blocks(walls):
    heights = np.zeros((41, 41))
    heights[:, 25:] = -3.0  # a cliff deeper than a spider's legs
    t = Terrain.from_heights(heights, cell_size=0.5)
    if walls:
        t.add_box([8.0, 0.5, 10.0], [1.0, 1.0, 4.0], untraversable=True)
    sim = Simulation(t, record_metrics=False)
    rng = np.random.default_rng(9)
    for _ in range(12):
        sim.spawn("spider", x=float(rng.uniform(7, 11.5)), z=float(rng.uniform(4, 16)),
                  heading_deg=float(rng.uniform(0, 360)))
    got, want = _arc_limit_and_reference(sim)
    assert np.array_equal(got, want)
    assert got.any() and not got.all()


def test_transforming_several_point_sets_at_once_is_bit_for_bit_one_at_a_time():
    from ecs_loco.core.frames import transform_rows_many

    rng = np.random.default_rng(10)
    R = body_rotation(rng.uniform(-3, 3, 20), rng.uniform(-1, 1, 20), rng.uniform(-1, 1, 20))
    p = rng.normal(size=(20, 3))
    index = np.sort(rng.integers(0, 20, 90))
    vs = [rng.normal(size=(90, 3)) for _ in range(3)]
    got = transform_rows_many(R, p, index, vs)
    assert len(got) == 3
    for g, v in zip(got, vs):
        assert np.array_equal(g, transform_rows(R, p, index, v))
        for i in range(90):  # and the scalar twin: p + R @ v per row
            b = index[i]
            want = [p[b][r] + sum(R[b][r][c] * v[i][c] for c in range(3)) for r in range(3)]
            np.testing.assert_allclose(g[i], want, atol=1e-12)


def _range_scalar(t, x0, x1, z0, z1, n=9):
    """Highest minus lowest ground on an n x n grid of points of a rectangle, plus its corners' cells."""
    hs = [float(t.ground_at(np.array([x]), np.array([z]))[0][0])
          for x in np.linspace(x0, x1, n) for z in np.linspace(z0, z1, n)]
    return max(hs) - min(hs)


@pytest.mark.slow
def test_the_ground_range_bound_is_never_below_the_ground_s_actual_range():
    rng = np.random.default_rng(11)
    t = Terrain.from_heights(rng.uniform(-1.0, 1.0, (70, 90)), cell_size=0.25)
    x0 = rng.uniform(-1.0, 22.0, 300)
    z0 = rng.uniform(-1.0, 17.0, 300)
    w = rng.uniform(0.0, 4.0, 300)
    bound = t.ground_range_bound(x0, x0 + w, z0, z0 + w)
    finite = np.isfinite(bound)
    assert 0 < finite.sum() < len(bound)  # both outcomes: inside and near or over the edge
    for i in np.flatnonzero(finite):
        assert bound[i] >= _range_scalar(t, x0[i], x0[i] + w[i], z0[i], z0[i] + w[i]) - 1e-12
    # Outside the footprint nothing is promised.
    assert np.isinf(t.ground_range_bound(-2.0, 1.0, 3.0, 4.0))
    # Walkable obstacles raise the ground up to their tops: the bound still holds, and grows.
    t.add_box([5.0, 0.0, 5.0], [1.0, 3.0, 1.0], untraversable=False)
    t.add_sphere([12.0, 0.5, 9.0], 1.5)
    with_obstacles = t.ground_range_bound(x0, x0 + w, z0, z0 + w)
    assert np.array_equal(np.isfinite(with_obstacles), finite) and np.all(with_obstacles[finite] >= bound[finite])
    assert np.any(with_obstacles[finite] > bound[finite])
    for i in np.flatnonzero(finite):
        assert with_obstacles[i] >= _range_scalar(t, x0[i], x0[i] + w[i], z0[i], z0[i] + w[i]) - 1e-12


def test_the_ground_range_bound_is_tight_on_flat_ground_and_matches_a_plain_tile_scan():
    t = Terrain.flat(30.0)
    assert t.ground_range_bound(-1.5, 1.5, -1.5, 1.5) == 0.0
    rng = np.random.default_rng(12)
    h = rng.uniform(-2.0, 2.0, (50, 40))
    t = Terrain.from_heights(h, cell_size=0.5)
    T = t._field.tile_cells()
    # The tile that holds cell (k, j) spans samples [tile*T, tile*T + T] along each axis.
    lo, hi = t._field.tiles()
    for k, j in [(0, 0), (17, 5), (48, 38), (8, 8), (31, 15), (7, 9)]:
        tk, tj = k // T, j // T
        block = h[tk * T : tk * T + T + 1, tj * T : tj * T + T + 1]
        assert lo[tk, tj] == block.min() and hi[tk, tj] == block.max()


def _assert_arc_limit_is_the_reference_and_skips_some(sim) -> None:
    """ArcLimit's blocked arcs equal per-sample probing, and some bodies have none while others do."""
    got, want = _arc_limit_and_reference(sim)
    assert np.array_equal(got, want)
    assert got.any(axis=1).sum() > 0 and (~got.any(axis=1)).sum() > 0


def test_arc_limit_skips_only_bodies_that_nothing_could_block_in_a_crowd_around_a_pit():
    rng = np.random.default_rng(13)
    heights = rng.uniform(0.0, 0.3, (81, 81))
    heights[30:50, 30:50] -= 3.0  # a pit deeper than a spider's legs, in rolling ground
    sim = Simulation(Terrain.from_heights(heights, cell_size=0.5), record_metrics=False)
    for _ in range(60):
        sim.spawn("spider", x=float(rng.uniform(3, 37)), z=float(rng.uniform(3, 37)),
                  heading_deg=float(rng.uniform(0, 360)))
    _assert_arc_limit_is_the_reference_and_skips_some(sim)


def _many_obstacles(seed: int) -> Terrain:
    rng = np.random.default_rng(seed)
    t = Terrain.hills(60.0, amplitude=0.5, wavelength=9.0, seed=seed)
    for _ in range(70):
        c = [float(rng.uniform(-28, 28)), float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-28, 28))]
        t.add_sphere(c, float(rng.uniform(0.2, 1.5)), untraversable=bool(rng.random() < 0.5))
        size = rng.uniform(0.2, 6.0, 3)
        t.add_box(c[::-1], size.tolist(), yaw_deg=float(rng.uniform(0, 360)), untraversable=bool(rng.random() < 0.5))
    return t


def _without_grids(t: Terrain) -> Terrain:
    plain = Terrain.from_heights(t.heights, t.cell_size, t.origin)
    plain._obstacles = Obstacles(t.obstacles.copy())
    for pack in plain._obstacles.packs():
        pack.grid = None
    return plain


def test_the_obstacle_grid_gives_exactly_the_all_pairs_candidates_in_the_same_order():
    from ecs_loco.core import obstacles as tm

    t = _many_obstacles(21)
    rng = np.random.default_rng(22)
    n = 3000
    x, z = rng.uniform(-35, 35, n), rng.uniform(-35, 35, n)
    x[:5] = np.nan
    a = np.stack([x, rng.uniform(-1, 2, n), z])
    # Segment lengths from nothing to longer than several grid cells.
    b = a + rng.normal(0, 1, (3, n)) * rng.choice([0.0, 0.5, 3.0, 12.0], n)
    b[0, 5:8] = np.inf  # unbounded segments
    b[2, 8] = -np.inf
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    packs = list(t._obstacles.packs())
    assert all(p.grid is not None for p in packs)
    for pack in packs:
        for got, want in ((pack.grid.point_pairs(x, z), tm._footprint_pairs_all(x, z, pack)),
                          (tm._segment_pairs(lo, hi, pack), tm._segment_pairs_all(lo, hi, pack))):
            assert len(want[0]) > 0
            assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_terrain_queries_are_bit_for_bit_the_same_with_and_without_obstacle_grids():
    t = _many_obstacles(23)
    plain = _without_grids(t)
    rng = np.random.default_rng(24)
    x, z = rng.uniform(-31, 31, 5000), rng.uniform(-31, 31, 5000)
    for got, want in zip(t.ground_at(x, z), plain.ground_at(x, z)):
        assert np.array_equal(got, want)
    a = np.stack([x, rng.uniform(-1, 2, 5000), z], axis=-1)
    b = a + rng.normal(0, 2.0, a.shape)
    blocked = t.segment_blocked(a, b)
    assert np.array_equal(blocked, plain.segment_blocked(a, b)) and 0 < blocked.sum() < len(blocked)


@pytest.mark.slow
def test_obstacles_meeting_a_rectangle_match_a_scan_of_every_obstacle():
    t = _many_obstacles(25)
    rng = np.random.default_rng(26)
    x0, z0, w = rng.uniform(-32, 30, 400), rng.uniform(-32, 30, 400), rng.uniform(0, 3, 400)
    top, wall = t.obstacles_meeting(x0, x0 + w, z0, z0 + w)
    obs = t.obstacles
    for i in range(400):
        meets = []
        for o in obs:
            if o["kind"] == "sphere":
                ext = np.array([o["radius"], o["radius"]])
            else:
                c, s_ = abs(np.cos(np.radians(o["yaw_deg"]))), abs(np.sin(np.radians(o["yaw_deg"])))
                hx, hz = o["size"][0] / 2, o["size"][2] / 2
                ext = np.array([c * hx + s_ * hz, s_ * hx + c * hz])
            cx, cz = o["center"][0], o["center"][2]
            hit = (x0[i] <= cx + ext[0] + 1e-12) and (x0[i] + w[i] >= cx - ext[0] - 1e-12) and \
                  (z0[i] <= cz + ext[1] + 1e-12) and (z0[i] + w[i] >= cz - ext[1] - 1e-12)
            meets.append(hit)
        meets = np.array(meets)
        walk = meets & ~obs["untraversable"]
        tops = obs["center"][:, 1] + np.where(obs["kind"] == "sphere", obs["radius"], obs["size"][:, 1] / 2)
        assert wall[i] == bool((meets & obs["untraversable"]).any())
        assert top[i] == pytest.approx(tops[walk].max() if walk.any() else -np.inf)


def test_arc_limit_skips_only_bodies_that_nothing_could_block_among_rocks_and_walls():
    rng = np.random.default_rng(27)
    heights = rng.uniform(0.0, 0.3, (81, 81))
    heights[30:50, 30:50] -= 3.0  # a pit deeper than a spider's legs
    t = Terrain.from_heights(heights, cell_size=0.5)
    for _ in range(30):
        t.add_sphere([float(rng.uniform(2, 38)), 0.0, float(rng.uniform(2, 38))], float(rng.uniform(0.2, 0.6)))
    t.add_box([8.0, 0.5, 30.0], [1.0, 1.5, 6.0], untraversable=True)
    t.add_sphere([30.0, 0.5, 8.0], 0.8, untraversable=True)
    sim = Simulation(t, record_metrics=False)
    for _ in range(60):
        try:
            sim.spawn("spider", x=float(rng.uniform(3, 37)), z=float(rng.uniform(3, 37)),
                      heading_deg=float(rng.uniform(0, 360)))
        except ValueError:
            pass
    _assert_arc_limit_is_the_reference_and_skips_some(sim)


def _random_legs(rng, n, m, S, K, J):
    """``(a, ra, b, rb, allowed, row)`` for ``excess_overlap``: ``m`` stepping legs of ``n`` bodies of ``K + 1``
    legs, ``S`` moments, ``J`` joints. Hips close together, feet spread, so some pairs touch, some nearly, most
    not."""
    hips = rng.normal(size=(n, K + 1, 1, 1, 3)) * 0.6
    legs = hips + np.cumsum(rng.normal(size=(n, K + 1, S, J, 3)) * 0.25, axis=-2)
    row = rng.integers(0, n, m)
    a = legs[row, 0] + rng.normal(size=(m, S, J, 3)) * 0.05
    b = legs[:, 1:]
    ra, rb = rng.uniform(0.01, 0.05, (n, J - 1)), rng.uniform(0.01, 0.05, (n, K, J - 1))
    allowed = rng.uniform(-0.03, 0.04, (n, K))
    return a, ra, b, rb, allowed, row


def test_the_pruned_worst_overlap_equals_measuring_every_pair_of_legs_bit_for_bit():
    from ecs_loco.core import jit
    from ecs_loco.core.clearance import chain_depth, excess_overlap

    rng = np.random.default_rng(19)
    n, m, S, K, J = 80, 240, 9, 7, 4
    a, ra, b, rb, allowed, row = _random_legs(rng, n, m, S, K, J)
    allowed[:, -1] = np.inf  # a creature with fewer legs: the padded partner
    with jit.use(False):
        every = (chain_depth(a[:, None], ra[row][:, None, None], b[row], rb[row][:, :, None])
                 - allowed[row][..., None]).max(axis=(1, 2))
        want = np.where(every > 0.0, every, 0.0)
        got = excess_overlap(a, ra, b, rb, allowed, row)
    assert 0.2 < np.mean(want > 0.0) < 0.8  # both clear and overlapping steps are measured
    assert got.tobytes() == want.tobytes()
    if jit.AVAILABLE:
        with jit.use(True):
            assert excess_overlap(a, ra, b, rb, allowed, row).tobytes() == want.tobytes()
    with pytest.raises(ValueError, match=r"row must be integers in \[0, 80\)"):
        excess_overlap(a, ra, b, rb, allowed, row + n)
    with pytest.raises(ValueError, match="excess_overlap needs"):
        excess_overlap(a, ra, b, rb, allowed[:, :-1], row)


def test_a_worst_overlap_asked_only_whether_clear_gives_zero_or_inf_where_the_exact_one_gives_zero_or_more():
    from ecs_loco.core import jit
    from ecs_loco.core.clearance import excess_overlap

    rng = np.random.default_rng(23)
    n, m, S, K, J = 40, 200, 9, 7, 4
    a, ra, b, rb, allowed, row = _random_legs(rng, n, m, S, K, J)
    exact = rng.random(m) < 0.5
    for on in [False, True] if jit.AVAILABLE else [False]:
        with jit.use(on):
            want = excess_overlap(a, ra, b, rb, allowed, row)
            got = excess_overlap(a, ra, b, rb, allowed, row, exact)
        assert 0.2 < np.mean(want > 0.0) < 0.8
        assert got[exact].tobytes() == want[exact].tobytes()
        assert np.array_equal(got[~exact], np.where(want[~exact] > 0.0, np.inf, 0.0))
        # The moments after landing and the rest, measured apart against the one array of the other legs.
        first = excess_overlap(a[:, [8]], ra, b, rb, allowed, row, exact, np.array([8]))
        rest = excess_overlap(a[:, :8], ra, b, rb, allowed, row, exact, np.arange(8))
        assert np.maximum(first, rest)[exact].tobytes() == want[exact].tobytes()
    with pytest.raises(ValueError, match="exact must be None or bool"):
        excess_overlap(a, ra, b, rb, allowed, row, exact.astype(int))
    with pytest.raises(ValueError, match=r"moments must be \(S,\) integers"):
        excess_overlap(a[:, :2], ra, b, rb, allowed, row, exact, np.array([0, 9]))


def test_each_partners_overlap_is_the_worst_overlap_measured_against_that_partner_alone():
    from ecs_loco.core.clearance import excess_overlap, partner_overlap

    rng = np.random.default_rng(23)
    n, m, S, K, J = 12, 30, 5, 4, 4
    a, ra, b, rb, allowed, row = _random_legs(rng, n, m, S, K, J)
    allowed[0, 1] = np.inf
    got = partner_overlap(a, ra[row], b[row], rb[row], allowed[row])
    assert got.shape == (m, K)
    for k in range(K):
        alone = np.full_like(allowed, np.inf)
        alone[:, k] = allowed[:, k]
        want = excess_overlap(a, ra, b, rb, alone, row)
        # excess_overlap keeps only the part past zero.
        np.testing.assert_allclose(np.maximum(got[:, k], 0.0), want, rtol=0, atol=1e-12)
    assert np.all(got[row == 0, 1] == -np.inf)
    assert (got > 0.0).any() and (got < 0.0).any()
    with pytest.raises(ValueError, match="partner_overlap"):
        partner_overlap(a, ra[row], b[row][:, :, :-1], rb[row], allowed[row])
