"""The nearest face of a mesh ground, and the penetration metric it gives on a thin slab.

Real meshes built in code (a floor and a slab 0.15 m thick), checked against
the exact distance to a box; a real world through the facade for the metric.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import MeshGround, Simulation
from ecs_loco.components import Transform
from ecs_loco.core.mesh.shapes import box_mesh
from ecs_loco.metrics_ground import joint_depth, surface_depth

pytest.importorskip("numba")

FLOOR = np.array([[-20, 0, -20], [20, 0, -20], [20, 0, 20], [-20, 0, 20]], float)
SLAB_CENTRE, SLAB_SIZE = np.array([0.0, 2.875, -0.5]), np.array([8.0, 0.15, 5.0])


def _slab_ground() -> MeshGround:
    g = MeshGround(FLOOR, [[0, 2, 1], [0, 3, 2]])
    g.add_mesh(*box_mesh(SLAB_CENTRE, SLAB_SIZE, 0.0))
    return g


def _box_reference(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(distance, inside)``: the exact distance of each point to the box's surface, and whether it is inside."""
    outside = np.linalg.norm(np.maximum(np.maximum(lo - points, points - hi), 0.0), axis=1)
    inside_depth = np.min(np.minimum(points - lo, hi - points), axis=1)
    inside = inside_depth > 0.0
    return np.where(inside, inside_depth, outside), inside


def test_the_nearest_face_of_a_thin_slab_is_its_exact_distance_and_inside_means_behind_it():
    g = MeshGround(*box_mesh(SLAB_CENTRE, SLAB_SIZE, 0.0))
    rng = np.random.default_rng(3)
    lo, hi = SLAB_CENTRE - 0.5 * SLAB_SIZE, SLAB_CENTRE + 0.5 * SLAB_SIZE
    # Points about the slab, many inside it (it is thin: most by its faces), some by its edges and corners.
    pts = rng.uniform(lo - 0.5, hi + 0.5, (3000, 3))
    pts[:1000, 1] = rng.uniform(lo[1], hi[1], 1000)
    want, inside = _box_reference(pts, lo, hi)
    near = g.nearest_surface(pts)
    np.testing.assert_allclose(near.distance, want, atol=1e-9)
    np.testing.assert_array_equal(near.behind, inside)
    np.testing.assert_allclose(np.linalg.norm(near.point - pts, axis=1), want, atol=1e-9)
    assert inside.sum() > 900 and (near.mesh == 0).all()
    # Within a reach: nothing further counts.
    short = g.nearest_surface(pts, 0.05)
    far = want > 0.05
    assert np.isinf(short.distance[far]).all() and not short.behind[far].any() and (short.mesh[far] == -1).all()
    np.testing.assert_allclose(short.distance[~far], want[~far], atol=1e-9)


def test_the_nearest_face_follows_a_moved_mesh():
    g = _slab_ground()
    m = 1
    M = np.eye(4)
    c, s = np.cos(0.4), np.sin(0.4)
    M[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]  # turned about +Y
    M[:3, 3] = [1.0, 0.5, -2.0]
    g.set_transform(m, M)
    rng = np.random.default_rng(5)
    local = rng.uniform(SLAB_CENTRE - SLAB_SIZE, SLAB_CENTRE + SLAB_SIZE, (500, 3))
    world = local @ M[:3, :3].T + M[:3, 3]
    want, inside = _box_reference(local, SLAB_CENTRE - 0.5 * SLAB_SIZE, SLAB_CENTRE + 0.5 * SLAB_SIZE)
    near = g.nearest_surface(world, walls=False)
    slab = (near.mesh == m)
    # The floor is the nearer face for a few points beside the slab; every other point is measured on the slab.
    floor_d = np.abs(world[:, 1])
    np.testing.assert_allclose(near.distance, np.minimum(want, floor_d), atol=1e-9)
    np.testing.assert_array_equal(near.behind[slab], inside[slab])
    assert slab.sum() > 400


@pytest.mark.parametrize("points, distance, match", [
    (np.zeros((2, 2)), 1.0, "points must be finite with shape"),
    (np.array([[0.0, np.nan, 0.0]]), 1.0, "points must be finite"),
    (np.zeros((2, 3)), -1.0, "max_distance must be >= 0"),
    (np.zeros((2, 3)), "far", "max_distance must be numeric"),
])
def test_a_nearest_face_query_with_bad_arguments_is_refused_by_name(points, distance, match):
    with pytest.raises(ValueError, match=match):
        _slab_ground().nearest_surface(points, distance)


def test_the_penetration_metric_reads_a_joint_by_a_thin_slabs_far_face_at_its_real_depth():
    sim = Simulation(_slab_ground(), seed=0)
    sim.spawn("spider", x=0.0, z=-2.0)
    sim.step()
    w = sim.world
    L = w.L
    assert L == 8
    T = w.body[Transform]
    # The body hangs head down 0.3 m under the slab, as a climber on its underside does.
    T.position[:] = (0.0, 2.5, -2.0)
    T.rotation[:] = np.diag([-1.0, -1.0, 1.0])
    top = SLAB_CENTRE[1] + 0.5 * SLAB_SIZE[1]
    joints = np.repeat(T.position[w.limb_body][:, None], 3, axis=1)
    # Each leg's last joint lies inside the slab 2 cm under its top face (13 cm over its underside: reached
    # round the slab's end), or 1 cm over the top (outside), or 3 cm under the floor.
    joints[:, 2, 0] = np.linspace(-1.0, 1.0, L)
    joints[:, 2, 1] = np.array([top - 0.02, top + 0.01, -0.03])[np.arange(L) % 3]
    got = joint_depth(w, joints)
    np.testing.assert_allclose(got, np.array([0.02, 0.0, 0.03])[np.arange(L) % 3], atol=1e-9)
    # Cast along the body's down from a leg's reach over it, the first joint reads as deep as it is over the
    # underside: the misreading the nearest face replaces.
    cast = surface_depth(w, joints[:, 2], np.arange(L))[0]
    assert cast[0] == pytest.approx(SLAB_SIZE[1] - 0.02, abs=1e-6)
