"""The demo game for real: a headless window through Mesa's software OpenGL, pixels read back.

One App is shared by the module (building it bakes a clip and compiles the
shaders); tests that change its state put it back.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pyglet = pytest.importorskip("pyglet")
pyglet.options["headless"] = True

ROOT = Path(__file__).resolve().parents[1]
DT = 1 / 60


@pytest.fixture(scope="module")
def app():
    try:
        import pyglet.window

        from demo_game.app import App

        a = App(1280, 720, creature="spider", twins=False, gallery=False, visible=False)
    except (ImportError, OSError, pyglet.gl.ContextException, pyglet.window.NoSuchConfigException) as e:
        pytest.skip(f"no headless OpenGL here: {type(e).__name__}: {e}")
    a.run_frames(3)
    yield a
    a.close()


def press(app, symbol, release=False):
    """Send a key event the way the window system does: queued, then delivered by the event pump."""
    app.window.dispatch_event("on_key_release" if release else "on_key_press", symbol, 0)
    app.window.dispatch_events()


def frames(app, n):
    for _ in range(n):
        app.frame(DT)


def still_image(app):
    """Render the current state again without advancing anything."""
    app.render()
    return app.pixels().astype(np.int32)


@pytest.mark.slow
def test_the_window_is_1280_by_720_and_shows_sky_and_ground(app):
    img = still_image(app)
    assert img.shape == (720, 1280, 3)
    top = img[:20, 600:680].mean(axis=(0, 1))
    bottom = img[-40:, 600:680].mean(axis=(0, 1))
    assert top[2] > top[0]  # bluish sky
    assert bottom[1] > bottom[0] and bottom[1] > bottom[2]  # green ground


@pytest.mark.slow
def test_the_creature_is_drawn_where_the_camera_points(app):
    from demo_game.transforms import project

    frames(app, 30)  # let the follow camera settle on the creature
    pos, _ = app.world.player_pose()
    w, h = app.window.get_framebuffer_size()
    px, py = project(app.frame_uniforms().view_proj, pos[None], w, h)[0]
    assert abs(px - w / 2) < 0.1 * w and abs(py - h / 2) < 0.15 * h
    with_creature = still_image(app)
    app.scene.hidden |= {"sphere", "joint", "cylinder", "shadows"}
    try:
        without = still_image(app)
    finally:
        app.scene.hidden.clear()
    diff = np.abs(with_creature - without).sum(axis=2) > 30
    ys, xs = np.nonzero(diff)
    assert len(xs) > 2000  # a creature, not a speck
    row = h - py  # image rows run top-down
    assert abs(np.median(xs) - px) < 80 and abs(np.median(ys) - row) < 80


@pytest.mark.slow
def test_holding_w_walks_the_creature_forward(app):
    from pyglet.window import key

    start, yaw = app.world.player_pose()
    press(app, key.W)
    try:
        assert app.keys[key.W]
        frames(app, 90)
    finally:
        press(app, key.W, release=True)
    end, _ = app.world.player_pose()
    heading = np.array([math.sin(yaw), 0.0, math.cos(yaw)])
    assert (end - start) @ heading > 0.5
    frames(app, 5)
    assert not app.keys[key.W]


def test_space_pauses_and_period_steps_one_tick(app):
    from pyglet.window import key

    press(app, key.SPACE)
    try:
        tick = app.world.sim.tick
        frames(app, 5)
        assert app.world.sim.tick == tick
        press(app, key.PERIOD)
        assert app.world.sim.tick == tick + 1
    finally:
        press(app, key.SPACE)
    assert not app.paused


@pytest.mark.parametrize("symbol, view", [("_5", "targets"), ("_6", "rays"), ("_7", "awareness"), ("_8", "com"),
                                          ("_9", "support"), ("_0", "traversability")])
def test_each_debug_view_changes_the_image(app, symbol, view):
    from pyglet.window import key

    app.paused = True
    try:
        base = still_image(app)
        press(app, getattr(key, symbol))
        assert view in app.debug_views
        shown = still_image(app)
        press(app, getattr(key, symbol))
        assert view not in app.debug_views
        again = still_image(app)
    finally:
        app.paused = False
    changed = (np.abs(shown - base).sum(axis=2) > 30).sum()
    assert changed > 60, f"{view} changed only {changed} pixels"  # at least a line across the creature
    assert (np.abs(again - base).sum(axis=2) > 30).sum() < 20  # and toggling it off restores the image


def test_parameter_keys_change_the_live_creature_at_once(app):
    from pyglet.window import key

    before = app.world.player_params()
    for symbol in (key.X, key.V, key.N):
        press(app, symbol)
    after = app.world.player_params()
    assert after["step_size"] > before["step_size"]
    assert after["step_height"] > before["step_height"]
    assert after["body_weight"] > before["body_weight"]
    for symbol in (key.Z, key.C, key.B):
        press(app, symbol)
    restored = app.world.player_params()
    for k in ("step_size", "step_height", "body_weight"):
        assert restored[k] == pytest.approx(before[k])


def test_number_keys_swap_the_creature_at_the_camera_focus(app):
    from pyglet.window import key

    focus = app.camera.focus.copy()
    press(app, key._2)
    try:
        assert app.world.player_name == "mech_spider"
        assert app.world.sim.spec(app.world.player).name == "mech_spider"
        pos, _ = app.world.player_pose()
        assert math.hypot(pos[0] - focus[0], pos[2] - focus[2]) < 0.5
        frames(app, 2)
    finally:
        press(app, key._1)
    assert app.world.player_name == "spider"


def test_k_brings_in_a_keyframe_twin_beside_the_player(app):
    from pyglet.window import key

    assert app.world.counts()[1] == 0
    press(app, key.K)
    try:
        frames(app, 2)
        assert app.world.counts()[1] == 1
        twin = app.world.sim.animated_pose(app.world.twin)["position"]
        pos, _ = app.world.player_pose()
        assert 1.0 < math.hypot(*(twin - pos)[[0, 2]]) < 6.0
    finally:
        press(app, key.K)
    assert app.world.counts()[1] == 0


def test_the_interactive_loop_draws_frames_until_the_app_exits(app):
    n = len(app.timings)
    pyglet.clock.schedule_once(lambda dt: pyglet.app.exit(), 0.5)
    app.run()
    ran = app.timings[n:]
    assert len(ran) >= 5
    assert all(0 < t[0] < 1000 for t in ran)  # frame times are the clock's intervals, in ms


def test_a_window_built_after_the_interactive_loop_sets_up_and_draws(app):
    from demo_game.app import new_window
    from pyglet import gl

    pyglet.clock.schedule_once(lambda dt: pyglet.app.exit(), 0.2)
    app.run()
    win = new_window(96, 64, visible=False)
    try:
        win.switch_to()
        gl.glClearColor(0.25, 0.5, 0.75, 1.0)
        win.clear()
        assert win.get_size() == (96, 64)
        assert win.projection is not None
    finally:
        win.close()
        app.window.switch_to()


@pytest.mark.slow
def test_hud_shows_timings_and_the_live_parameters(app):
    frames(app, 20)
    text = "\n".join(app.hud_text())
    assert "FPS" in text and "sim" in text and "render" in text
    assert "spider" in text and "step size" in text and "body weight" in text


def test_the_terrain_draws_skirts_only_where_its_level_of_detail_changes_or_the_grid_ends(app):
    t = app.scene["terrain"]
    f = app.frame_uniforms()
    picks = t.selection(f.view_proj, f.camera_pos)
    tiles, skirts = sum(t.tiles_drawn), sum(t.skirts_drawn)
    assert tiles > 0 and 0 < skirts < 4 * tiles
    _m, ranges, _b, sides, *_ = t.levels[0]
    drawn = {tuple(r) for r in picks[0][t.tiles_drawn[0]:].tolist()}
    for tile in np.flatnonzero(np.isin(ranges[:, 0], picks[0][:t.tiles_drawn[0], 0])):
        for first, count, across in sides[tile]:
            if across >= 0 and across in set(np.flatnonzero(np.isin(ranges[:, 0], picks[0][:, 0]))):
                assert (first, count) not in drawn  # the same level across: a shared edge, no skirt


def _env_without_display():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    env.pop("PYGLET_HEADLESS", None)
    return env


def test_without_a_display_it_says_to_use_headless_and_exits_2():
    r = subprocess.run([sys.executable, "-m", "demo_game"], env=_env_without_display(), cwd=ROOT,
                       check=False, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
    assert len(lines) == 1 and "--headless" in lines[0]


@pytest.mark.slow
def test_pyglet_headless_in_the_environment_runs_the_demo_without_a_display(tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    env = dict(_env_without_display(), PYGLET_HEADLESS="1")
    r = subprocess.run([sys.executable, "-m", "demo_game", "--frames", "2", "--screenshot", str(shot)], env=env,
                       cwd=ROOT, check=False, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert Image.open(shot).size == (1280, 720)


@pytest.mark.slow
def test_headless_cli_saves_a_1280x720_screenshot_and_stats(tmp_path):
    from PIL import Image

    shot, stats = tmp_path / "shot.png", tmp_path / "stats.json"
    r = subprocess.run([sys.executable, "-m", "demo_game", "--headless", "--crowd", "3", "--frames", "4",
                        "--screenshot", str(shot), "--stats", str(stats)], env=_env_without_display(), cwd=ROOT,
                       check=False, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert Image.open(shot).size == (1280, 720)
    s = json.loads(stats.read_text())
    assert s["frames"] == 4 and s["procedural_creatures"] == 3
    for k in ("fps_mean", "sim_ms_mean", "render_ms_mean", "sim_seconds", "wall_seconds"):
        assert s[k] > 0
    assert s["warmup_frames"] == 1


@pytest.mark.slow
def test_bench_for_one_second_writes_its_files(tmp_path):
    out = tmp_path / "bench"
    r = subprocess.run([sys.executable, "-m", "demo_game", "--bench", "--seconds", "1", "--out", str(out)],
                       env=_env_without_display(), cwd=ROOT, check=False, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    for name in ("bench.json", "bench_frames.csv", "bench_fps.png", "bench_table.md"):
        assert (out / name).stat().st_size > 0, name
    data = json.loads((out / "bench.json").read_text())
    assert set(data["runs"]) == {"idle keyframe", "idle procedural", "walking keyframe", "walking procedural"}
    assert all(r_["summary"]["frames"] > 0 for r_ in data["runs"].values())
    table = (out / "bench_table.md").read_text()
    assert "323" in table and "procedural/keyframe" in table
    assert "walking procedural" in r.stderr  # progress


# ---------------------------------------------------------------------- the beyond-the-thesis switches in the demo


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_each_f_key_flips_its_body_switch_on_the_creature_and_the_hud_says_so(app, n):
    from pyglet.window import key

    from demo_game import features as ft

    f = ft.FEATURES[n - 1]
    sim = app.world.sim
    assert sim.params(app.world.player)[f.switch]
    press(app, getattr(key, f"F{n}"))
    try:
        assert not sim.params(app.world.player)[f.switch]
        assert f"{f.key} {f.label} off" in app.hud_text()[3]
        assert all(sim.params(app.world.player)[s] for s in ft.SWITCHES if s != f.switch)
    finally:
        press(app, getattr(key, f"F{n}"))
    assert sim.params(app.world.player)[f.switch]
    assert f"{f.key} {f.label} ON" in app.hud_text()[3]


def test_i_shows_the_feature_explanations_over_the_scene_and_hides_them_again(app):
    from pyglet.window import key

    app.paused = True
    try:
        base = still_image(app)
        press(app, key.I)
        assert app.hud.show_features
        shown = still_image(app)
        press(app, key.I)
        again = still_image(app)
    finally:
        app.paused = False
    changed = np.abs(shown - base).sum(axis=2) > 30
    assert changed.sum() > 20000  # a panel of some twenty lines of text
    _ys, xs = np.nonzero(changed)
    assert np.median(xs) > 640  # on the right, clear of the status lines and the help
    assert (np.abs(again - base).sum(axis=2) > 30).sum() < 20


@pytest.mark.slow
def test_dust_puffs_appear_where_feet_land_and_g_turns_them_off(app):
    from pyglet.window import key

    from demo_game.transforms import project

    assert app.world.dust_on
    app.autodrive = (1.0, 0.0, 0.0, False)
    try:
        for _ in range(240):
            app.frame(DT)
            live = app.world.dust.live
            if len(live) and app.world.dust.age[live].min() < 0.1:
                break
    finally:
        app.autodrive = None
    app.paused = True
    try:
        live = app.world.dust.live
        assert len(live), "no foot landed in 240 frames of walking"
        with_dust = still_image(app)
        app.scene.hidden.add("dust")
        without = still_image(app)
        app.scene.hidden.discard("dust")
        w, h = app.window.get_framebuffer_size()
        px = project(app.frame_uniforms().view_proj, app.world.dust.position[live], w, h)
        changed = np.abs(with_dust - without).sum(axis=2) > 20
        ys, xs = np.nonzero(changed)
        assert len(xs) > 30
        # Every changed pixel lies near some puff's landing point.
        d = np.hypot(xs[:, None] - px[None, :, 0], ys[:, None] - (h - px[None, :, 1]))
        assert np.all(d.min(axis=1) < 80)
        press(app, key.G)
        assert not app.world.dust_on and len(app.world.dust.live) == 0
        assert (np.abs(still_image(app) - without).sum(axis=2) > 20).sum() == 0
    finally:
        app.paused = False
        if not app.world.dust_on:
            press(app, key.G)
    assert app.world.dust_on


def test_the_support_polygon_is_drawn_green_inside_and_red_outside(app):
    w = app.world.sim.world
    had, saved = hasattr(w, "support_margin"), getattr(w, "support_margin", None)
    app.paused = True
    base = still_image(app)
    app.debug_views.add("support")
    counts = {}
    try:
        for value in (0.2, -0.1):
            w.support_margin = np.full(w.B, value)  # what gait7's systems write every tick
            img = still_image(app)
            drawn = np.abs(img - base).sum(axis=2) > 30  # the polygon's lines and the COM cross
            r, g, b = img[..., 0], img[..., 1], img[..., 2]
            counts[value] = ((drawn & (g > r + 60) & (g > b)).sum(), (drawn & (r > g + 120) & (r > b + 120)).sum())
    finally:
        app.debug_views.discard("support")
        app.paused = False
        if had:
            w.support_margin = saved
        else:
            del w.support_margin
    green_in, red_in = counts[0.2]
    green_out, red_out = counts[-0.1]
    assert green_in > 40 and red_out > 40
    assert red_out > 5 * red_in and green_in > 5 * green_out


@pytest.mark.slow
def test_thesis_flag_starts_with_every_switch_off(tmp_path):
    stats = tmp_path / "stats.json"
    r = subprocess.run([sys.executable, "-m", "demo_game", "--headless", "--thesis", "--no-twins", "--frames", "2",
                        "--stats", str(stats)], env=_env_without_display(), cwd=ROOT,
                       check=False, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    s = json.loads(stats.read_text())
    assert s["features"] == {k: False for k in
                             ("stable_lift", "speed_gait", "adaptive_steps", "multi_joint_ik", "joint_limits", "crawl")}
    from demo_game.__main__ import parse_args

    assert parse_args(["--thesis"]).thesis and not parse_args([]).thesis


def test_the_help_lists_the_switch_panel_and_dust_keys(app):
    from demo_game.hud import HELP

    keys = dict(HELP)
    assert "F1-F6" in keys and "I" in keys and "G" in keys
    assert all(f in keys["F1-F6"] for f in ("lift", "gait", "steps", "fabrik", "limits", "crawl"))
    shown = {key.text: what.text for key, what in app.hud.help_rows}
    assert "F1-F6" in shown and "dust" in shown["G"]


def test_every_help_key_sits_on_the_row_of_what_it_does_inside_the_backdrop(app):
    from demo_game.hud import HELP

    rows = app.hud.help_rows
    assert [(k.text, d.text) for k, d in rows] == HELP
    back = app.hud.help_back
    for key, what in rows:
        assert key.y == what.y, (key.text, key.y, what.y)
        assert what.x + what.content_width <= back.x + back.width, what.text
        assert back.y <= key.y and key.y + key.content_height <= back.y + back.height, key.text
    assert len({k.y for k, _ in rows}) == len(rows)


# ---------------------------------------------------------------------- pacing: real time, or saying it is not


def test_when_the_ticks_cannot_keep_up_the_hud_says_slow_motion_and_by_how_much(app):
    from demo_game.app import MAX_FRAME

    app.recent_pace.clear()
    try:
        for _ in range(6):
            app.frame(2 * MAX_FRAME)  # a frame twice as long as the loop ever catches up on
        pace = app.pace()
        assert pace <= 0.5 + 1e-9
        assert f"SLOW MOTION \u00d7{pace:.2f}" in app.hud_text()[4]
    finally:
        app.recent_pace.clear()
    frames(app, 70)  # real time again: one tick a 1/60 s frame
    assert app.pace() == pytest.approx(1.0)
    assert "SLOW MOTION" not in app.hud_text()[4]


def test_frames_are_drawn_between_ticks_by_the_fraction_the_accumulator_holds(app):
    app.accumulator = 0.25 * app.world.sim.dt
    assert app.blend_fraction() == pytest.approx(0.25)
    app.paused = True
    try:
        assert app.blend_fraction() == 1.0  # paused (and stepping with "."): the last tick itself
    finally:
        app.paused = False


def test_stats_leave_out_the_warm_up_and_give_game_and_real_seconds():
    from demo_game.app import WARMUP_FRAMES, summarise

    timings = [(5000.0, 4000.0, 900.0, 1)] + [(20.0, 8.0, 10.0, 1)] * 200  # a compile in the first frame
    s = summarise(timings, tick_s=1 / 60)
    assert s["frames"] == 201 and s["warmup_frames"] == WARMUP_FRAMES
    assert s["fps_mean"] == pytest.approx(50.0)
    assert s["wall_seconds"] == pytest.approx((201 - WARMUP_FRAMES) * 0.020)
    assert s["sim_seconds"] == pytest.approx((201 - WARMUP_FRAMES) / 60)
    assert s["sim_wall_ratio"] == pytest.approx(1000 / 60 / 20)
    assert s["tick_ms_mean"] == pytest.approx(8.0)
    assert summarise(timings[:4])["warmup_frames"] == 1


#: The shared models sit beside the repository (a git worktree is one level deeper); never part of it.
FOX = next((p / "shared" / "models" / "fox" / "Fox.glb" for p in ROOT.parents
            if (p / "shared" / "models" / "fox" / "Fox.glb").is_file()), ROOT.parent / "shared" / "models" / "fox" / "Fox.glb")


@pytest.mark.slow
def test_the_model_view_frames_the_living_fox_pair_and_l_layers_its_first_clip():
    if not FOX.exists():
        pytest.skip(f"no Fox model at {FOX}")
    from pyglet.window import key

    import ecs_loco
    from demo_game.app import App
    from demo_game.skinning import procedural_matrices
    from demo_game.transforms import project

    spec = ecs_loco.load_gltf(FOX, scale=0.01)
    app = App(480, 270, creature="spider", twins=False, gallery=False, visible=False, model=spec)
    try:
        show = app.showcase
        player_distance = app._player_view[0]
        frames(app, 30)  # fixed 1/60 s frames: how far the camera eases does not hang on the machine's speed
        # Framed: the camera looks at the pair from a few metres, and both bodies are inside the picture.
        assert np.linalg.norm(app.camera.focus - show.centre()) < 0.5 and app.camera.distance < 5.0
        poses = show.poses()
        bodies = poses[:, spec.rig.body_joint, :3, 3]
        px = project(app.camera.view_proj(480 / 270), bodies, 480, 270)
        assert np.all((px > 0) & (px < [480, 270]))
        # Drawn with the living body, not the legs-only solve riding on a rigid body.
        assert np.array_equal(poses[0], show.sim.bone_matrices(show.proc))
        assert np.abs(poses[0] - procedural_matrices(show.sim, spec, [show.proc])[0]).max() > 1e-3
        calls = []
        real = show.sim.layer_clip
        show.sim.layer_clip = lambda c, clip, *a, **k: (calls.append((c, clip)), real(c, clip, *a, **k))
        press(app, key.L)
        assert show.layered and calls[-1] == (show.proc, "Survey")
        frames(app, 5)
        layered = show.poses()
        assert np.all(np.isfinite(layered))
        show.restart()  # a respawned copy is a new creature: the layer follows it
        assert calls[-1] == (show.proc, "Survey")
        press(app, key.L)
        assert not show.layered and calls[-1] == (show.proc, None)
        press(app, key.M)  # hiding the model gives the camera back to the player, eased
        frames(app, 90)
        assert app.camera.distance == pytest.approx(player_distance, rel=0.05)
        assert np.linalg.norm(app.camera.focus - app.world.player_pose()[0]) < 0.5
    finally:
        app.close()


def test_a_gltf_level_is_drawn_as_the_ground_under_the_creature(tmp_path):
    from demo_game.app import App
    from demo_game.level import gltf_level
    from tests.test_demo_units import write_gltf_level

    app = App(480, 270, creature="spider", twins=False, gallery=False, visible=False,
              level=gltf_level(write_gltf_level(tmp_path / "level.gltf")))
    try:
        frames(app, 10)
        assert app.scene["terrain"].levels[0][0].name == "level"
        img = app.pixels().astype(int)
        # Below the horizon the floor is drawn (green checker), not the sky's blue.
        low = img[200:260, :, :]
        assert (low[..., 1] > low[..., 2] + 20).mean() > 0.5
        app.scene.hidden.add("terrain")
        app.render()
        bare = app.pixels().astype(int)[200:260]
        assert (bare[..., 1] > bare[..., 2] + 20).mean() < 0.1
    finally:
        app.close()


def test_o_draws_the_bone_capsules_red_where_two_legs_are_forced_into_contact(app):
    from pyglet.window import key

    w = app.world.sim.world
    rows = app.world.player_limb_rows()
    a, b = int(rows[0]), int(rows[2])  # two legs of the player on one side
    saved = w.joints.copy()
    app.paused = True
    base = still_image(app)
    press(app, key.O)
    try:
        assert "capsules" in app.debug_views
        apart = still_image(app)
        touching_before = debug_red(apart, base)
        w.joints[b] = w.joints[a] + np.array([0.02, 0.0, 0.0])  # leg b laid 2 cm beside leg a: capsules overlap
        forced = still_image(app)
        touching = debug_red(forced, base)
    finally:
        w.joints[:] = saved
        press(app, key.O)
        app.paused = False
    assert "capsules" not in app.debug_views
    assert (np.abs(apart - base).sum(axis=2) > 30).sum() > 200  # the capsules are drawn
    assert touching_before < 20 and touching > 150  # red only where legs touch


def debug_red(img, base):
    """Pixels changed from ``base`` to the contact red of the debug views."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((np.abs(img - base).sum(axis=2) > 30) & (r > 150) & (r > 3 * g) & (r > 3 * b)).sum())


def test_f_shows_the_players_footfall_diagram_with_stance_bars_and_swings(app):
    from pyglet.window import key

    from demo_game import debug

    app.world.drive(1.0, 0.0, 0.0, False)
    press(app, key.F)
    try:
        for _ in range(90):  # a second and a half of walking, ticked at the fixed rate
            app.world.tick()
        img = still_image(app)
        x, y, wd, ht = app.hud.footfall_rect
        H = img.shape[0]
        panel = img[H - (y + ht): H - y, x: x + wd]  # the bars (pixel rows run top first)
        stance = np.all(np.abs(panel - np.array(debug.STANCE_RGBA[:3])) < 40, axis=2)
        history = app.world.footfall_history()
        assert history.shape[1] == len(app.world.foot_names()) >= 4
        assert history[-60:].any(axis=0).all() and (~history[-60:]).any(axis=0).all()  # every foot lands and lifts
        assert stance.mean() > 0.2  # light bars where feet were planted
        assert (~stance).mean() > 0.1  # and gaps where they swung (or before the record began)
    finally:
        app.world.drive(0.0, 0.0, 0.0, False)
        press(app, key.F)
    after = still_image(app)[H - (y + ht): H - y, x: x + wd]
    assert np.all(np.abs(after - np.array(debug.STANCE_RGBA[:3])) < 40, axis=2).mean() < 0.05


def test_the_levels_mesh_features_are_drawn_and_the_platform_where_it_has_moved(app):
    from demo_game.transforms import project

    app.paused = True
    saved = (app.camera.focus.copy(), app.camera.yaw, app.camera.pitch, app.camera.distance)
    try:
        fs = app.level.features
        app.camera.snap(fs.named("arch").vertices.mean(axis=0))
        app.camera.yaw, app.camera.pitch, app.camera.distance = 0.0, math.radians(20.0), 16.0
        shown = still_image(app)
        app.scene.hidden.add("features")
        bare = still_image(app)
        app.scene.hidden.discard("features")
        assert (np.abs(shown - bare).sum(axis=2) > 30).mean() > 0.05  # the arch and its neighbours fill the view
        # The platform is drawn where the ground has it: its top centre projects onto platform-coloured pixels.
        w, h = app.window.get_framebuffer_size()
        m = app.world.platform_matrix(app.blend_fraction())
        top = fs.named("platform").vertices
        centre = np.r_[top[:, [0, 2]].mean(axis=0), top[:, 1].max()][[0, 2, 1]] + m[:3, 3]
        px, py = project(app.frame_uniforms().view_proj, centre[None], w, h)[0]
        if 0 <= px < w and 0 <= py < h:
            r, g, b = shown[int(h - 1 - py), int(px)]
            assert b > r and b > g  # blue-grey metal
    finally:
        app.camera.focus, app.camera.yaw, app.camera.pitch, app.camera.distance = saved
        app.paused = False
