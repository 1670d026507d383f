"""The demo's GL-free parts: matrices, camera, level, meshes, instance rows, debug geometry."""

from __future__ import annotations

import base64
import json
import math
import sys

import numpy as np
import pytest

from demo_game import __main__ as demo_main
from demo_game import debug, instances, meshes
from demo_game.camera import OrbitCamera
from demo_game.level import build_level, crowd_spots, gltf_level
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


def _body_frame(up, forward):
    """Body-to-world columns (left, up, forward) for a body with this ``up`` and ``forward``."""
    up, forward = np.asarray(up, float), np.asarray(forward, float)
    return np.column_stack([np.cross(up, forward), up, forward])


def _follow_body(cam, R, focus, seconds=4.0, dt=1 / 60, ground=None):
    """Follow a creature standing still with rotation ``R``; returns the largest turn of the picture's up
    in one frame (deg)."""
    worst = 0.0
    for _ in range(int(seconds / dt)):
        before = cam.up
        cam.follow(focus, dt, moving=True, body_up=R[:, 1], body_forward=R[:, 2], ground=ground)
        worst = max(worst, math.degrees(math.acos(min(1.0, float(np.dot(before, cam.up))))))
    return worst


def _screen_up(cam, focus, direction):
    """Where ``direction`` from the focus points on screen: (right, up) in view space."""
    v = cam.view()
    a = v @ np.r_[focus, 1.0]
    b = v @ np.r_[focus + direction, 1.0]
    return (b - a)[:2]


@pytest.mark.parametrize("surface, up, forward", [
    ("wall", (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),  # on a wall facing -x, climbing straight up it
    ("ceiling", (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),  # upside down under a ceiling, walking +z
])
def test_the_camera_turns_smoothly_into_a_climbing_bodys_frame_and_stays_on_its_open_side(surface, up, forward):
    focus = np.array([2.0, 3.0, 1.0])
    cam = OrbitCamera(focus=focus.copy(), yaw=0.0, pitch=math.radians(24.0), distance=6.0, idle_orbit=10.0)
    R = _body_frame(up, forward)
    worst = _follow_body(cam, R, focus)
    assert np.dot(cam.up, R[:, 1]) > math.cos(math.radians(1.0))  # the picture's up is the body's up
    assert worst < 2.5  # no frame turns the picture by more than a couple of degrees (at 60 frames a second)
    off = cam.eye - focus
    assert np.dot(off, R[:, 1]) > 0.3 * cam.distance  # on the body's open side: off the wall, below the ceiling
    assert np.dot(off, R[:, 2]) < 0.0  # and behind it, looking the way it goes
    right, upward = _screen_up(cam, focus, R[:, 1])
    assert upward > 0.0 and abs(right) < 1e-3 * upward  # its up is up on screen (within 0.06 deg)
    if surface == "ceiling":
        assert cam.eye[1] < focus[1]


def test_on_gentle_slopes_the_camera_keeps_the_world_level():
    cam = OrbitCamera(idle_orbit=10.0)
    lean = math.radians(20.0)
    R = _body_frame((0.0, math.cos(lean), math.sin(lean)), (0.0, -math.sin(lean), math.cos(lean)))
    _follow_body(cam, R, np.zeros(3), seconds=2.0)
    assert np.allclose(cam.up, [0.0, 1.0, 0.0], atol=1e-12)
    assert np.allclose(cam.eye, OrbitCamera(yaw=cam.yaw).eye, atol=1e-9)  # as the world-level camera


def test_a_surface_between_creature_and_camera_pulls_the_camera_in_front_of_it():
    from ecs_loco import MeshGround

    focus = np.array([0.0, 1.0, 0.0])
    cam = OrbitCamera(focus=focus.copy(), yaw=0.0, pitch=math.radians(10.0), distance=8.0)
    # A wall 3 m behind the creature (at z = -3), facing it.
    wall = MeshGround(np.array([[-5.0, -2, -3], [5, -2, -3], [5, 6, -3], [-5, 6, -3]]), np.array([[0, 1, 2], [0, 2, 3]]))
    assert cam.eye[2] < -3.0
    cam.follow(focus, 1 / 60, ground=wall)
    assert -3.0 < cam.eye[2] < focus[2]  # at once, in front of the wall
    assert cam.shown_distance == pytest.approx(3.0 / math.cos(math.radians(10.0)) - 0.25, abs=0.02)
    near = cam.shown_distance
    for _ in range(3):
        cam.follow(focus, 1 / 60)  # the way is clear: it eases back out, not at once
    assert near < cam.shown_distance < 8.0
    for _ in range(240):
        cam.follow(focus, 1 / 60)
    assert cam.shown_distance == 8.0 and cam.pulled_to is None


def test_camera_zoom_in_brings_it_closer_within_limits():
    cam = OrbitCamera(distance=10.0)
    cam.zoom(1)
    assert cam.distance < 10.0
    cam.zoom(-100)
    assert cam.distance == 80.0


def test_level_has_walls_rocks_bumps_trees_and_a_steep_slope(level):
    obs = level.heightfield.obstacles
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
    obs = level.heightfield.obstacles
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
    mesh, ranges, boxes, skirts = meshes.terrain_grid(h, 0.5, (0.0, 0.0), tile=8)
    assert ranges[:, 1].sum() == len(mesh.indices) == 40 * 40 * 6
    assert boxes.shape == (len(ranges), 2, 3)
    assert skirts.shape == (len(ranges), 4, 3) and not skirts[:, :, 1].any()


def test_terrain_skirts_hang_from_each_tile_side_and_name_the_tile_across():
    h = np.random.default_rng(0).normal(size=(17, 25))  # 2 x 3 tiles of 8 cells
    mesh, ranges, _boxes, skirts = meshes.terrain_grid(h, 0.5, (0.0, 0.0), tile=8, skirt=0.3)
    assert len(ranges) == 6
    # across -z, +x, +z, -x of the middle tile of the first row; the grid's edges have none (-1)
    assert skirts[1, :, 2].tolist() == [-1, 2, 4, 0]
    assert skirts[3, :, 2].tolist() == [0, 4, -1, -1]
    first, count, _ = skirts[1, 1]  # the +x side: 8 quads, both faces
    assert count == 8 * 12
    tri = mesh.vertices[mesh.indices[first:first + count], :3].reshape(-1, 3, 3)
    assert np.allclose(tri[:, :, 0], 8 * 2 * 0.5)  # a vertical strip on the side x = 8 m
    assert ranges[:, 1].sum() + skirts[:, :, 1].sum() == len(mesh.indices)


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


# ---------------------------------------------------------------------- switches, dust, margins


def test_every_switch_is_a_boolean_body_field_with_its_own_f_key_and_an_explanation():
    from ecs_loco.components import Body
    from demo_game import features as ft
    from ecs_loco.creatures import FEATURE_SWITCHES

    assert ft.SWITCHES == FEATURE_SWITCHES == ("stable_lift", "speed_gait", "adaptive_steps", "multi_joint_ik",
                                               "joint_limits", "crawl")
    assert ft.thesis_state() == dict.fromkeys(FEATURE_SWITCHES, False)
    assert [f.key for f in ft.FEATURES] == ["F1", "F2", "F3", "F4", "F5", "F6"]
    panel = "\n".join(ft.panel_text())
    for f in ft.FEATURES:
        assert Body._fields[f.switch].dtype == np.bool_
        assert len(f.lines) >= 2 and all(len(s.strip()) > 20 for s in f.lines), f.switch
        assert any("Look" in s for s in f.lines), f"{f.switch} says what to look at"
        assert f.title in panel and all(s in panel for s in f.lines)


def test_the_switch_line_names_each_switch_and_its_state():
    from demo_game import features as ft

    state = ft.default_state()
    state["speed_gait"] = False
    line = ft.status_line(state)
    assert "F1 lift ON" in line and "F2 gait off" in line and line.count("ON") == 5


@pytest.fixture
def busy_world(level):
    """A player, two crowd spiders and the four gallery walkers in one simulation."""
    from demo_game.world import DemoWorld

    w = DemoWorld(level, crowd=3, gallery=True, twins=False)
    yield w
    w.sim.close()


def test_toggling_a_feature_flips_that_body_switch_on_every_creature_and_no_other(busy_world):
    from demo_game import features as ft

    sim = busy_world.sim
    ids = sim.creatures()
    assert len(ids) == 7
    default = ft.default_state()  # the library's defaults: every switch on
    assert all(default.values())
    for switch in ft.SWITCHES:
        assert busy_world.toggle_feature(switch) is (not default[switch])
        for c in ids:
            p = sim.params(c)
            assert p[switch] == (not default[switch]), (switch, c)
            assert all(p[s] == default[s] for s in ft.SWITCHES if s != switch)
        assert busy_world.toggle_feature(switch) is default[switch]
        assert all(sim.params(c)[switch] == default[switch] for c in ids)


def test_the_thesis_state_holds_for_creatures_spawned_later(level):
    from demo_game import features as ft
    from demo_game.world import DemoWorld

    w = DemoWorld(level, gallery=True, twins=False, features=ft.thesis_state())
    try:
        g = w.gallery[0]
        w._restart_gallery(g, proc=True, twin=False)  # a walker starting its lane over
        w.spawn_player("mech_spider", *level.spawn, 0.0)  # keys 1-4
        for c in w.sim.creatures():
            assert not any(w.sim.params(c)[s] for s in ft.SWITCHES), c
        w.tick()
    finally:
        w.sim.close()


def test_bad_feature_names_and_values_are_refused_by_name(level):
    from demo_game.world import DemoWorld

    with pytest.raises(ValueError, match="stable_lif"):
        DemoWorld(level, gallery=False, features={"stable_lif": False})
    with pytest.raises(TypeError, match="speed_gait"):
        DemoWorld(level, gallery=False, features={"speed_gait": 0})


def _walk_until_landings(world, max_ticks=240):
    world.sim.drive(world.player, forward=1.0)
    for _ in range(max_ticks):
        world.tick()
        if world.sim.world.landed.any():
            return
    raise AssertionError(f"no foot landed in {max_ticks} ticks")


def test_a_dust_puff_starts_at_every_foot_that_lands(level):
    from demo_game.world import DemoWorld

    world = DemoWorld(level, gallery=False, twins=False)
    try:
        _walk_until_landings(world)
        w = world.sim.world
        idx = np.flatnonzero(w.landed)
        tips = w.joints[idx, w.joint_count[idx] - 1]
        newest = world.dust.live[world.dust.age[world.dust.live] == 0.0]
        assert len(newest) == len(idx)
        assert np.allclose(np.sort(world.dust.position[newest], axis=0), np.sort(tips, axis=0))
        assert len(world.dust.rows()) == len(world.dust.live) > 0
        world.set_dust(False)
        assert len(world.dust.live) == 0
        before = world.dust.total
        for _ in range(60):
            world.tick()
        assert world.dust.total == before  # off means no capture at all
    finally:
        world.sim.close()


def test_a_puff_widens_fades_and_is_gone_after_its_lifetime():
    from demo_game import dust

    d = dust.FootstepDust(capacity=8)
    d.add(np.array([[1.0, 2.0, 3.0]]))
    young = d.rows()
    d.advance(0.5 * dust.LIFETIME)
    old = d.rows()
    assert old[0, 0] > young[0, 0]  # the x scale of the model matrix: its radius
    assert old[0, 19] < young[0, 19] and young[0, 19] == pytest.approx(dust.ALPHA)
    d.advance(0.5 * dust.LIFETIME)
    assert len(d.rows()) == 0
    d.add(np.zeros((20, 3)))  # more than the ring holds: the newest 8 are kept
    assert len(d.live) == 8 and d.total == 21
    with pytest.raises(ValueError, match="capacity"):
        dust.FootstepDust(capacity=0)


def test_far_puffs_are_left_out_of_the_rows():
    from demo_game.dust import FootstepDust

    d = FootstepDust()
    d.add(np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]]))
    assert len(d.rows(eye=np.zeros(3), max_distance=40.0)) == 1


def test_margin_colours_follow_the_margin_sign():
    m = np.array([-1e9, -0.2, -1e-6, 0.0, 0.01, 0.2])
    c = debug.margin_colours(m)
    assert np.all(c[:3] == debug.RED)
    assert np.all(c[3:5] == debug.AMBER)
    assert np.all(c[5] == debug.GREEN)


def test_score_colours_run_from_red_through_yellow_to_green():
    c = debug.score_colours(np.array([0.0, 0.5, 1.0, np.nan, 7.0]))
    assert np.allclose(c[0], debug.RED) and np.allclose(c[1], debug.YELLOW) and np.allclose(c[2], debug.GREEN)
    assert np.allclose(c[3], debug.RED) and np.allclose(c[4], debug.GREEN)  # bad scores clamp, never NaN


def _support_world(level):
    from demo_game.world import DemoWorld

    world = DemoWorld(level, crowd=4, gallery=False, twins=False)
    for _ in range(30):
        world.tick()
    return world


def _hull_colours(w, plan):
    """(hull points, hull colours, COM cross colours) of the support view: hull edges, then the
    crosses, then (when the build has TipConstraint.waiting) the held-leg ticks."""
    from ecs_loco.components import TipConstraint

    pts, col = debug.support(w, plan)
    waiting = debug.column(w.limb, TipConstraint, "waiting")
    end = len(pts) - (0 if waiting is None else 2 * int((waiting > 0).sum()))
    start = end - 4 * len(plan.creature_head)  # two segments a creature, two end points each
    return pts[:start], col[:start], col[start:end]


def test_the_support_polygon_takes_the_colour_of_the_worlds_own_margin(level):
    world = _support_world(level)
    try:
        w, plan = world.sim.world, world.plan()
        had = hasattr(w, "support_margin")
        saved = getattr(w, "support_margin", None)
        try:
            for value, colour in ((-0.1, debug.RED), (0.2, debug.GREEN)):
                w.support_margin = np.full(w.B, value)  # what gait7's systems write every tick
                _, hull, cross = _hull_colours(w, plan)
                assert len(hull) > 0 and np.all(hull == colour) and np.all(cross == colour)
        finally:
            if had:
                w.support_margin = saved
            else:
                del w.support_margin
    finally:
        world.sim.close()


def test_without_a_world_margin_the_support_view_computes_one_per_creature(level):
    from ecs_loco.components import TipConstraint
    from ecs_loco.core.support import support_margin

    world = _support_world(level)
    try:
        w, plan = world.sim.world, world.plan()
        # Gait writes the margin every tick; a world without it (a game's own Gait) takes the fallback.
        world_margin = np.array(w.support_margin)
        del w.support_margin
        slots = plan.foot_slots
        valid = (slots >= 0) & w.limb[TipConstraint].planted[np.maximum(slots, 0)]
        feet = w.joints[np.arange(w.L), plan.tip_index][np.maximum(slots, 0)]
        com = debug.creature_com(w, plan)
        assert np.allclose(com, w.com[plan.creature_head])  # one-section spiders: the body's own COM
        m = support_margin(feet[..., [0, 2]], valid, com[:, [0, 2]])
        assert np.allclose(debug.support_margins(w, plan, feet, valid, com), m)
        # The fallback measures what Gait measures: the planted drawn tips are the anchors, bit for bit.
        assert np.allclose(m, world_margin[plan.creature_head])
        _, _, cross = _hull_colours(w, plan)
        assert np.all(cross[0::4] == debug.margin_colours(m))
    finally:
        world.sim.close()


def test_held_legs_get_an_amber_tick_straight_up_from_their_foot():
    tips = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 2.0], [3.0, 0.0, 1.0]])
    pts, col = debug.waiting_marks(tips, np.array([0.0, 0.4, 0.0]))
    assert np.allclose(pts, [[1.0, 0.5, 2.0], [1.0, 0.8, 2.0]])
    assert np.all(col == debug.AMBER)
    assert len(debug.waiting_marks(tips, np.zeros(3))[0]) == 0


def test_an_issue_7_column_is_read_only_when_the_component_has_that_field(level):
    from ecs_loco.components import Target, TipConstraint
    from demo_game.world import DemoWorld

    world = DemoWorld(level, gallery=False, twins=False)
    try:
        world.tick()
        w = world.sim.world
        assert np.array_equal(debug.column(w.limb, Target, "position"), w.limb[Target].position)
        assert debug.column(w.limb, TipConstraint, "no_such_field") is None
        for name, component in (("score", Target), ("waiting", TipConstraint)):
            col = debug.column(w.limb, component, name)
            assert (col is None) == (name not in component._fields)
            if col is not None:
                assert col.shape == (w.L,)
    finally:
        world.sim.close()


# ---------------------------------------------------------------------- the command line, before any GL


def test_an_unknown_creature_is_a_usage_error_naming_the_choices(capsys):
    with pytest.raises(SystemExit) as e:
        demo_main.parse_args(["--creature", "dragon"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'dragon'" in err and "centipede" in err and "Traceback" not in err


@pytest.mark.parametrize("flag", ["--screenshot", "--stats"])
def test_an_output_file_in_a_missing_folder_or_on_a_directory_is_refused_at_parse_time(tmp_path, capsys, flag):
    for bad, says in ((tmp_path / "missing" / "out", "does not exist"), (tmp_path, "is a directory")):
        with pytest.raises(SystemExit) as e:
            demo_main.parse_args(["--headless", flag, str(bad)])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert f"argument {flag}" in err and says in err


def test_the_bench_folder_must_be_creatable(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    with pytest.raises(SystemExit):
        demo_main.parse_args(["--bench", "--out", str(tmp_path / "file" / "bench")])
    assert "argument --out" in capsys.readouterr().err
    assert demo_main.parse_args(["--bench", "--out", str(tmp_path / "a" / "b")]).out == str(tmp_path / "a" / "b")


def test_without_pyglet_the_demo_names_the_demo_extra_and_exits_2(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pyglet", None)
    assert demo_main.main(["--headless", "--frames", "1"]) == 2
    err = capsys.readouterr().err
    assert "'demo' extra (pyglet not installed)" in err and "pip install 'ecs-loco[demo]'" in err


def test_the_bench_without_matplotlib_names_the_plot_extra_and_exits_2(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert demo_main.main(["--bench", "--seconds", "1", "--out", str(tmp_path / "bench")]) == 2
    assert "--bench needs the 'plot' extra" in capsys.readouterr().err
    assert not (tmp_path / "bench").exists()


@pytest.mark.parametrize(("value", "headless"), [("1", True), ("True", True), ("true", True), ("0", False),
                                                  ("", False), (None, False)])
def test_pyglet_headless_in_the_environment_reads_as_pyglet_reads_it(monkeypatch, value, headless):
    if value is None:
        monkeypatch.delenv("PYGLET_HEADLESS", raising=False)
    else:
        monkeypatch.setenv("PYGLET_HEADLESS", value)
    assert demo_main.env_headless() is headless


# ---------------------------------------------------------------------- drawing between ticks


@pytest.fixture(scope="module")
def walking_world(level):
    """The default scene (player, twin, gallery with twins), walking, after a few ticks."""
    from demo_game.world import DemoWorld

    w = DemoWorld(level)
    w.drive(1.0, 0.0, 0.3, False)
    for _ in range(40):
        w.tick()
    yield w
    w.sim.close()


def _segment_lengths(pose, plan):
    j = pose.chains
    return np.linalg.norm(j[plan.seg_chain, plan.seg_j + 1] - j[plan.seg_chain, plan.seg_j], axis=-1)


def test_a_pose_between_ticks_keeps_every_drawn_bone_length_and_lies_between_the_ticks(walking_world):
    w = walking_world
    plan = w.plan()
    before, after = w._poses
    assert before.matches(after) and len(plan.seg_chain) > 100  # procedural and keyframe legs
    l0, l1 = _segment_lengths(before, plan), _segment_lengths(after, plan)
    for t in (0.25, 0.5, 0.75):
        mid = w.pose_at(t)
        # A bone's drawn length is its length at the two ticks (blended where a clip's keys or a reach
        # clamp changed it a little): never the shortening of a straight-line blend.
        assert np.abs(_segment_lengths(mid, plan) - ((1 - t) * l0 + t * l1)).max() < 1e-12
        # Bodies move along the straight line between the ticks, and turn part of the way.
        want = before.frame_position + t * (after.frame_position - before.frame_position)
        assert np.abs(mid.frame_position - want).max() < 1e-12
        assert np.abs(mid.body_rotation @ np.swapaxes(mid.body_rotation, 1, 2) - np.eye(3)).max() < 1e-12
    moved = np.linalg.norm(after.chains - before.chains, axis=-1).max()
    assert moved > 1e-3  # the legs did move in that tick
    assert np.abs(w.pose_at(1.0).chains - after.chains).max() == 0.0
    assert np.abs(w.pose_at(0.0).chains - before.chains).max() < 1e-12


def test_a_linear_blend_of_the_same_ticks_would_shorten_bones_that_turn(walking_world):
    w = walking_world
    plan = w.plan()
    before, after = w._poses
    lerped = type(before)(after.generation, after.frame_position, after.body_rotation, after.section_yaw,
                          0.5 * (before.chains + after.chains), after.planted)
    kept = 0.5 * (_segment_lengths(before, plan) + _segment_lengths(after, plan))
    assert np.abs(_segment_lengths(w.pose_at(0.5), plan) - kept).max() < 1e-12
    shortened = kept - _segment_lengths(lerped, plan)
    assert shortened.max() > 1e-6  # what the rotation blend avoids
    assert shortened.min() > -1e-12


def test_after_a_respawn_the_drawn_pose_is_the_world_as_it_is_not_a_blend_across_it(level):
    from demo_game.world import DemoWorld

    w = DemoWorld(level, twins=False, gallery=False)
    try:
        for _ in range(3):
            w.tick()
        w.spawn_player("mech_spider", 0.0, 0.0, 0.0)  # repacks the world
        pose = w.pose_at(0.5)
        assert pose.generation == w.sim.world.generation
        x, _y, z = w.drawn_player_position(0.5)
        assert math.hypot(x, z) < 0.5
    finally:
        w.sim.close()


def test_the_rows_drawn_at_the_last_tick_are_those_of_the_world_itself(walking_world):
    w = walking_world
    plan = w.plan()
    eye = np.array([0.0, 5.0, 0.0])
    a = plan.build(w.sim.world, eye=eye)
    b = plan.build(w.sim.world, eye=eye, pose=w.pose_at(1.0))
    for kind in instances.Batch.KINDS:
        assert np.array_equal(instances.Batch.stack(getattr(a, kind)), instances.Batch.stack(getattr(b, kind))), kind


def test_blending_refuses_a_fraction_outside_the_tick(walking_world):
    before, after = walking_world._poses
    with pytest.raises(ValueError, match="t must lie within"):
        instances.blend_poses(before, after, 1.2)


def test_frustum_tests_keep_what_is_in_view_and_drop_what_is_behind_or_beside():
    vp = perspective(60.0, 16 / 9, 0.1, 100.0) @ look_at((0, 0, 5), (0, 0, 0))
    centres = np.array([[0.0, 0, 0], [0.0, 0, 10.0], [40.0, 0, 0], [3.0, 0, -1.0]])
    assert meshes.visible_spheres(vp, centres, 0.5).tolist() == [True, False, False, True]
    assert meshes.visible_spheres(vp, centres, 40.0).all()  # big enough to reach into view from anywhere
    fine, coarse = meshes.level_of_detail(vp, np.array([0.0, 0, 5]), centres, np.full(4, 0.5), coarse_below=0.1)
    assert fine.tolist() == [True, False, False, False] and coarse.tolist() == [False, False, False, True]


def test_instance_bounds_hold_every_vertex_of_the_instanced_mesh():
    rng = np.random.default_rng(4)
    a, b = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    rows = instances.segment_rows(a, b, rng.uniform(0.05, 0.3, 20), 0.05, (1.0, 0.0, 0.0))
    mesh = meshes.tapered_cylinder(7)
    centre, radius = meshes.instance_bounds(rows, mesh)
    m = rows[:, :16].reshape(-1, 4, 4).astype(float)
    v = np.concatenate([mesh.vertices[:, :3], np.ones((len(mesh.vertices), 1))], axis=1)
    world = np.einsum("nci,vc->nvi", m, v)[..., :3]
    assert np.all(np.linalg.norm(world - centre[:, None], axis=-1) <= radius[:, None] + 1e-6)


def box_triangles(centre, size):
    """A closed box: 8 corners ``(8, 3)`` and 12 outward triangles ``(12, 3)``."""
    v = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]) * size + centre
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6],
         [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return v, np.array(f)


def write_gltf_level(path):
    """A 24 m square floor with a raised crate and a wall, as a .gltf with its buffer embedded."""
    floor = (np.array([[-12, 0, -12], [12, 0, -12], [12, 0, 12], [-12, 0, 12]], float), np.array([[0, 2, 1], [0, 3, 2]]))
    meshes_ = [floor, box_triangles(np.zeros(3), np.array([2.0, 0.6, 2.0])),
               box_triangles(np.zeros(3), np.array([6.0, 1.5, 0.5]))]
    nodes = [{"name": "Floor", "mesh": 0}, {"name": "crate_raised", "mesh": 1, "translation": [2.0, 0.3, 3.0]},
             {"name": "Wall", "mesh": 2, "translation": [-3.0, 0.75, 4.0]}]
    blob, views, accessors, gl_meshes = b"", [], [], []
    for v, f in meshes_:
        for data, kind, ctype in ((np.asarray(v, "<f4"), "VEC3", 5126), (np.asarray(f, "<u4").reshape(-1), "SCALAR", 5125)):
            raw = data.tobytes()
            views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw)})
            acc = {"bufferView": len(views) - 1, "componentType": ctype, "count": len(data), "type": kind}
            if kind == "VEC3":
                acc["min"], acc["max"] = data.min(axis=0).tolist(), data.max(axis=0).tolist()
            accessors.append(acc)
            blob += raw + b"\0" * (-len(raw) % 4)
        gl_meshes.append({"primitives": [{"attributes": {"POSITION": len(accessors) - 2}, "indices": len(accessors) - 1}]})
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}], "nodes": nodes,
           "meshes": gl_meshes, "bufferViews": views, "accessors": accessors,
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}]}
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.slow
def test_a_gltf_level_is_the_ground_and_the_picture_and_a_spider_walks_on_it(tmp_path):
    from demo_game.world import DemoWorld

    lv = gltf_level(write_gltf_level(tmp_path / "level.gltf"))
    assert [m["name"] for m in lv.meshes] == ["Floor", "crate_raised", "Wall"]
    assert lv.spawn == pytest.approx((0.0, 0.0)) and not lv.lanes
    assert lv.terrain.ground_at(2.0, 3.0)[0] == pytest.approx(0.6)  # the crate's top
    mesh, ranges, boxes = meshes.level_mesh(lv.meshes)
    assert mesh.triangles == 2 + 12 + 12 and ranges[:, 1].tolist() == [6, 36, 36]
    assert np.allclose(mesh.vertices[:6, 3:], [0.0, 1.0, 0.0])  # the floor faces up
    assert np.allclose(boxes[2], [[-6.0, 0.0, 3.75], [0.0, 1.5, 4.25]])
    spots = crowd_spots(lv, 12, seed=0)
    assert len(spots) == 12
    assert np.all((np.abs(spots[:, 0] + 3.0) > 3.0 + 2.5) | (np.abs(spots[:, 1] - 4.0) > 0.25 + 2.5))
    w = DemoWorld(lv, twins=False, gallery=True)
    assert not w.gallery
    w.drive(1.0, 0.0, 0.0, False)
    for _ in range(60):
        w.tick()
    pos, _ = w.player_pose()
    assert pos[2] > 0.3 and 0.1 < pos[1] < 1.5


def test_a_level_that_cannot_be_read_exits_2_naming_the_flag(tmp_path, capsys):
    pytest.importorskip("pyglet")
    assert demo_main.parse_args(["--level", "x.glb"]).level == "x.glb"
    assert demo_main.main(["--headless", "--level", str(tmp_path / "missing.gltf")]) == 2
    assert "--level:" in capsys.readouterr().err


def test_a_crowd_keeps_apart_with_the_separation_system_and_a_lone_player_has_none(tmp_path):
    import esper

    from demo_game.world import DemoWorld
    from ecs_loco.systems.separation import Separation

    lv = gltf_level(write_gltf_level(tmp_path / "level.gltf"))
    crowd = DemoWorld(lv, crowd=3, twins=False, gallery=False)
    with crowd.sim.esper_world():
        assert esper.get_processor(Separation) is not None
    # Two of the crowd on top of each other: the separation pushes them apart within a second.
    a, b = crowd.player, crowd.crowd[0]
    crowd.sim.despawn(b)
    pos, yaw = crowd.player_pose()
    b = crowd.sim.spawn("spider", x=float(pos[0]) + 0.3, z=float(pos[2]), heading_deg=math.degrees(yaw))
    crowd.crowd[0] = b
    crowd.sim.drive(b, forward=1.0)
    for _ in range(60):
        crowd.tick()
    pa, pb = crowd.sim.pose(a).body_position, crowd.sim.pose(b).body_position
    assert np.hypot(*(pa - pb)[[0, 2]]) > 1.0
    alone = DemoWorld(lv, twins=False, gallery=False)
    with alone.sim.esper_world():
        assert esper.get_processor(Separation) is None


# ---------------------------------------------------------------------------------------------- mesh features


def _closed_and_outward(v, f):
    """Every edge shared by two faces in opposite directions, and a positive enclosed volume."""
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    edges = set(map(tuple, e.tolist()))
    t = np.asarray(v, float)[f]
    volume = np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0
    return len(edges) == len(e) and all((b, a) in edges for a, b in edges), volume


def test_each_mesh_feature_is_a_closed_solid_facing_outward(level):
    from demo_game import mesh_features as mf

    for v, f in (mf.tower_mesh(1.4, 4.5), mf.arch_mesh(16.0, 2.6, 0.3, 3.0), mf.overhang_mesh(3.0, 3.0, 6.0)):
        closed, volume = _closed_and_outward(v, f)
        assert closed and volume > 1.0
    fs = level.features
    for name in ("tower", "overhang"):  # top and sides together are the whole solid, as placed
        top, sides = fs.named(name), fs.named(f"{name} sides")
        closed, volume = _closed_and_outward(top.vertices, np.concatenate([top.faces, sides.faces]))
        assert closed and volume > 1.0
    for name in ("arch", "platform"):
        closed, volume = _closed_and_outward(fs.named(name).vertices, fs.named(name).faces)
        assert closed and volume > 0.5


def test_the_levels_ground_holds_the_features_with_their_flags(level):
    from ecs_loco import MeshGround

    g, fs = level.terrain, level.features
    assert isinstance(g, MeshGround)
    for f in fs.features:
        assert f.mesh_id in g.mesh_ids
        assert g.climbable(f.mesh_id) == (f.name != "platform")
    # The sides are walls of a walkable mesh (a non-climber stops at them) that a climber may climb.
    assert not fs.named("tower sides").untraversable and not fs.named("overhang sides").untraversable
    assert fs.named("tower sides").climbable and fs.named("overhang sides").climbable
    assert not fs.named("tower").untraversable and not fs.named("arch").untraversable
    # The heightfield is not climbable (as a Terrain never is): mesh 0 is its grid.
    assert not g.climbable(0)


def test_the_arch_is_ground_on_its_deck_and_over_open_ground_beneath(level):
    x, z = level.features.named("arch").vertices.mean(axis=0)[[0, 2]]
    ground_below = float(level.heightfield.height_at(x, z))
    deck = float(level.terrain.height_at(x, z))
    assert deck - ground_below > 2.4  # the deck, seen from the sky
    under = float(level.terrain.height_at(x, z, below=ground_below + 1.0))
    assert under == pytest.approx(ground_below, abs=0.05)  # from a body under it: the ground


def test_the_tower_top_is_ground_and_the_shelf_has_a_ceiling_under_it(level):
    fs = level.features
    top = fs.named("tower").vertices[fs.named("tower").faces].reshape(-1, 3)
    tx, tz = top.mean(axis=0)[[0, 2]]
    assert float(level.terrain.height_at(tx, tz)) > float(level.heightfield.height_at(tx, tz)) + 4.0
    # Straight up from under the shelf, a cast hits its underside (a face pointing down).
    v = fs.named("overhang").vertices
    x, z = v[:, 0].max() - 1.0, v[:, 2].mean()
    g = float(level.heightfield.height_at(x, z))
    hits = level.terrain.raycast(np.array([[x, g + 0.5, z]]), np.array([[0.0, 1.0, 0.0]]), 10.0)
    assert hits.hit[0] and hits.normal[0, 1] < -0.99 and hits.mesh[0] == fs.named("overhang sides").mesh_id


def test_the_platform_rests_eases_and_returns_within_its_period():
    from demo_game.mesh_features import Platform

    p = Platform(np.array([6.0, 0.0, 0.0]), period=24.0, dwell=4.0)
    assert p.fraction(0.0) == 0.0 and p.fraction(3.9) == 0.0
    assert p.fraction(12.0) == 1.0 and p.fraction(15.9) == 1.0
    assert 0.0 < p.fraction(6.0) < p.fraction(8.0) < p.fraction(10.0) < 1.0
    assert p.fraction(24.0) == 0.0
    assert np.allclose(p.matrix(12.0)[:3, 3], [6.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="dwell"):
        Platform(np.zeros(3), period=8.0, dwell=4.0)


def test_a_spider_on_the_platform_rides_it_with_planted_feet_still_on_it():
    from demo_game.mesh_features import FeatureLayout
    from demo_game.world import DemoWorld
    from ecs_loco.components import TipConstraint

    lv = build_level(features=FeatureLayout(platform_dwell=0.0, platform_period=8.0))
    fs = lv.features
    x, _, z = fs.named("platform").vertices.mean(axis=0)
    w = DemoWorld(lv, twins=False, gallery=False, spawn=(float(x), float(z), 90.0))
    start, _ = w.player_pose()
    for _ in range(90):
        w.tick()
    moved = fs.platform.matrix(w.sim.time)[:3, 3]
    p, _ = w.player_pose()
    assert moved[0] > 1.0
    assert p[0] - start[0] == pytest.approx(moved[0], abs=0.05)  # carried, not left behind
    planted = w.sim.world.limb[TipConstraint].planted
    feet = w.sim.world.joints[np.arange(w.sim.world.L), w.sim.world.joint_count - 1]
    top = fs.named("platform").vertices[:, 1].max()
    assert planted.any() and np.allclose(feet[planted, 1], top, atol=0.02)


@pytest.mark.slow
def test_save_level_writes_the_built_in_level_for_the_level_flag_with_its_flags(tmp_path, level):
    from demo_game.level_file import level_parts

    out = tmp_path / "demo_level.glb"
    assert demo_main.main(["--save-level", str(out)]) == 0
    back = gltf_level(out)
    names = [m["name"] for m in back.meshes]
    assert names == [p["name"] for p in level_parts(level)]
    flags = {m["name"]: (m["untraversable"], m["climbable"], m["raised"]) for m in back.meshes}
    assert flags["tower sides"] == (False, True, False) and flags["arch"] == (False, True, False)
    assert flags["ground"] == (False, False, False) and flags["platform"] == (False, False, True)
    for x, z in ((2.5, 6.0), (7.5, 14.0), (10.0, 30.0)):  # the arch's deck, the tower's top, the plateau
        assert float(back.terrain.height_at(x, z)) == pytest.approx(float(level.terrain.height_at(x, z)), abs=1e-4)


def test_shadows_fall_on_the_features_and_elsewhere_on_the_heightfield(level):
    from demo_game.level import ShadowGround

    sg = ShadowGround(level)
    x = np.array([2.5, 0.0, -20.0, 30.0])
    z = np.array([6.0, -2.0, 20.0, -30.0])  # the arch's deck, the spawn, the forest, the bumpy field
    h = sg.height_at(x, z, below=np.full(4, 10.0))
    assert h[0] == pytest.approx(float(level.terrain.height_at(2.5, 6.0)), abs=1e-9) and h[0] > 2.4
    assert np.allclose(h[1:], level.heightfield.height_at(x[1:], z[1:], below=np.full(3, 10.0)))
    n = sg.normal_at(x, z, below=np.full(4, 10.0))
    assert n.shape == (4, 3) and np.allclose(np.linalg.norm(n, axis=1), 1.0)
