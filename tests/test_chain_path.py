"""A climbing chain's sections follow the path its head took along the surface, round thin edges too, and saves keep it.

Real meshes built in code (a floor, a wall and a thin slab on it), real esper
worlds through the facade, the reference centipede.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import MeshGround, Simulation, reference_creature
from ecs_loco.components import TipConstraint
from ecs_loco.core.mesh.shapes import box_mesh
from ecs_loco.snapshot import dumps, loads
from ecs_loco.systems.chain_path import ChainPaths
from tests.mesh_scenes import square_floor

pytest.importorskip("numba")

#: A wall block 2.8 m tall (z from 0 to 10) under a climbable slab 0.15 m thick jutting back to z = -3: its top
#: holds the whole chain (7.5 m long) once round the slab's end.
WALL = ((0.0, 1.4, 5.0), (8.0, 2.8, 10.0))
SLAB = ((0.0, 2.875, 3.5), (8.0, 0.15, 13.0))
SLAB_END_Z = -3.0
SLAB_TOP = 2.95
#: Ticks of the thin-edge walk (60 Hz): up the wall, along the underside, round the end, and on over the top
#: until the whole chain has been on the top for about 2 s.
EDGE_TICKS = 1250
#: Every section turns round the slab's end within this (m) of where the head turned (its furthest past the end).
TURN_TOLERANCE = 0.15
#: On the top, walking on: every section's up within this (degrees) of the top's normal, every gap within this
#: (m) of the rest spacing.
TOP_TILT_DEG = 10.0
TOP_GAP_BAND = 0.1
#: Ticks at the end of the walk in which the whole chain walks on over the top.
TOP_TICKS = 60


def _ground() -> MeshGround:
    g = square_floor(20.0, climbable=False)
    for centre, size in (WALL, SLAB):
        g.add_mesh(*box_mesh(np.array(centre), np.array(size), 0.0), climbable=True)
    return g


def _depth_inside(points: np.ndarray) -> np.ndarray:
    """``(n,)`` m how deep each point lies inside the floor, the wall or the slab (0 outside all)."""
    depth = np.maximum(-points[:, 1], 0.0)
    for centre, size in (WALL, SLAB):
        lo, hi = np.array(centre) - 0.5 * np.array(size), np.array(centre) + 0.5 * np.array(size)
        depth = np.maximum(depth, np.maximum(np.min(np.minimum(points - lo, hi - points), axis=1), 0.0))
    return depth


def _centipede(z: float) -> tuple[Simulation, int]:
    sim = Simulation(_ground(), seed=0)
    c = sim.spawn("centipede", x=0.0, z=z, y=1.0)  # on the floor, under the slab or before it
    sim.drive(c, forward=1.0)
    return sim, c


@pytest.mark.slow
def test_a_centipede_walks_round_a_thin_slabs_end_from_its_underside_onto_its_top_and_keeps_going():
    spec = reference_creature("centipede")
    sim, c = _centipede(-3.5)
    sections, ups, tips, goals, planted, joints = [], [], [], [], [], []
    for _ in range(EDGE_TICKS):
        sim.step()
        p = sim.pose(c)
        sections.append(p.sections.copy())
        ups.append(p.section_rotations[:, :, 1].copy())
        tips.append(p.tips.copy())
        goals.append(sim.world.limb[TipConstraint].position.copy())
        planted.append(p.planted.copy())
        joints.append(np.concatenate(p.joints))
    sections, ups, tips, goals, planted, joints = map(np.array, (sections, ups, tips, goals, planted, joints))
    on_top = (sections[:, :, 1] > SLAB_TOP) & (ups[:, :, 1] > 0.9)
    # Every section hangs under the slab, then goes round its end onto its top.
    n = sections.shape[1]
    for s in range(n):
        under = np.flatnonzero((ups[:, s, 1] < -0.9) & (sections[:, s, 1] < SLAB_TOP - 0.3))
        assert under.size > 30, s
        top = np.flatnonzero(on_top[:, s])
        assert top.size > 0 and top[0] > under[0], s
    # Each turns round the end where the head did: it walks no further past the end than the head, give or take
    # the tolerance (walking on hanging until its feet wrapped round, a section went up to 0.9 m past it).
    past = np.where(sections[:, :, 1] > SLAB_TOP - 1.0, SLAB_END_Z - sections[:, :, 2], -np.inf).max(axis=0)
    assert np.all(past <= past[0] + TURN_TOLERANCE), past
    # The whole chain walks on over the top: upright on it, spaced as at rest, the head going on away from the end.
    end = slice(-TOP_TICKS, None)
    assert on_top[end].all()
    assert np.degrees(np.arccos(np.clip(ups[end][:, :, 1], -1.0, 1.0))).max() < TOP_TILT_DEG
    top_gaps = np.linalg.norm(np.diff(sections[end], axis=1), axis=2)
    assert np.abs(top_gaps - spec.section_spacing).max() < TOP_GAP_BAND
    assert sections[-1, 0, 2] - sections[-TOP_TICKS, 0, 2] > 0.5 and sections[-1, -1, 2] > SLAB_END_Z + 1.0
    # The chain holds together along its way: no section within half its spacing of its leader (bunched up
    # under the edge) nor further than a step past it.
    gaps = np.linalg.norm(np.diff(sections, axis=1), axis=2)
    assert gaps.min() > 0.5 * spec.section_spacing
    assert gaps.max() < spec.section_spacing + spec.params["step_size"] + 0.05
    # No leg goes into the slab: planted feet on the surface, drawn feet out of it, no joint more than 3 cm in it
    # (0.45 m when the sections followed their leaders straight across), no legs touching.
    assert _depth_inside(goals[planted]).max() < 1e-6
    assert _depth_inside(tips.reshape(-1, 3)).max() < 0.01
    deepest = _depth_inside(joints.reshape(-1, 3)).max()
    assert deepest < 0.03
    m = sim.metrics(c)
    assert m["limb_contact_ticks"] == 0, m
    # The penetration metric reads the joints' real depth (measured through the slab, it read 0.43 m).
    assert m["penetration_max_m"] == pytest.approx(deepest, abs=1e-6)
    assert np.all(np.isfinite(sections)) and np.all(np.isfinite(tips))


@pytest.fixture(scope="module")
def mid_climb() -> tuple[Simulation, int]:
    """A centipede part way up the wall, its chain on the climb path with a path of its head's way."""
    sim, c = _centipede(-1.0)
    sim.step(150)
    return sim, c


@pytest.mark.slow
def test_a_centipede_saved_mid_climb_continues_along_its_heads_path_bit_for_bit(mid_climb):
    sim, c = mid_climb
    st = sim.world.climb
    assert st.climbing.all() and len(st.paths.paths) == 1  # the chain climbs, with its head's path
    snap = sim.snapshot()
    back = loads(dumps(snap))
    np.testing.assert_array_equal(back["climb"]["path_points"], snap["climb"]["path_points"])
    again = Simulation.from_snapshot(dumps(snap))
    sim.step(30)
    again.step(30)
    for k in ("sections", "tips", "section_rotations"):
        np.testing.assert_array_equal(getattr(again.pose(c), k), getattr(sim.pose(c), k), err_msg=k)
    a, b = again.world.climb.paths.state(), sim.world.climb.paths.state()
    for k in ("ticks", "counts", "points", "ups", "arc"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.slow
def test_a_save_without_chain_paths_still_loads_and_climbs_on(mid_climb):
    sim, c = mid_climb
    old = loads(dumps(sim.snapshot()))
    for k in [k for k in old["climb"] if k.startswith("path_")]:
        del old["climb"][k]  # a save from before chains kept their head's path
    again = Simulation.from_snapshot(old)
    assert again.world.climb.climbing.all() and not again.world.climb.paths.paths
    before = again.pose(c).sections.copy()
    again.step(30)
    assert len(again.world.climb.paths.paths) == 1  # the path starts again through the sections
    after = again.pose(c).sections
    assert np.all(np.isfinite(after)) and np.linalg.norm(after[0] - before[0]) > 0.1


@pytest.mark.slow
@pytest.mark.parametrize("label, change, match", [
    ("arc", lambda p: p["path_arc"].__setitem__(slice(None), p["path_arc"][::-1]), r"path_arc: .*must not decrease"),
    ("counts", lambda p: p.__setitem__("path_counts", p["path_counts"] + 1), r"path_points must have shape"),
    ("ups", lambda p: p["path_ups"].__setitem__((0, slice(None)), 0.0), r"path_ups: .*unit vectors"),
    ("points", lambda p: p["path_points"].__setitem__((0, 0), np.nan), r"path_points must be finite"),
    ("missing", lambda p: p.pop("path_ticks"), r"lacks keys \['path_ticks'\]"),
])
def test_a_saved_chain_path_that_is_wrong_is_refused_by_name(mid_climb, label, change, match):
    sim, _ = mid_climb
    snap = loads(dumps(sim.snapshot()))
    change(snap["climb"])
    with pytest.raises(ValueError, match=match):
        Simulation.from_snapshot(snap)


def test_a_path_is_sampled_and_projected_by_arc_length_round_a_bend():
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    ups = np.array([[0.0, -1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
    path = (pts, ups, np.array([0.0, 1.0, 2.0]))
    point, up, tangent = ChainPaths.sample(path, np.array([0.5, 1.5, 9.0]))
    np.testing.assert_allclose(point, [[0, 0, 0.5], [0, 0.5, 1], [0, 1, 1]])
    np.testing.assert_allclose(tangent, [[0, 0, 1], [0, 1, 0], [0, 1, 0]])
    np.testing.assert_allclose(np.linalg.norm(up, axis=1), 1.0)
    np.testing.assert_allclose(up[1], np.array([0.0, -1.0, 1.0]) / np.sqrt(2.0))
    # A point beside the path is at the arc length of the path's point nearest it.
    s = ChainPaths.project(path, np.array([[0.3, 0.0, 0.25], [0.0, 0.4, 1.2], [5.0, 0.0, -3.0]]))
    np.testing.assert_allclose(s, [0.25, 1.4, 0.0])
