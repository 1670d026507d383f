"""The window, the fixed-tick loop, input and the per-frame draw.

Import only after ``pyglet.options['headless']`` is settled (see ``__main__``).

The loop: each frame adds its real duration to an accumulator (the first
frame's duration dropped, any long frame's clamped to :data:`MAX_FRAME`),
runs whole simulation ticks of ``sim.dt`` while the accumulator holds one,
then draws the creatures blended between the last two ticks by the fraction
of a tick the accumulator still holds (:meth:`DemoWorld.pose_at`), so motion
is smooth at any frame rate and behaviour does not depend on it. The game
keeps real time whenever the ticks fit: up to :data:`MAX_TICKS_PER_FRAME` a
frame and :data:`TICK_BUDGET` seconds of ticking; beyond that it drops the
rest of the backlog instead of spiralling, and the HUD says the game runs in
slow motion, and by how much (:meth:`App.pace`).
"""

from __future__ import annotations

import collections
import math
import sys
import time

import numpy as np
import pyglet
from pyglet import gl
from pyglet.window import key

from demo_game import debug, instances, render
from demo_game.camera import OrbitCamera
from demo_game.controls import (
    ADJUST_KEYS,
    CREATURE_KEYS,
    DEBUG_KEYS,
    FEATURE_KEYS,
    MODEL_FRAMING,
    MODEL_PITCH_DEG,
    MODEL_VIEW_DEG,
    Controls,
)
from demo_game.frame_stats import WARMUP_FRAMES, summarise
from demo_game.hud import Hud
from demo_game.level import Level, ShadowGround, build_level
from demo_game.level_draw import FEATURE_GRID, FeatureMeshes, static_rows
from demo_game.meshes import box, disc, level_mesh, sphere, tapered_cylinder, terrain_grid
from demo_game.readout import FOOTFALL_HEIGHT, FOOTFALL_ROW_MAX, FOOTFALL_ROW_MIN, SLOW_MOTION_BELOW, Readout
from demo_game.world import DemoWorld
from ecs_loco.core import jit
from ecs_loco.extras import require

# The key bindings, the HUD's figures, the level's drawables, WARMUP_FRAMES and summarise are importable
# from here too.

#: A frame longer than this (s) counts as this long: a stall (a window drag, a debugger) is not replayed.
MAX_FRAME = 0.1
#: Most ticks one frame runs: enough to keep real time down to 1 / MAX_FRAME frames a second at 60 Hz.
MAX_TICKS_PER_FRAME = 6
#: Seconds of ticking after which a frame stops starting ticks (the longest frame it replays): when ticks
#: cost more than they simulate, catching up would only slow the frames further, so the game goes into
#: (reported) slow motion instead.
TICK_BUDGET = MAX_FRAME
#: Real seconds over which :meth:`App.pace` measures how fast the game runs (for the HUD's slow-motion line).
PACE_WINDOW = 1.0


def new_window(width: int, height: int, visible: bool = True, **kwargs) -> pyglet.window.Window:
    """A resizable ``width`` x ``height`` window with an OpenGL 3.3 core context (the driver's default context
    when it offers no such config); ``kwargs`` go to ``pyglet.window.Window``.

    The demo never runs ``pyglet.app.run`` (see :meth:`App.run`), so a window
    can be built at any time, after any number of interactive runs.
    """
    config = gl.Config(double_buffer=True, depth_size=24, major_version=3, minor_version=3, forward_compatible=True)
    kwargs = {"caption": "ecs-loco demo", "resizable": True, "vsync": False, **kwargs}
    try:
        return pyglet.window.Window(width, height, visible=visible, config=config, **kwargs)
    except pyglet.window.NoSuchConfigException:
        return pyglet.window.Window(width, height, visible=visible, **kwargs)


class App(Controls, Readout):
    """The demo: a window (or headless pbuffer), a :class:`DemoWorld`, a camera and a :class:`render.Scene`.

    Its input handlers come from :class:`~demo_game.controls.Controls`, its
    HUD lines from :class:`~demo_game.readout.Readout`.

    :meth:`frame` runs one frame (update + draw) and is what both the
    interactive loop and the headless modes call.
    """

    def __init__(self, width: int = 1280, height: int = 720, creature: str = "spider", crowd: int = 0,
                 twins: bool = True, gallery: bool = True, level: Level | None = None, seed: int = 0,
                 visible: bool = True, world: DemoWorld | None = None, model=None,
                 features: dict[str, bool] | None = None) -> None:
        self.window = new_window(width, height, visible=visible)
        self.keys = key.KeyStateHandler()
        self.window.push_handlers(self)
        self.window.push_handlers(self.keys)
        self.level = world.level if world is not None else (level or build_level())
        self.world = world or DemoWorld(self.level, creature=creature, crowd=crowd, twins=twins, gallery=gallery,
                                        seed=seed, features=features)
        if world is not None:
            for k, v in (features or {}).items():
                self.world.set_feature(k, v)
        #: (forward, strafe, turn, sprint) that replaces the keys when set (benchmarks, demos).
        self.autodrive: tuple | None = None
        self.camera = OrbitCamera()
        pos, yaw = self.world.player_pose()
        self.camera.yaw = yaw
        self.camera.snap(pos)
        if crowd:
            self.camera.distance, self.camera.pitch = 26.0, math.radians(35.0)
        self.paused = False
        self.debug_views: set[str] = set()
        self._bone_pairs: tuple | None = None  # (world generation, pairs) for the capsules view
        self.shadow_ground = ShadowGround(self.level) if self.level.features is not None else None
        self.accumulator = 0.0
        self.first_frame = True
        #: The kernels are being compiled in the background (the ticks run on numpy until the compile ends).
        self.compiling = jit.background_done() is False
        #: Headless frames overlap the drawing of one frame with the ticks of the next (see :meth:`render`).
        self.pipelined = True
        #: (real seconds, game seconds) of the recent frames, for the HUD's slow-motion line.
        self.recent_pace: collections.deque = collections.deque(maxlen=600)
        self.timings: list[tuple[float, float, float, int]] = []  # frame, sim, render ms; ticks
        self._build_scene()
        self.hud = Hud(*self.window.get_size())
        self._hud_time = 0.0
        #: A loaded glTF creature (``--model``): walking procedurally beside its own clip, M toggles.
        self.model_spec = model
        self.showcase = None
        #: The camera's (distance, pitch) on the player, put back when the model is hidden.
        self._player_view: tuple[float, float] | None = None
        if model is not None:
            self.toggle_model()

    # ------------------------------------------------------------------ set-up

    def _build_scene(self) -> None:
        lit = render.program(render.LIT_VS, render.LIT_FS)
        grid = render.program(render.GRID_VS, render.GRID_FS)
        t = self.level.heightfield
        lit_lo = render.program(render.LIT_LO_VS, render.LIT_FS)
        kinds = {"sphere": sphere(12, 8), "sphere_lo": sphere(8, 5), "joint": sphere(6, 4),
                 "cylinder": tapered_cylinder(7), "cylinder_lo": tapered_cylinder(4), "box": box()}
        # Creatures and debug spheres: one instanced draw per mesh kind, refilled every frame.
        self.meshes = {k: render.InstancedMesh(m, lit_lo if k.endswith("_lo") else lit) for k, m in kinds.items()}
        # The level's obstacles and trees: uploaded once, drawn with the world grid where they may be in view.
        static = static_rows(self.level)
        self.static_meshes = {
            k: render.CulledInstances(instances.Batch.stack(getattr(static, k)), kinds[k], grid,
                                      coarse=kinds["sphere_lo"] if k == "sphere" else None)
            for k in ("sphere", "cylinder", "box")
        }
        self.static_shadows = instances.Batch.stack(static.shadow)
        self.shadows = render.BlobShadows(disc(10), render.program(render.SHADOW_VS, render.SHADOW_FS))
        self.lines = render.LineBatch()
        self.dust = render.TranslucentMesh(kinds["joint"], lit)
        scene = render.Scene()
        if self.level.meshes or t is None:  # a glTF level: its triangles as they are, one level of detail
            scene.add(render.TerrainDrawable([level_mesh(self.level.meshes)], near=()), "terrain")
        else:
            levels = [terrain_grid(t.heights, t.cell_size, t.origin, step=k, tile=20 // k, skirt=0.3 * k)
                      for k in (1, 2, 4)]
            # (full detail up to 10 m, half to 24 m, a quarter beyond)
            scene.add(render.TerrainDrawable(levels, near=(10.0, 24.0)), "terrain")
        for name, m in self.static_meshes.items():
            scene.add(m, "level_" + name)
        self.features = FeatureMeshes(self.level, grid)
        scene.add(self.features, "features")
        for name, m in self.meshes.items():
            scene.add(m, name)
        scene.add(render.Sky(), "sky")
        scene.add(self.shadows, "shadows")
        scene.add(self.dust, "dust")
        scene.add(self.lines, "debug_lines")
        self.scene = scene

    # ------------------------------------------------------------------ frame

    def update(self, dt: float) -> tuple[float, int]:
        """Advance by ``dt`` real seconds: input, whole ticks, camera. Returns (sim ms, ticks)."""
        real = max(float(dt), 0.0)
        dt = min(real, MAX_FRAME)
        if self.first_frame:  # the first frame includes start-up: don't replay it as game time
            dt, self.first_frame = min(dt, self.world.sim.dt), False
            real = dt
        k = self.keys
        forward = float(k[key.W]) - float(k[key.S])
        strafe = float(k[key.D]) - float(k[key.A])
        turn = float(k[key.E]) - float(k[key.Q])
        sprint = bool(k[key.LSHIFT] or k[key.RSHIFT])
        if self.autodrive is not None:
            forward, strafe, turn, sprint = self.autodrive
        self.world.drive(forward, strafe, turn, sprint)
        if self.compiling and jit.background_done() is not False:  # between ticks: each tick on one path
            self.compiling = False
            print("demo_game: the kernels are compiled; the ticks run on them from now", file=sys.stderr)
        ticks = 0
        t0 = time.perf_counter()
        step = self.world.sim.dt
        if not self.paused:
            self.accumulator += dt
            while (self.accumulator >= step and ticks < MAX_TICKS_PER_FRAME
                   and time.perf_counter() - t0 < TICK_BUDGET):
                self.world.tick()
                self.accumulator -= step
                ticks += 1
            # What could not be run this frame is dropped (slow motion), keeping at most one tick's worth.
            self.accumulator = min(self.accumulator, step)
            if self.showcase is not None and ticks and "model" not in self.scene.hidden:
                self.showcase.tick(ticks)
            self.recent_pace.append((real, ticks * step))
        sim_ms = (time.perf_counter() - t0) * 1e3
        if self.showcase is not None and "model" not in self.scene.hidden:  # the model view follows the pair
            self.camera.follow(self.showcase.centre(), dt)
        else:
            if self._player_view is not None:  # back from the model view: ease to the player's range and pitch
                a = 1.0 - math.exp(-dt / self.camera.follow_time)
                d, p = self._player_view
                self.camera.distance += a * (d - self.camera.distance)
                self.camera.pitch += a * (p - self.camera.pitch)
                if abs(d - self.camera.distance) < 1e-3 and abs(p - self.camera.pitch) < 1e-4:
                    self.camera.distance, self.camera.pitch = d, p
                    self._player_view = None
            blend = self.blend_fraction()
            pos = self.world.drawn_player_position(blend)
            yaw = self.world.player_pose()[1]
            R = self.world.drawn_player_rotation(blend)
            self.camera.follow(pos, dt, heading=yaw, moving=abs(forward) > 0 or abs(strafe) > 0,
                               body_up=None if R is None else R[:, 1], body_forward=None if R is None else R[:, 2],
                               ground=self.world.sim.terrain)
        return sim_ms, ticks

    def blend_fraction(self) -> float:
        """How far the drawn pose is from the last tick but one toward the last (1 while paused)."""
        if self.paused:
            return 1.0
        return min(max(self.accumulator / self.world.sim.dt, 0.0), 1.0)

    def pace(self, window: float = PACE_WINDOW) -> float:
        """Game seconds per real second over the last ``window`` real seconds of running frames (1.0 if none)."""
        real = game = 0.0
        for r, g in reversed(self.recent_pace):
            real += r
            game += g
            if real >= window:
                break
        return game / real if real > 0 else 1.0

    def frame_uniforms(self) -> render.FrameUniforms:
        w, h = self.window.get_framebuffer_size()
        return render.FrameUniforms(view_proj=self.camera.view_proj(w / max(h, 1)), camera_pos=self.camera.eye,
                                    viewport=(w, h))

    def render(self, finish: bool = True) -> float:
        """Draw the frame; returns render ms (instance building, upload, GL calls, and with ``finish`` the
        wait for the drawing to complete).

        Without ``finish`` the frame is only flushed: a software rasteriser
        (Mesa's llvmpipe) then draws it on its own threads while the next
        frame's ticks run, and a frame waits only when it reuses what the
        last one still draws from.
        """
        t0 = time.perf_counter()
        w = self.world.sim.world
        pose = self.world.pose_at(self.blend_fraction())
        plan = self.world.plan()
        eye = self.camera.eye
        frame = self.frame_uniforms()
        batch = plan.build(w, eye=eye, pose=pose, view_proj=frame.view_proj, ground=self.shadow_ground)
        batch.shadow.append(self.static_shadows)
        pts, cols, dbg_spheres = debug.build(w, plan, self.debug_views)
        batch.joint.append(dbg_spheres)
        if "capsules" in self.debug_views and w.L:
            if self._bone_pairs is None or self._bone_pairs[0] != w.generation:
                self._bone_pairs = (w.generation, debug.bone_pairs(w.chain_root[w.limb_body], w.joint_count - 1))
            cyl, caps = debug.capsule_rows(w, self._bone_pairs[1])
            batch.cylinder.append(cyl)
            batch.joint.append(caps)
        self.show_footfall()
        for name, mesh in self.meshes.items():
            mesh.set_instances(instances.Batch.stack(getattr(batch, name)))
        self.shadows.set_instances(instances.Batch.stack(batch.shadow))
        self.lines.set_lines(pts, cols)
        self.dust.set_instances(self.world.dust.rows(eye) if self.world.dust_on else np.zeros((0, instances.ROW)))
        platform = self.world.platform_matrix(self.blend_fraction())
        if platform is not None:
            self.features.place("platform", platform)
        self.window.switch_to()
        gl.glClearColor(*render.SKY_HORIZON, 1.0)
        self.window.clear()
        self.scene.draw(frame)
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
        self.hud.draw()
        gl.glDisable(gl.GL_BLEND)
        if finish:
            gl.glFinish()
        else:
            gl.glFlush()
        return (time.perf_counter() - t0) * 1e3

    def frame(self, dt: float, finish: bool = True) -> tuple[float, float, int]:
        """One frame: pump window events, update by ``dt`` seconds, refresh the HUD, draw.

        Returns (sim ms, render ms, ticks).
        """
        self.window.dispatch_events()
        sim_ms, ticks = self.update(dt)
        self._hud_time += dt
        if self._hud_time > 0.25 or not self.timings:
            self.hud.set_lines(self.hud_text())
            self._hud_time = 0.0
        render_ms = self.render(finish=finish)
        return sim_ms, render_ms, ticks

    def _tick_interactive(self, dt: float) -> None:
        sim_ms, render_ms, ticks = self.frame(dt, finish=False)
        self.window.flip()
        self.timings.append((dt * 1e3, sim_ms, render_ms, ticks))
        self.window.invalid = False

    def run(self) -> None:
        """The interactive loop: a frame every 1/60 s on pyglet's clock, until the window is closed or
        ``pyglet.app.exit()`` is called.

        The loop is the demo's own (pyglet's documented manual dispatch: tick
        the clock, let :meth:`frame` pump the window's events) rather than
        ``pyglet.app.run``, whose exit leaves windows built afterwards
        dispatching their first resize before their GL state exists.
        """
        clock = pyglet.clock.get_default()
        loop = pyglet.app.event_loop
        loop.has_exit = False
        self.window.has_exit = False
        pyglet.clock.schedule_interval(self._tick_interactive, 1 / 60)
        try:
            while not (loop.has_exit or self.window.has_exit):
                clock.tick()
                wait = clock.get_sleep_time(True)
                if wait:
                    time.sleep(wait)
        finally:
            pyglet.clock.unschedule(self._tick_interactive)

    def run_frames(self, frames: int, screenshot: str | None = None, on_frame=None) -> list[tuple]:
        """Headless: ``frames`` frames as fast as possible, real time between them; optional PNG at the end."""
        last = time.perf_counter()
        for i in range(frames):
            start = time.perf_counter()
            dt = start - last
            last = start
            sim_ms, render_ms, ticks = self.frame(dt if i else 1 / 60, finish=not self.pipelined)
            if screenshot and i == frames - 1:
                self.save_screenshot(screenshot)
            self.window.flip()
            self.timings.append(((time.perf_counter() - start) * 1e3, sim_ms, render_ms, ticks))
            if on_frame:
                on_frame(i)
        return self.timings

    def pixels(self) -> np.ndarray:
        """The current back buffer ``(H, W, 3)`` uint8, top row first (call after :meth:`render`)."""
        w, h = self.window.get_framebuffer_size()
        return render.read_pixels(w, h)

    def save_screenshot(self, path: str) -> None:
        require("demo", "saving a screenshot")
        from PIL import Image

        Image.fromarray(self.pixels()).save(path)

    def stats(self) -> dict:
        """Summary of the recorded frames (frame ms is wall time per frame)."""
        out = summarise(self.timings, creatures=self.world.counts(), tick_s=self.world.sim.dt)
        out["features"] = dict(self.world.features)
        out["dust"] = self.world.dust_on
        return out

    def close(self) -> None:
        if self.showcase is not None:
            self.showcase.close()
        self.world.sim.close()
        self.window.close()

