"""GPU skinning, headless: the Fox drawn into an offscreen window from its solved pose and from its own clip."""

from __future__ import annotations

import numpy as np
import pytest

import ecs_loco
from ecs_loco import Simulation, Terrain
from tests import rigs
from tests.test_gltf_import import _model

pyglet = pytest.importorskip("pyglet")
pyglet.options["headless"] = True

BACKGROUND = (0.55, 0.7, 0.9)
W, H = 320, 240


@pytest.fixture(scope="module")
def window():
    from pyglet.gl import ContextException
    from pyglet.window import NoSuchDisplayException

    from demo_game.app import new_window

    try:
        win = new_window(width=W, height=H, visible=False)
    except (NoSuchDisplayException, ContextException) as e:  # no EGL here means no GL test
        pytest.skip(f"no headless OpenGL context: {e}")
    yield win
    win.close()


def _render(window, model, poses, eye, target, path=None):
    from pyglet import gl

    from demo_game.skinning import SkinFrame, view_projection

    window.switch_to()
    gl.glViewport(0, 0, W, H)
    gl.glClearColor(*BACKGROUND, 1.0)
    gl.glEnable(gl.GL_DEPTH_TEST)
    # As the demo's scene draws: back faces culled, so a mesh wound the wrong way would vanish.
    gl.glEnable(gl.GL_CULL_FACE)
    gl.glFrontFace(gl.GL_CCW)
    gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
    model.draw(SkinFrame(view_projection(eye, target, 40.0, W / H)), poses)
    buf = (gl.GLubyte * (W * H * 4))()
    gl.glReadPixels(0, 0, W, H, gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, buf)
    img = np.frombuffer(buf, np.uint8).reshape(H, W, 4)[::-1, :, :3].copy()
    if path is not None:
        from PIL import Image

        Image.fromarray(img).save(path)
    return img


def _fox_mask(img):
    bg = (np.array(BACKGROUND) * 255).round()
    return np.abs(img.astype(float) - bg).sum(axis=2) > 30


@pytest.mark.slow
def test_the_walking_fox_is_drawn_skinned_and_textured_where_the_camera_looks(window, tmp_path):
    from demo_game.skinning import SkinnedModel, procedural_matrices

    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    sim = Simulation(Terrain.flat(40.0))
    fox = sim.spawn(spec, x=0.0, z=0.0, heading_deg=90.0)
    sim.drive(fox, forward=1.0)
    sim.run(1.5)
    model = SkinnedModel(spec.rig)
    poses = procedural_matrices(sim, spec, [fox])
    assert poses.shape == (1, spec.rig.joint_count, 4, 4) and np.all(np.isfinite(poses))
    body = sim.pose(fox).body_position
    shot = tmp_path / "fox_procedural.png"
    img = _render(window, model, poses, body + [0.0, 0.35, 2.2], body, shot)
    mask = _fox_mask(img)
    # The fox fills a good part of the middle of the picture, and little of the border.
    assert mask[H // 4 : 3 * H // 4, W // 4 : 3 * W // 4].mean() > 0.2
    assert mask[:10].mean() < 0.05 and mask[-10:].mean() < 0.2
    # Its texture is mostly orange fur: red well above blue on the drawn pixels.
    fur = img[mask].astype(int)
    assert np.mean(fur[:, 0] > fur[:, 2] + 40) > 0.5
    model.delete()


@pytest.mark.slow
def test_the_fox_playing_its_own_walk_clip_is_drawn_beside_the_procedural_one(window, tmp_path):
    from demo_game.skinning import SkinnedModel, clip_matrices, procedural_matrices

    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    sim = Simulation(Terrain.flat(40.0))
    fox = sim.spawn(spec, x=-0.6, z=0.0)
    clip_fox = sim.spawn_animated(spec, "Walk", x=0.6, z=0.0)
    sim.drive(fox, forward=1.0)
    sim.run(1.0)
    model = SkinnedModel(spec.rig)
    poses = np.concatenate(
        [procedural_matrices(sim, spec, [fox]), clip_matrices(sim, spec, [clip_fox], "Walk")]
    )
    centre = (sim.pose(fox).body_position + sim.animated_pose(clip_fox)["position"]) / 2
    img = _render(window, model, poses, centre + [0.0, 0.5, 3.0], centre, tmp_path / "two_foxes.png")
    mask = _fox_mask(img)
    left, right = mask[:, : W // 2].mean(), mask[:, W // 2 :].mean()
    # Seen from ahead, the procedural fox (x = -0.6) is on the left and the clip fox (x = +0.6) on the right.
    assert left > 0.03 and right > 0.03
    # Drawn alone, each fox stays on its own half.
    only_clip = _fox_mask(_render(window, model, poses[1:], centre + [0.0, 0.5, 3.0], centre))
    assert only_clip[:, W // 2 :].mean() > 10 * max(only_clip[:, : W // 2 - 20].mean(), 1e-4)
    model.delete()


def test_a_generated_rig_draws_with_its_base_colour(window, tmp_path):
    from demo_game.skinning import SkinnedModel
    from ecs_loco.gltf.mesh import generated_rig

    spec = ecs_loco.reference_creature("spider")
    rig = generated_rig(spec)
    model = SkinnedModel(rig)
    rest = np.tile(rig.bind, (1, 1, 1, 1))
    img = _render(window, model, rest, [0.0, 1.5, 4.0], [0.0, -0.2, 0.0], tmp_path / "spider.png")
    mask = _fox_mask(img)
    assert mask.mean() > 0.05
    drawn = img[mask].astype(int)
    # Brownish body and legs: red >= green >= blue.
    assert np.mean((drawn[:, 0] >= drawn[:, 1] - 5) & (drawn[:, 1] >= drawn[:, 2] - 5)) > 0.8
    model.delete()


def test_a_rig_too_big_for_the_bone_uniforms_is_refused(window, tmp_path):
    from demo_game.skinning import MAX_BONES, SkinnedModel

    joints = [("J0", None, (0.0, 1.0, 0.0))] + [(f"J{k}", f"J{k - 1}", (0.0, 1.0, 0.01 * k)) for k in range(1, MAX_BONES + 2)]
    from ecs_loco.gltf.reader import read_model
    from ecs_loco.gltf.rig import Rig

    m = read_model(rigs.write_rig(tmp_path / "snake.glb", joints))
    rig = Rig(m.joint_names(), m.joint_parents(), m.bind, np.linalg.inv(m.bind), m.bind, 0, {}, m.meshes)
    with pytest.raises(ValueError, match=f"rig has {MAX_BONES + 2} joints"):
        SkinnedModel(rig)


@pytest.mark.slow
def test_the_model_showcase_walks_a_procedural_and_a_clip_fox_side_by_side(window, tmp_path):
    from demo_game.skinning import ModelShowcase

    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    show = ModelShowcase(Terrain.hills(40.0, amplitude=0.3, wavelength=8.0, seed=1), spec, 0.0, -4.0, 0.0, lap=6.0)
    assert show.clip == "Walk"
    show.tick(90)
    poses = show.poses()
    assert poses.shape == (2, spec.rig.joint_count, 4, 4) and np.all(np.isfinite(poses))
    proc, anim = poses[:, spec.rig.body_joint, :3, 3]
    # Side by side (the clip fox on the procedural one's left, +X), and at the clip's own pace.
    assert anim[0] - proc[0] == pytest.approx(show.gap, abs=0.15)
    assert abs(anim[2] - proc[2]) < 0.35
    centre = (proc + anim) / 2
    img = _render(window, show.model, poses, centre + [0.0, 0.6, 2.8], centre, tmp_path / "showcase.png")
    mask = _fox_mask(img)
    assert mask[:, : W // 2].mean() > 0.03 and mask[:, W // 2 :].mean() > 0.03
    # Past the lap length both start over.
    show.tick(400)
    assert np.hypot(*(show.sim.pose(show.proc).body_position - [0.0, 0.0, -4.0])[[0, 2]]) <= 6.0 + 0.1
    show.close()


@pytest.mark.slow
def test_the_demo_shows_a_model_given_on_the_command_line_and_m_toggles_it():
    from pyglet.window import key

    from demo_game.app import App

    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    app = App(480, 270, creature="spider", twins=False, gallery=False, visible=False, model=spec)
    try:
        assert "model" in app.scene.names and "model" not in app.scene.hidden
        app.run_frames(20)
        shown = app.pixels()
        app.window.dispatch_event("on_key_press", key.M, 0)  # queued, then delivered by the event pump
        app.window.dispatch_events()
        assert "model" in app.scene.hidden
        app.run_frames(1)
        hidden = app.pixels()
        # The foxes were drawn: hiding them changes part of the picture, and not the whole of it.
        changed = np.abs(shown.astype(int) - hidden.astype(int)).sum(axis=2) > 30
        assert 0.001 < changed.mean() < 0.5
        app.window.dispatch_event("on_key_press", key.M, 0)
        app.window.dispatch_events()
        assert "model" not in app.scene.hidden
        assert np.all(np.isfinite(app.showcase.poses()))
    finally:
        app.close()


def test_a_bad_model_file_on_the_command_line_exits_with_its_message(tmp_path, capsys):
    from demo_game.__main__ import main

    bad = tmp_path / "nothing.glb"
    bad.write_text("not a model")
    assert main(["--headless", "--frames", "1", "--model", str(bad)]) == 2
    assert "nothing.glb: not a glTF file" in capsys.readouterr().err
