"""Meshes as ground (ecs_loco.MeshGround): casts against brute force, the Ground protocol on triangles,
walks on the triangle copy of the standard scenarios, bridges, bad meshes, glTF levels and moving meshes.

Tolerances: rays are float64 Möller-Trumbore against a float64 plane test, so they agree to 1e-9 m;
sphere casts are checked against a bisected distance search (1e-6 m). A walk on
``MeshGround.from_terrain(terrain)`` differs from the walk on the terrain only where two triangles per
cell differ from the bilinear cell (well under a centimetre on the standard hills) and where a sphere's
facets cut inside it, so its metrics must stay within a few millimetres (heights) and a few percent
(progress) of the terrain's.
"""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest

from ecs_loco import MeshGround, Simulation, Terrain
from ecs_loco.core.ground import missing_members
from ecs_loco.core.mesh import _compile
from ecs_loco.core.mesh.ground import TriangleGround
from ecs_loco.core.mesh.plan_grid import _cell
from ecs_loco.core.mesh.shapes import box_mesh, sphere_mesh
from ecs_loco.creatures import REFERENCE_CREATURES
from ecs_loco.scenarios import SCENARIOS

from mesh_reference import point_triangle_distance, ray_hits, sphere_hits
from mesh_scenes import square_floor, turn


def _soup(seed: int, m: int = 200) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    tri = rng.uniform(-2.0, 2.0, (m, 1, 3)) + rng.normal(0.0, 0.4, (m, 3, 3))
    return tri.reshape(-1, 3), np.arange(3 * m).reshape(-1, 3)


def _rays(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    return rng.uniform(-3.0, 3.0, (n, 3)), d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("both_sides", [False, True])
def test_ray_casts_match_brute_force_on_a_moved_triangle_soup(both_sides):
    v, f = _soup(1)
    ground = MeshGround(v, f, material="rock")
    m = turn(30.0, 20.0, (0.3, -0.2, 0.5))
    ground.set_transform(0, m)
    world = (v @ m[:3, :3].T + m[:3, 3])[f]
    o, d = _rays(2, 600)
    reach = np.full(600, 4.0)
    hits = ground.raycast(o, d, reach, both_sides=both_sides)
    t, k = ray_hits(world, o, d, reach, cull=not both_sides)
    assert np.array_equal(hits.hit, np.isfinite(t))
    assert hits.hit.sum() > 100
    h = hits.hit
    assert np.max(np.abs(hits.distance[h] - t[h])) < 1e-9
    assert np.array_equal(hits.face[h], k[h])
    assert np.allclose(hits.point[h], o[h] + t[h, None] * d[h], atol=1e-9)
    assert np.all(np.einsum("ij,ij->i", hits.normal[h], d[h]) <= 0.0)  # normals face the ray
    assert set(hits.material[h]) == {"rock"} and np.all(hits.mesh[h] == 0)
    assert np.all(hits.mesh[~h] == -1) and np.all(hits.material[~h] == None)  # noqa: E711


def test_sphere_casts_match_a_bisected_distance_search():
    v, f = _soup(3, 120)
    ground = MeshGround(v, f)
    o, d = _rays(4, 30)
    hits = ground.spherecast(o, d, 0.15, 4.0, both_sides=True)
    t = sphere_hits(v[f], o, d, 4.0, 0.15, steps=200)
    assert np.array_equal(hits.hit, np.isfinite(t))
    h = hits.hit
    assert h.sum() > 10
    assert np.max(np.abs(hits.distance[h] - t[h])) < 1e-6
    moving = h & (hits.distance > 0.0)
    centre = o[moving] + hits.distance[moving, None] * d[moving]
    # At first contact the sphere just touches: its centre is one radius from the contact point and the mesh.
    assert np.allclose(np.linalg.norm(centre - hits.point[moving], axis=1), 0.15, atol=1e-9)
    assert np.allclose(point_triangle_distance(centre, v[f]).min(axis=1), 0.15, atol=1e-9)


def test_the_compiled_box_test_finds_the_points_in_any_box_as_the_numpy_comparison_does():
    from ecs_loco.core.mesh.cast import within_any_batch

    rng = np.random.default_rng(4)
    lo = rng.uniform(-5.0, 4.0, (40, 3))
    hi = lo + rng.uniform(0.1, 2.0, (40, 3))
    points = rng.uniform(-6.0, 6.0, (3000, 3))
    points[:40] = lo  # on a box's low faces (inside) and its high faces (outside), as the comparison has it
    points[40:80] = hi
    points[80, 1] = np.nan
    out = np.zeros(len(points), bool)
    within_any_batch(points, lo, hi, out)
    want = ((points[:, None, :] >= lo[None]) & (points[:, None, :] < hi[None])).all(axis=2).any(axis=1)
    np.testing.assert_array_equal(out, want)
    assert 0 < out.sum() < len(points) and out[:40].all() and not out[80]


def test_casts_are_deterministic_and_broadcast():
    v, f = _soup(5)
    ground = MeshGround(v, f)
    o, d = _rays(6, 300)
    a = ground.raycast(o.reshape(30, 10, 3), d.reshape(30, 10, 3), 5.0)
    b = ground.raycast(o.reshape(30, 10, 3), d.reshape(30, 10, 3), 5.0)
    assert a.hit.shape == (30, 10) and a.point.shape == (30, 10, 3)
    assert all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("distance", "point", "normal", "face"))
    down = ground.raycast(o[:5], (0.0, -2.0, 0.0))  # one direction for all, not unit length
    assert down.hit.shape == (5,)
    assert not ground.raycast(o[:3], (0.0, 0.0, 0.0)).hit.any()
    with pytest.raises(ValueError, match="max_distance"):
        ground.raycast(o[:3], d[:3], -1.0)
    with pytest.raises(ValueError, match="radius"):
        ground.spherecast(o[:3], d[:3], 0.0)


def _level() -> Terrain:
    t = Terrain.hills(40.0, amplitude=0.6, wavelength=9.0, seed=2)
    t.add_box((0.0, 0.4, 3.0), (3.0, 1.2, 0.3), yaw_deg=15.0, untraversable=True)
    t.add_sphere((-2.5, 0.0, 2.0), 0.5, untraversable=True)
    t.add_box((2.0, 0.1, 1.5), (1.2, 0.5, 1.2), untraversable=False)
    t.add_sphere((-1.0, -0.3, 4.5), 0.7)
    return t


def test_the_triangle_copy_of_a_terrain_answers_the_ground_protocol_as_the_terrain_does():
    t = _level()
    t.material = "moss"
    g = MeshGround.from_terrain(t)
    assert missing_members(g) == []
    assert g.footprint() == t.footprint() and g.can_block() and len(g.mesh_ids) == 5
    rng = np.random.default_rng(0)
    x, z = rng.uniform(-19.0, 19.0, 4000), rng.uniform(-19.0, 19.0, 4000)
    a, ha = t.ground_at(x, z)
    b, hb = g.ground_at(x, z)
    assert np.array_equal(ha, hb)
    on_field = np.abs(a - t.height_at(x, z)) < 1e-9
    assert np.max(np.abs(a - b)[on_field]) < 2e-3  # two triangles per cell against the bilinear cell
    assert np.max(np.abs(a - b)) < 0.03  # a sphere's facets cut inside it
    ga, _, fa, _ = t.ground_and_field(x, z)
    gb, _, fb, _ = g.ground_and_field(x, z)
    assert np.mean((np.abs(ga - fa) < 1e-9) == (np.abs(gb - fb) < 1e-9)) > 0.999
    seg_a = np.stack([x, np.full_like(x, 0.3), z], axis=1)[:2000] * 0.2
    seg_b = seg_a + rng.normal(0.0, 0.6, seg_a.shape)
    assert np.mean(t.segment_blocked(seg_a, seg_b) == g.segment_blocked(seg_a, seg_b)) > 0.995
    assert t.segment_blocked(seg_a, seg_b).sum() > 50
    inside = np.array([[0.0, 0.4, 3.0], [-2.5, 0.0, 2.0], [5.0, 0.4, 5.0]])
    assert g.segment_blocked(inside, inside).tolist() == [True, True, False]
    assert g.raycast([(0.0, 5.0, -5.0)], (0.0, -1.0, 0.0)).material.tolist() == ["moss"]
    assert not any(g.climbable(i) for i in g.mesh_ids)


def test_terrain_ignores_the_below_hint_and_keeps_its_material_out_of_every_query():
    t = _level()
    x, z = np.linspace(-3, 3, 50), np.linspace(-2, 4, 50)
    plain = t.ground_and_field(x, z)
    t.material = "grass"
    hinted = t.ground_and_field(x, z, below=-100.0)
    assert all(np.array_equal(p, q) for p, q in zip(plain, hinted))
    assert np.array_equal(t.ground_at(x, z, below=0.0)[0], t.ground_at(x, z)[0])
    with pytest.raises(ValueError, match="material"):
        t.material = 3


def _walk_metrics(ground, scenario, creature, seconds):
    sc = SCENARIOS[scenario]
    sim = Simulation(ground, seed=0)
    x, z, heading = sc.start
    body = sim.spawn(creature, x=x, z=z, heading_deg=heading)
    sim.drive(body, **sc.drive)
    sim.run(seconds)
    out = sim.metrics(body)
    sim.close()
    return out


def _close(a: dict, b: dict) -> None:
    for key in ("foot_skate_max_m", "neighbour_violations", "reach_error_max_m"):
        assert a[key] == b[key] == 0, key
    for key in ("penetration_max_m", "float_max_m"):
        assert abs(a[key] - b[key]) < 5e-3, key
    assert abs(a["progress_m"] - b["progress_m"]) <= 0.05 * max(abs(a["progress_m"]), 1.0)
    assert abs(a["stable_fraction"] - b["stable_fraction"]) < 0.02
    assert abs(a["stability_margin_min_m"] - b["stability_margin_min_m"]) < 0.02
    assert abs(a["tilt_error_median_deg"] - b["tilt_error_median_deg"]) < 0.5


@pytest.mark.parametrize("creature", REFERENCE_CREATURES)
def test_every_reference_creature_walks_on_the_triangle_copy_of_the_hills_as_on_the_hills(creature):
    sc = SCENARIOS["hills"]
    _close(_walk_metrics(sc.terrain(), "hills", creature, 2.0),
           _walk_metrics(MeshGround.from_terrain(sc.terrain()), "hills", creature, 2.0))


@pytest.mark.slow
@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
@pytest.mark.parametrize("creature", REFERENCE_CREATURES)
def test_every_reference_creature_walks_every_scenario_on_its_triangle_copy_as_on_the_terrain(creature, scenario):
    sc = SCENARIOS[scenario]
    _close(_walk_metrics(sc.terrain(), scenario, creature, sc.seconds),
           _walk_metrics(MeshGround.from_terrain(sc.terrain()), scenario, creature, sc.seconds))


def _floor() -> MeshGround:
    return square_floor(10.0, material="grass")


def _floor_and_bridge() -> MeshGround:
    ground = _floor()
    bv, bf = box_mesh(np.array([0.0, 3.1, 0.0]), np.array([2.0, 0.2, 12.0]), 0.0)  # deck 3.0 to 3.2 m
    ground.add_mesh(bv, bf, material="wood", raised=True)
    return ground


def test_ground_under_a_bridge_is_the_floor_when_cast_from_below_it():
    g = _floor_and_bridge()
    assert g.ground_at(0.0, 0.0)[0] == pytest.approx(3.2)
    assert g.ground_at(0.0, 0.0, below=0.8)[0] == pytest.approx(0.0)
    assert g.ground_at(0.0, 0.0, below=[4.0, 3.2, 3.19])[0] == pytest.approx([3.2, 3.2, 0.0])
    assert not g.ground_at(0.0, 0.0, below=-0.5)[1]
    hit = g.raycast((0.0, 5.0, 0.0), (0.0, -1.0, 0.0))
    assert hit.material == "wood" and hit.mesh == 1


def test_a_spider_spawned_on_a_bridge_walks_along_it():
    sim = Simulation(_floor_and_bridge(), seed=1)
    s = sim.spawn("spider", x=0.0, z=-4.0, y=5.0)
    assert sim.pose(s).body_position[1] > 3.2
    sim.drive(s, forward=1.0)
    sim.run(3.0)
    p = sim.pose(s)
    assert p.body_position[2] > -3.0  # it went along the deck
    assert np.allclose(p.tips[p.planted, 1], 3.2, atol=1e-6)  # planted on the deck, not the floor
    m = sim.metrics(s)
    assert m["penetration_max_m"] < 1e-6 and m["float_max_m"] < 1e-6


def test_a_spider_spawned_under_a_bridge_stands_on_the_floor():
    sim = Simulation(_floor_and_bridge(), seed=1)
    s = sim.spawn("spider", x=0.0, z=0.0, y=1.5)
    p = sim.pose(s)
    assert p.body_position[1] < 3.0 and np.allclose(p.tips[:, 1], 0.0)
    with pytest.raises(ValueError, match="below y=-1"):
        sim.spawn("spider", x=0.0, z=0.0, y=-1.0)


def _walk_east(ground, ticks: int = 300) -> tuple[float, float]:
    sim = Simulation(ground, seed=1)
    s = sim.spawn("spider", x=-4.0, z=0.0, heading_deg=90.0, y=0.5)
    sim.drive(s, forward=1.0)
    top = 0.0
    for _ in range(ticks):
        sim.step()
        top = max(top, float(sim.pose(s).body_position[1]))
    return float(sim.pose(s).body_position[0]), top


def test_a_spider_walks_under_a_bridge():
    x, top = _walk_east(_floor_and_bridge())
    x_open, top_open = _walk_east(_floor())
    # Under the deck it walks as on the open floor: the deck above never pulls the body up to it.
    assert x > 1.0 and x == pytest.approx(x_open, abs=0.05)
    assert top == pytest.approx(top_open, abs=1e-9) and top < 1.0


def test_bad_meshes_are_refused_with_the_mesh_and_the_face_named():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1], [1, 0, 1]], float)
    ground = MeshGround(v, [[0, 2, 1]])
    with pytest.raises(ValueError, match=r"mesh 1: face 1 \[1, 2, 7\] indexes a vertex outside 0..3"):
        ground.add_mesh(v, [[0, 2, 1], [1, 2, 7]])
    bad = v.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"mesh 1 \(door\): vertex 3 is not finite .*face 1 uses it"):
        ground.add_mesh(bad, [[0, 2, 1], [1, 2, 3]], name="door")
    with pytest.raises(ValueError, match="mesh 1: has no faces"):
        ground.add_mesh(v, np.zeros((0, 3), int))
    with pytest.raises(ValueError, match="every face is degenerate"):
        ground.add_mesh(v, [[0, 0, 1]])
    with pytest.warns(UserWarning, match=r"mesh 1: skipping 1 degenerate face\(s\) \(zero area\): 1"):
        kept = ground.add_mesh(v, [[1, 2, 3], [0, 1, 1]])
    assert kept == 1 and ground.mesh_ids == (0, 1)  # refused meshes changed nothing
    assert ground.raycast((0.9, 1.0, 0.9), (0.0, -1.0, 0.0)).face == 0
    with pytest.raises(ValueError, match="rigid"):
        ground.set_transform(1, np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="mesh_id"):
        ground.remove_mesh(7)
    ground.remove_mesh(1)
    assert ground.mesh_ids == (0,) and ground.add_mesh(v, [[0, 2, 1]]) == 2


def test_without_numba_a_mesh_ground_says_which_extra_to_install(monkeypatch):
    monkeypatch.setattr(_compile, "AVAILABLE", False)
    with pytest.raises(ImportError, match=r"pip install 'ecs-loco\[fast\]'"):
        TriangleGround(np.eye(3), [[0, 1, 2]])


def _gltf(path, nodes, meshes):
    """A .gltf with an embedded buffer: ``meshes`` are (vertices, faces) pairs, ``nodes`` glTF node dicts."""
    blob, views, accessors, gl_meshes = b"", [], [], []
    for v, f in meshes:
        for data, kind, ctype, target in ((np.asarray(v, "<f4"), "VEC3", 5126, 34962),
                                          (np.asarray(f, "<u4").reshape(-1), "SCALAR", 5125, 34963)):
            raw = data.tobytes()
            views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw), "target": target})
            acc = {"bufferView": len(views) - 1, "componentType": ctype, "count": len(data), "type": kind}
            if kind == "VEC3":
                acc["min"], acc["max"] = data.min(axis=0).tolist(), data.max(axis=0).tolist()
            accessors.append(acc)
            blob += raw + b"\0" * (-len(raw) % 4)
        gl_meshes.append({"primitives": [{"attributes": {"POSITION": len(accessors) - 2},
                                          "indices": len(accessors) - 1, "material": 0}]})
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [i for i, n in enumerate(nodes) if not n.pop("child", False)]}],
        "nodes": nodes,
        "meshes": gl_meshes,
        "materials": [{"name": "gravel"}],
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
        "bufferViews": views,
        "accessors": accessors,
    }
    path.write_text(json.dumps(doc))
    return path


def test_a_gltf_level_loads_every_mesh_node_with_its_world_transform_and_flags(tmp_path):
    floor = (np.array([[-5, 0, -5], [5, 0, -5], [5, 0, 5], [-5, 0, 5]], float), np.array([[0, 2, 1], [0, 3, 2]]))
    crate = box_mesh(np.zeros(3), np.ones(3), 0.0)
    half_turn = [0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)]  # 90 degrees about +Y
    nodes = [
        {"name": "Floor", "mesh": 0},
        {"name": "Props", "translation": [2.0, 0.0, 0.0], "rotation": half_turn, "children": [2, 3]},
        {"name": "crate.raised", "mesh": 1, "translation": [0.0, 0.5, 1.0], "child": True},
        {"name": "Rock", "mesh": 1, "translation": [0.0, 0.5, -2.0], "scale": [1.0, 2.0, 1.0], "child": True,
         "extras": {"untraversable": True, "material": "granite", "climbable": False}},
        {"name": "Cliff_wall_noclimb", "mesh": 1, "translation": [-3.0, 0.5, 0.0]},
    ]
    path = _gltf(tmp_path / "level.gltf", nodes, [floor, crate])
    g = MeshGround.from_gltf(path, scale=2.0)
    assert g.mesh_ids == (0, 1, 2, 3)
    # The crate: local (0, 0.5, 1) turned 90 degrees about +Y is (1, 0.5, 0), then moved by (2, 0, 0): x = 3, top 1.
    top, hit = g.ground_at(6.0, 0.0)  # x 3 times scale 2
    assert hit and top == pytest.approx(2.0)
    assert g.ground_at(6.0, 0.0, below=1.0)[0] == pytest.approx(0.0)
    # The rock (scaled 2 in y, a wall) at local (0, 0.5, -2): turned to (-2, 0.5, 0) + (2, 0, 0) = (0, 0.5, 0).
    assert g.segment_blocked((-2.0, 1.0, 0.0), (2.0, 1.0, 0.0))
    assert g.ground_at(0.0, 0.0)[0] == pytest.approx(0.0)  # a wall is no ground
    hits = g.raycast([(6.0, 5.0, 0.0), (0.0, 5.0, 0.0), (-6.0, 5.0, 0.0), (8.0, 5.0, 8.0)], (0.0, -1.0, 0.0))
    assert hits.material.tolist() == ["gravel", "granite", "gravel", "gravel"]
    assert [g.climbable(i) for i in g.mesh_ids] == [True, True, False, False]
    assert g.footprint() == pytest.approx((-10.0, 10.0, -10.0, 10.0))
    sim = Simulation(g, seed=0)
    s = sim.spawn("spider", x=-6.0, z=6.0)
    sim.drive(s, forward=1.0)
    sim.run(1.0)
    assert sim.metrics(s)["penetration_max_m"] < 1e-6
    with pytest.raises(ValueError, match="no such file"):
        MeshGround.from_gltf(tmp_path / "missing.gltf")


def test_a_mesh_moved_between_ticks_moves_its_casts():
    g = square_floor(2.0)
    pad = g.add_mesh(*box_mesh(np.array([0.0, 0.1, 0.0]), np.array([1.0, 0.2, 1.0]), 0.0), raised=True)
    assert g.ground_at(0.0, 0.0)[0] == pytest.approx(0.2)
    g.set_transform(pad, turn(45.0, 0.0, (1.0, 0.3, 0.0)))
    assert g.ground_at(1.0, 0.0)[0] == pytest.approx(0.5)
    assert g.ground_at(0.0, 0.0)[0] == pytest.approx(0.0)
    assert np.array_equal(g.transform(pad), turn(45.0, 0.0, (1.0, 0.3, 0.0)))


def test_moving_a_packed_mesh_updates_its_placement_as_packing_afresh_would():
    from dataclasses import fields

    from ecs_loco.core.mesh.scene import pack

    g = square_floor(2.0)
    pad = g.add_mesh(*box_mesh(np.array([0.0, 0.1, 0.0]), np.array([1.0, 0.2, 1.0]), 0.0), raised=True)
    g.add_mesh(*sphere_mesh(np.array([3.0, 0.0, 0.0]), 0.5))
    g.ground_at(0.0, 0.0)  # packed
    for m in (turn(45.0, 0.0, (1.0, 0.3, 0.0)), turn(0.0, 10.0, (0.0, 0.5, 0.2))):
        g.set_transform(pad, m)
        fresh = pack(g._meshes)
        for f in fields(fresh):
            a, b = getattr(g._pack(), f.name), getattr(fresh, f.name)
            if isinstance(a, np.ndarray):
                assert np.array_equal(a, b), f.name


def test_a_spider_on_a_moving_platform_rides_it_and_keeps_walking():
    g = square_floor(10.0)
    pad = g.add_mesh(*box_mesh(np.array([0.0, 0.1, 0.0]), np.array([4.0, 0.2, 4.0]), 0.0), raised=True, moving=True)
    sim = Simulation(g, seed=0)
    s = sim.spawn("spider", x=0.0, z=0.0)
    sim.run(0.25)
    sim.drive(s, forward=0.3)
    start = sim.pose(s).body_position.copy()
    worst = 0.0
    for i in range(1, 91):
        shift = np.array([0.01 * i, 0.002 * i, 0.0])  # gliding +x and rising
        m = np.eye(4)
        m[:3, 3] = shift
        before = sim.pose(s)
        g.set_transform(pad, m)
        sim.step()
        after = sim.pose(s)
        held = before.planted & after.planted
        # A foot held planted keeps its place on the platform: it moved exactly as the platform did this tick.
        worst = max(worst, float(np.abs(after.tips[held] - before.tips[held] - np.array([0.01, 0.002, 0.0])).max()))
    end = sim.pose(s).body_position
    assert worst < 1e-9
    assert end[0] - start[0] == pytest.approx(0.9, abs=0.05)  # carried along with the platform
    assert end[2] - start[2] > 0.2  # and walked forward on it
    m = sim.metrics(s)
    assert m["foot_skate_max_m"] == 0.0 and m["penetration_max_m"] < 1e-6


def test_the_range_bound_of_a_heightfield_copy_is_finite_and_holds():
    t = _level()
    g = MeshGround.from_terrain(t)
    rng = np.random.default_rng(3)
    x, z, w = rng.uniform(-19.0, 17.0, 200), rng.uniform(-19.0, 17.0, 200), rng.uniform(0.1, 2.0, 200)
    bound = g.ground_range_bound(x, x + w, z, z + w)
    assert np.isfinite(bound).all()
    for i in range(0, 200, 4):
        sx, sz = rng.uniform(x[i], x[i] + w[i], 100), rng.uniform(z[i], z[i] + w[i], 100)
        y, hit = g.ground_at(sx, sz)
        assert hit.all() and y.max() - y.min() <= bound[i] + 1e-12
    assert np.isinf(g.ground_range_bound(15.0, 25.0, 0.0, 1.0))  # beyond the footprint
    g.set_transform(0, turn(10.0, 0.0, (0.0, 0.0, 0.0)))
    assert np.isinf(g.ground_range_bound(0.0, 1.0, 0.0, 1.0))  # a turned mesh gives no bound


def test_footsteps_carry_the_material_of_the_surface_landed_on():
    heard = []

    def hear(steps):
        heard.extend(steps)

    sim = Simulation(_floor_and_bridge(), seed=1)
    sim.on_footstep(hear)
    deck = sim.spawn("spider", x=0.0, z=-3.0, y=5.0)
    floor = sim.spawn("spider", x=5.0, z=0.0)
    for body in (deck, floor):
        sim.drive(body, forward=1.0)
    sim.run(1.5)
    by = {body: {s.material for s in heard if s.creature == body} for body in (deck, floor)}
    assert by == {deck: {"wood"}, floor: {"grass"}}
    sim.close()
    t = Terrain.flat(20.0)
    t.material = "sand"
    sim = Simulation(t, seed=1)
    heard.clear()
    sim.on_footstep(hear)
    sim.drive(sim.spawn("spider"), forward=1.0)
    sim.run(1.0)
    assert heard and {s.material for s in heard} == {"sand"}
    sim.close()


def test_the_plan_grids_cell_index_is_pythons_floor_division_even_next_to_a_cell_side():
    rng = np.random.default_rng(9)
    cell = rng.uniform(0.05, 2.0, 4000)
    whole = rng.integers(-3000, 3000, 4000).astype(float)
    # On, just under and just over a cell side (a few units in the last place), and anywhere.
    near = whole * cell
    a = np.concatenate([near, np.nextafter(near, -np.inf), np.nextafter(near, np.inf),
                        near * (1 + 1e-15), rng.uniform(-500.0, 500.0, 4000), [1e12, -1e12, 0.0, -0.0]])
    b = np.concatenate([cell, cell, cell, cell, cell, [0.3, 0.3, 0.3, 0.3]])
    got = np.array([_cell(float(x), float(y)) for x, y in zip(a, b)])
    assert np.array_equal(got, a // b)
