"""The plan-view grid over a mesh ground's instances (ecs_loco.core.mesh.broad): the same answers, bit for bit.

A ground that picks the meshes each query tests by the grid answers every
query as the same ground testing every mesh (``set_broad_phase(False)``, the
reference); the candidate search never leaves out a mesh whose bounds meet the
query box; and the demo's crowd walks on the mesh level tick for tick the same
with the grid and without it.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco import MeshGround  # noqa: E402
from ecs_loco.core.mesh.broad import SCAN_CELLS, build_broad, candidates, unbinned  # noqa: E402
from ecs_loco.core.mesh.shapes import box_mesh, grid_mesh, sphere_mesh  # noqa: E402

from mesh_scenes import assert_walk_alike, demo_crowds, turn  # noqa: E402


def _grounds(seed: int) -> tuple[MeshGround, MeshGround]:
    """Two copies of one seeded level (a bumpy field, walls, raised rocks, a tilted slab, a platform moved once):
    the first picking meshes by the grid, the second testing every mesh."""
    rng = np.random.default_rng(seed)
    heights = rng.uniform(-0.3, 0.3, (41, 41))
    out = []
    for broad in (True, False):
        r = np.random.default_rng(seed + 1)
        g = MeshGround(*grid_mesh(heights, 0.5, -10.0, -10.0), climbable=False, material="grass")
        g.set_broad_phase(broad)
        for _ in range(25):  # untraversable boxes and spheres
            c = np.array([r.uniform(-9, 9), r.uniform(-0.5, 1.0), r.uniform(-9, 9)])
            if r.uniform() < 0.5:
                g.add_mesh(*box_mesh(c, r.uniform(0.2, 1.5, 3), float(r.uniform(0, 360))), untraversable=True)
            else:
                g.add_mesh(*sphere_mesh(c, float(r.uniform(0.2, 0.9))), untraversable=True)
        for _ in range(20):  # walkable raised rocks, some bigger than a cell of the grid
            c = np.array([r.uniform(-9, 9), r.uniform(-0.6, 0.2), r.uniform(-9, 9)])
            g.add_mesh(*sphere_mesh(c, float(r.uniform(0.3, 2.5))), raised=True, material="rock")
        slab = g.add_mesh(*box_mesh(np.zeros(3), np.array([3.0, 0.3, 2.0]), 0.0), raised=True)
        g.set_transform(slab, turn(20.0, 25.0, (2.0, 0.8, -3.0)))
        pad = g.add_mesh(*box_mesh(np.zeros(3), np.array([2.0, 0.2, 2.0]), 0.0), raised=True, moving=True)
        g.set_transform(pad, turn(10.0, 0.0, (-4.0, 0.5, 4.0)))
        out.append(g)
    return out[0], out[1]


def _same(a, b) -> None:
    for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,)):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_query_answers_the_same_bits_with_the_grid_as_testing_every_mesh(seed):
    grid, full = _grounds(10 * seed)
    assert grid._pack().broad.nx > 0 and full._pack().broad.nx == 0
    rng = np.random.default_rng(seed)
    n = 3000
    o = rng.uniform((-11, -1.5, -11), (11, 3.0, 11), (n, 3))
    d = rng.normal(size=(n, 3))
    d[: n // 4, 0] = d[: n // 4, 2] = 0.0  # straight up and down, as the ground's casts are
    d[n // 4: n // 3, 1] = 0.0  # level
    reach = rng.uniform(0.0, 6.0, n)
    reach[::7] = np.inf
    o[5, 0] = np.nan
    for both in (False, True):
        for walls in (False, True):
            for a, b in ((grid.raycast(o, d, reach, both_sides=both, walls=walls),
                          full.raycast(o, d, reach, both_sides=both, walls=walls)),
                         (grid.spherecast(o, d, 0.2, reach, both_sides=both, walls=walls),
                          full.spherecast(o, d, 0.2, reach, both_sides=both, walls=walls))):
                for k in ("hit", "distance", "point", "normal", "mesh", "face"):
                    _same(getattr(a, k), getattr(b, k))
                assert list(a.material) == list(b.material)
    seg_b = o + d * rng.uniform(0.0, 2.0, (n, 1))
    _same(grid.segment_blocked(o, seg_b), full.segment_blocked(o, seg_b))
    x, z, below = o[:, 0], o[:, 2], o[:, 1]
    for q in ("ground_at", "ground_and_field", "height_at", "normal_at"):
        _same(getattr(grid, q)(x, z), getattr(full, q)(x, z))
        _same(getattr(grid, q)(x, z, below=below), getattr(full, q)(x, z, below=below))
    half = rng.uniform(0.0, 3.0, (2, n))
    rect = (x - half[0], x + half[0], z - half[1], z + half[1])
    _same(grid.obstacles_meeting(*rect), full.obstacles_meeting(*rect))
    _same(grid.ground_range_bound(*rect), full.ground_range_bound(*rect))
    _same(grid.surface_under(o), full.surface_under(o))
    up = np.broadcast_to((0.0, 1.0, 0.0), o.shape)
    _same(grid.surface_under(o, up), full.surface_under(o, up))
    assert list(grid.material_at(o)) == list(full.material_at(o))
    _, hit = grid.ground_at(x, z, below=below)
    assert 0 < hit.sum() < n and grid.segment_blocked(o, seg_b).any()


def test_a_mesh_moved_after_packing_is_tested_by_every_query_and_answers_stay_the_same():
    grid, full = _grounds(7)
    rock = grid.mesh_ids[30]
    before = grid._pack().broad
    assert not np.any(before.loose == list(grid.mesh_ids).index(rock))
    rng = np.random.default_rng(3)
    p = rng.uniform((-11, -1.0, -11), (11, 2.0, 11), (2000, 3))
    for step in range(3):
        m = turn(30.0 * step, 0.0, (1.5 * step - 2.0, 0.3, 2.0 - step))
        grid.set_transform(rock, m)
        full.set_transform(rock, m)
        _same(grid.ground_at(p[:, 0], p[:, 2], below=p[:, 1]), full.ground_at(p[:, 0], p[:, 2], below=p[:, 1]))
        _same(grid.segment_blocked(p, p + 0.7), full.segment_blocked(p, p + 0.7))
    after = grid._pack().broad
    assert np.any(after.loose == list(grid.mesh_ids).index(rock)) and after.nx > 0


def _wanted(lo, hi, box) -> set[int]:
    xa, xb, za, zb = box
    return set(np.flatnonzero((lo[:, 0] <= xb) & (hi[:, 0] >= xa) & (lo[:, 2] <= zb) & (hi[:, 2] >= za)).tolist())


@pytest.mark.parametrize("seed", [0, 1])
def test_the_candidates_hold_every_instance_whose_bounds_meet_the_box_once_and_ascending(seed):
    rng = np.random.default_rng(seed)
    count = 300
    lo = rng.uniform(-50.0, 50.0, (count, 3))
    hi = lo + rng.exponential(1.5, (count, 3))
    hi[:3] = lo[:3] + 120.0  # a few covering everything (the base ground)
    loose = rng.uniform(size=count) < 0.05
    lo[7, 0] = np.nan  # bounds that are not finite are never binned
    broad = build_broad(lo, hi, loose)
    assert broad.nx * broad.nz > 1 and 7 in broad.loose
    mark = np.zeros(count, np.int64)
    out = np.empty(count, np.int64)
    for i in range(3000):
        c = rng.uniform(-60.0, 60.0, 2)
        w = rng.exponential(2.0, 2) * (i % 3 != 0)  # a third of them points
        box = (c[0] - w[0], c[0] + w[0], c[1] - w[1], c[1] + w[1])
        m = candidates(*box, count, *broad.arrays(), mark, i + 1, out)
        got = out[:m]
        assert np.all(np.diff(got) > 0)
        assert _wanted(lo, hi, box) <= set(got.tolist())
        assert set(np.flatnonzero(loose).tolist()) <= set(got.tolist())
        if m < count:
            assert 7 in got
    # A box with a NaN side, or one meeting more cells than a scan costs, takes every instance.
    assert candidates(np.nan, 0.0, 0.0, 0.0, count, *broad.arrays(), mark, 10 ** 6, out) == count
    wide = 2 * SCAN_CELLS * broad.cell
    assert candidates(-wide, wide, -wide, wide, count, *broad.arrays(), mark, 10 ** 6 + 1, out) == count
    ref = unbinned(count)
    assert candidates(0.0, 1.0, 0.0, 1.0, count, *ref.arrays(), mark, 10 ** 6 + 2, out) == count
    assert np.array_equal(out, np.arange(count))


def test_the_demo_crowd_walks_the_mesh_level_tick_for_tick_the_same_with_the_grid_and_without():
    worlds = demo_crowds("set_broad_phase")
    assert worlds[0].sim.terrain._pack().broad.nx > 0 and worlds[1].sim.terrain._pack().broad.nx == 0
    assert_walk_alike(worlds, 90)
