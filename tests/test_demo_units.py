"""The demo's GL-free parts: matrices, camera, level, meshes, instance rows, debug geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demo_game import debug, instances, meshes
from demo_game.camera import OrbitCamera
from demo_game.level import build_level, crowd_spots
from demo_game.transforms import gl_mat, look_at, perspective, project

ATOL = 1e-9


@pytest.fixture(scope="module")
def level():
    return build_level()


def test_look_at_puts_the_target_straight_ahead_in_view_space():
    v = look_at((3.0, 2.0, -4.0), (0.0, 1.0, 0.0))
    p = v @ np.array([0.0, 1.0, 0.0, 1.0])
    assert abs(p[0]) < ATOL and abs(p[1]) < ATOL and p[2] < 0
    assert np.allclose(v[:3, :3] @ v[:3, :3].T, np.eye(3), atol=ATOL)


def test_projection_maps_the_view_centre_to_the_middle_of_the_window():
    vp = perspective(60.0, 16 / 9, 0.1, 100.0) @ look_at((0, 0, 5), (0, 0, 0))
    px = project(vp, np.array([[0.0, 0.0, 0.0]]), 1280, 720)
    assert np.allclose(px, [[640.0, 360.0]], atol=1e-6)


def test_gl_mat_is_column_major():
    m = np.arange(16.0).reshape(4, 4)
    assert gl_mat(m)[:4] == (0.0, 4.0, 8.0, 12.0)


def test_bad_projection_arguments_are_named():
    with pytest.raises(ValueError, match="near"):
        perspective(60, 1.0, 0.0, 10.0)
    with pytest.raises(ValueError, match="aspect"):
        perspective(60, 0.0, 0.1, 10.0)


def test_camera_orbit_keeps_its_distance_and_clamps_pitch():
    cam = OrbitCamera(focus=np.array([1.0, 0.0, 2.0]), distance=7.0)
    cam.orbit(250.0, 4000.0)  # dragging up raises the camera, to its limit
    assert math.isclose(np.linalg.norm(cam.eye - cam.focus), 7.0, rel_tol=1e-12)
    assert cam.pitch == pytest.approx(math.radians(85.0))
    cam.orbit(0.0, -8000.0)
    assert cam.pitch == pytest.approx(math.radians(5.0))
    assert cam.eye[1] > cam.focus[1]


def test_camera_follow_converges_the_same_at_any_frame_rate():
    a, b = OrbitCamera(), OrbitCamera()
    target = np.array([4.0, 0.0, 0.0])
    for _ in range(60):
        a.follow(target, 1 / 60)
    for _ in range(30):
        b.follow(target, 1 / 30)
    assert np.allclose(a.focus, b.focus, atol=1e-9)
    assert np.linalg.norm(a.focus - target) < 0.1


def test_camera_zoom_in_brings_it_closer_within_limits():
    cam = OrbitCamera(distance=10.0)
    cam.zoom(1)
    assert cam.distance < 10.0
    cam.zoom(-100)
    assert cam.distance == 80.0


def test_level_has_walls_rocks_bumps_trees_and_a_steep_slope(level):
    obs = level.terrain.obstacles
    boxes = obs[obs["kind"] == "box"]
    spheres = obs[obs["kind"] == "sphere"]
    assert boxes["untraversable"].all()
    assert spheres["untraversable"].sum() >= 5  # rocks
    assert (~spheres["untraversable"]).sum() >= 50  # the bumpy field
    assert len(level.trunk_obstacles) >= 20
    t = level.terrain
    slope = math.degrees(math.atan((t.height_at(0.0, 21.0) - t.height_at(0.0, 15.0)) / 6.0))
    assert 20.0 <= slope <= 30.0
    assert t.height_at(10.0, 30.0) == pytest.approx(4.0)  # the plateau
    assert t.height_at(10.0, 42.0) < 1.0  # below its cliff edge


def test_crowd_spots_are_clear_of_obstacles_and_distinct(level):
    spots = crowd_spots(level, 100)
    assert spots.shape == (100, 2)
    assert len(np.unique(spots, axis=0)) == 100
    obs = level.terrain.obstacles
    walls = obs[obs["untraversable"]]
    d = np.hypot(spots[:, None, 0] - walls["center"][None, :, 0], spots[:, None, 1] - walls["center"][None, :, 2])
    assert np.all(d - 0.5 * np.linalg.norm(walls["size"][:, [0, 2]], axis=1) > 2.0)


def test_unit_meshes_face_outward():
    for mesh in (meshes.sphere(), meshes.tapered_cylinder(), meshes.box()):
        tri = mesh.vertices[mesh.indices.reshape(-1, 3), :3].astype(float)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        centre = tri.mean(axis=1)
        if mesh.name.startswith("cylinder"):
            centre[:, 1] = 0.0
        assert np.all(np.einsum("ij,ij->i", n, centre) >= -1e-6), mesh.name


def test_terrain_tiles_cover_every_cell_once():
    h = np.random.default_rng(0).normal(size=(41, 41))
    mesh, ranges, boxes = meshes.terrain_grid(h, 0.5, (0.0, 0.0), tile=8)
    assert ranges[:, 1].sum() == len(mesh.indices) == 40 * 40 * 6
    assert boxes.shape == (len(ranges), 2, 3)


def test_segment_rows_place_a_unit_cylinder_from_a_to_b():
    a = np.array([[1.0, 2.0, 3.0]])
    b = np.array([[1.0, 2.0, 5.0]])
    r = instances.segment_rows(a, b, 0.1, 0.05, (1, 0, 0))
    m = r[0, :16].reshape(4, 4).T  # back to row-major
    assert np.allclose(m @ [0, 0, 0, 1], [1, 2, 3, 1])
    assert np.allclose(m @ [0, 1, 0, 1], [1, 2, 5, 1], atol=1e-6)
    assert r[0, 20] == pytest.approx(0.5)  # taper
    cols = m[:3, :3]
    g = cols.T @ cols
    assert np.allclose(g - np.diag(np.diag(g)), 0, atol=1e-6)  # orthogonal columns (the shader relies on it)


def test_hull_edges_of_a_square_with_a_centre_foot():
    feet = np.array([[[0, 0], [1, 0], [1, 1], [0, 1], [0.4, 0.4]]], float)
    e = debug.hull_edges(feet, np.ones((1, 5), bool))
    assert e.sum() == 4
    assert not e[0, 4].any() and not e[0, :, 4].any()
    valid = np.array([[True, True, False, True, True]])
    assert debug.hull_edges(feet, valid).sum() == 3
