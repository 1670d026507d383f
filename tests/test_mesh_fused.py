"""The fused mesh queries (ecs_loco.core.mesh.fused): the same bits as the unfused route, ``set_fused(False)``.

Segment tests in one compiled call, the solids' bounds test and the point
queries through each point's own cell of the plan-view grid, and the down
casts' memo (with a memo of a few slots, so queries take each other's slots)
answer every query as the reference does; a memo belongs to one placement, so
a moved mesh is cast afresh; and the demo's crowd walks the mesh level tick
for tick the same fused and unfused.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco import MeshGround  # noqa: E402
from ecs_loco.core.mesh import fused  # noqa: E402
from ecs_loco.core.mesh.broad import build_broad, candidates, point_candidates  # noqa: E402
from ecs_loco.core.mesh.scene import WALKABLE  # noqa: E402
from ecs_loco.core.mesh.shapes import box_mesh, grid_mesh, sphere_mesh  # noqa: E402

from mesh_scenes import assert_walk_alike, demo_crowds, turn  # noqa: E402


def _ground(seed: int) -> MeshGround:
    """A seeded level whose meshes are all turned about +Y only (so down casts take the plan grids and the memo):
    a bumpy field, untraversable boxes and spheres, raised rocks and boxes, a platform moved once."""
    r = np.random.default_rng(seed)
    g = MeshGround(*grid_mesh(r.uniform(-0.3, 0.3, (41, 41)), 0.5, -10.0, -10.0), climbable=False)
    for _ in range(25):
        c = np.array([r.uniform(-9, 9), r.uniform(-0.5, 1.0), r.uniform(-9, 9)])
        if r.uniform() < 0.5:
            g.add_mesh(*box_mesh(c, r.uniform(0.2, 1.5, 3), float(r.uniform(0, 360))), untraversable=True)
        else:
            g.add_mesh(*sphere_mesh(c, float(r.uniform(0.2, 0.9))), untraversable=True)
    for _ in range(20):
        c = np.array([r.uniform(-9, 9), r.uniform(-0.6, 0.2), r.uniform(-9, 9)])
        if r.uniform() < 0.5:
            g.add_mesh(*sphere_mesh(c, float(r.uniform(0.3, 2.5))), raised=True)
        else:
            g.add_mesh(*box_mesh(c, r.uniform(0.3, 2.0, 3), float(r.uniform(0, 360))), raised=True)
    pad = g.add_mesh(*box_mesh(np.zeros(3), np.array([2.0, 0.2, 2.0]), 0.0), raised=True, moving=True)
    g.set_transform(pad, turn(10.0, 0.0, (-4.0, 0.5, 4.0)))
    return g


def _answers(g: MeshGround, o: np.ndarray, seg_b: np.ndarray) -> list[bytes]:
    x, z, below = o[:, 0], o[:, 2], o[:, 1]
    out = [g.segment_blocked(o, seg_b)]
    for q in ("ground_at", "ground_and_field", "height_at", "normal_at"):
        for kw in ({}, {"below": below}):
            r = getattr(g, q)(x, z, **kw)
            out.extend(r if isinstance(r, tuple) else (r,))
    return [np.asarray(a).tobytes() for a in out]


def _queries(seed: int, n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    """Query points ``(2n, 3)`` (every second half repeating the first's rows, some exactly) and segment ends."""
    rng = np.random.default_rng(seed)
    o = rng.uniform((-11, -1.5, -11), (11, 3.0, 11), (n, 3))
    o = np.concatenate([o, o[rng.integers(0, n, n)]])
    o[5, 0], o[6, 2], o[7, 2], o[8] = np.nan, -0.0, 0.0, (-10.0, 0.0, -10.0)
    d = rng.normal(size=o.shape) * rng.uniform(0.0, 1.5, (len(o), 1)) ** 2
    d[::9] = 0.0  # segments of no length
    d[10, 1] = np.nan
    return o, o + d


@pytest.mark.parametrize("slots", [8, fused.MEMO_SLOTS])
@pytest.mark.parametrize("seed", [0, 1])
def test_fused_queries_answer_the_same_bits_as_the_unfused_route(seed, slots, monkeypatch):
    monkeypatch.setattr(fused, "MEMO_SLOTS", slots)
    g = _ground(seed)
    assert g._pack().level_only(WALKABLE) and g._pack().broad.nx > 0
    o, seg_b = _queries(seed)
    g.set_fused(False)
    want = _answers(g, o, seg_b)
    g.set_fused(True)
    for rows in (slice(None), slice(None, None, -1), slice(None)):  # asked again, the memo answers
        got = _answers(g, o[rows], seg_b[rows])
        g.set_fused(False)
        assert got == _answers(g, o[rows], seg_b[rows])
        g.set_fused(True)
    assert _answers(g, o, seg_b) == want
    assert ("down memo", WALKABLE) in g._pack().facts
    assert np.frombuffer(want[0], bool).any() and not np.frombuffer(want[0], bool).all()


def test_a_moved_mesh_is_cast_afresh_not_answered_from_the_old_placements_memo():
    g, ref = _ground(3), _ground(3)
    ref.set_fused(False)
    o, seg_b = _queries(3, 1500)
    rock = g.mesh_ids[-3]
    for step in range(3):
        m = turn(40.0 * step, 0.0, (1.5 * step - 2.0, 0.2, 2.0 - step))
        g.set_transform(rock, m)
        ref.set_transform(rock, m)
        assert _answers(g, o, seg_b) == _answers(ref, o, seg_b)


def test_a_memo_has_a_power_of_two_slots():
    with pytest.raises(ValueError, match="power of two"):
        fused.memo_table(12)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_points_candidates_hold_every_instance_whose_bounds_hold_it_ascending(seed):
    rng = np.random.default_rng(seed)
    k = 300
    lo = rng.uniform(-20, 20, (k, 3))
    hi = lo + rng.uniform(0.0, 4.0, (k, 3)) ** 2
    loose = rng.uniform(size=k) < 0.1
    b = build_broad(lo, hi, loose)
    out, full = np.empty(k, np.int64), np.empty(k, np.int64)
    mark = np.zeros(k, np.int64)
    pts = np.concatenate([rng.uniform(-22, 22, (3000, 2)), lo[:, [0, 2]], hi[:, [0, 2]]])
    for i, (x, z) in enumerate(pts):
        m = point_candidates(x, z, k, b.x0, b.z0, b.cell, b.nx, b.nz, b.starts, b.items, b.loose, out)
        got = out[:m]
        assert np.all(np.diff(got) > 0)
        inside = np.flatnonzero((lo[:, 0] <= x) & (x <= hi[:, 0]) & (lo[:, 2] <= z) & (z <= hi[:, 2]))
        assert set(inside.tolist()) <= set(got.tolist())
        mf = candidates(x, x, z, z, k, *b.arrays(), mark, i + 1, full)
        assert set(got.tolist()) <= set(full[:mf].tolist())
    assert point_candidates(np.nan, 0.0, k, b.x0, b.z0, b.cell, b.nx, b.nz, b.starts, b.items, b.loose, out) == k


def test_the_demo_crowd_walks_the_mesh_level_tick_for_tick_the_same_fused_and_unfused():
    worlds = demo_crowds("set_fused")
    assert_walk_alike(worlds, 60)
    assert worlds[0].sim.terrain.fused and not worlds[1].sim.terrain.fused
