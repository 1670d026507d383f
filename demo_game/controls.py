"""The demo's keys and mouse: the bindings, and the App's event handlers and the actions they start.

:class:`Controls` is a part of :class:`demo_game.app.App` (its base): its
handlers read and set the app's ``world``, ``camera``, ``hud``, ``scene``,
``paused``, ``debug_views``, ``model_spec`` and ``showcase``.
"""

from __future__ import annotations

import math

from pyglet.window import key, mouse

from demo_game import features as ft
from demo_game.camera import DIST_MAX, DIST_MIN
from demo_game.world import CREATURES

__all__ = ["ADJUST_KEYS", "CREATURE_KEYS", "DEBUG_KEYS", "FEATURE_KEYS", "MODEL_FRAMING", "MODEL_PITCH_DEG",
           "MODEL_VIEW_DEG", "Controls"]

#: The model view: camera distance per metre of the pair's extent, its pitch, and its compass offset (deg)
#: from the pair's heading (0 would be behind them, 180 in front; 140 sees faces and gait at once).
MODEL_FRAMING = 1.6
MODEL_PITCH_DEG = 18.0
MODEL_VIEW_DEG = 140.0
DEBUG_KEYS = {key._5: "targets", key._6: "rays", key._7: "awareness", key._8: "com", key._9: "support",
              key._0: "traversability", key.O: "capsules", key.F: "footfall"}
CREATURE_KEYS = {key._1: 0, key._2: 1, key._3: 2, key._4: 3}
#: F1..F6: the feature switches (Body fields, see demo_game.features), on every procedural creature.
FEATURE_KEYS = {getattr(key, f.key): f.switch for f in ft.FEATURES}
ADJUST_KEYS = {key.Z: ("step_size_scale", -1), key.X: ("step_size_scale", 1), key.C: ("step_height", -1),
               key.V: ("step_height", 1), key.B: ("body_weight", -1), key.N: ("body_weight", 1)}


class Controls:
    """The App's pyglet event handlers (``on_*``, found by ``window.push_handlers(app)``) and the actions
    behind its keys: spawning at the camera's focus, showing the ``--model`` pair, framing it."""

    def on_key_press(self, symbol, modifiers):
        if symbol == key.SPACE:
            self.paused = not self.paused
        elif symbol == key.PERIOD and self.paused:
            self.world.tick()
        elif symbol == key.H:
            self.hud.toggle_help()
        elif symbol == key.I:
            self.hud.toggle_features()
        elif symbol == key.G:
            self.world.set_dust(not self.world.dust_on)
        elif symbol in FEATURE_KEYS:
            self.world.toggle_feature(FEATURE_KEYS[symbol])
            if self.showcase is not None:
                self.showcase.set_features(self.world.features)
        elif symbol == key.K:
            self.world.set_twins(not self.world.twins_on)
        elif symbol == key.M:
            self.toggle_model()
        elif symbol == key.L:
            if self.showcase is not None:
                self.showcase.toggle_layer()
        elif symbol in DEBUG_KEYS:
            self.debug_views ^= {DEBUG_KEYS[symbol]}
        elif symbol in CREATURE_KEYS:
            self.spawn_at_focus(CREATURES[CREATURE_KEYS[symbol]])
        elif symbol in ADJUST_KEYS:
            name, steps = ADJUST_KEYS[symbol]
            self.world.adjust(name, steps)

    def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
        if buttons & (mouse.LEFT | mouse.RIGHT):
            self.camera.orbit(dx, dy)

    def on_mouse_scroll(self, x, y, scroll_x, scroll_y):
        self.camera.zoom(scroll_y)

    def on_resize(self, width, height):
        self.hud.resize(width, height)

    def on_draw(self):
        self.render()

    def spawn_at_focus(self, name: str) -> None:
        """Replace the player's creature with ``name`` at the ground point the camera looks at."""
        f = self.camera.focus
        self.world.spawn_player(name, float(f[0]), float(f[2]), math.degrees(self.camera.yaw))

    def toggle_model(self) -> None:
        """Show the ``--model`` creature pair beside the camera's focus, or hide it."""
        if self.model_spec is None:
            return
        from demo_game.skinning import ModelShowcase

        if self.showcase is not None and "model" not in self.scene.hidden:
            self.scene.hidden.add("model")  # the camera eases back to the player (see update)
            return
        f, yaw = self.camera.focus, self.camera.yaw
        # On the player's right (its twin walks on its left), a little ahead.
        right, ahead = (-math.cos(yaw), math.sin(yaw)), (math.sin(yaw), math.cos(yaw))
        x, z = f[0] + 2.2 * right[0] + 1.0 * ahead[0], f[2] + 2.2 * right[1] + 1.0 * ahead[1]
        start = (float(x), float(z), math.degrees(yaw))
        if self.showcase is None:
            try:
                self.showcase = ModelShowcase(self.level.terrain, self.model_spec, *start)
            except ValueError:  # beside the focus is off the level
                sx, sz = self.level.spawn
                self.showcase = ModelShowcase(self.level.terrain, self.model_spec, sx, sz, start[2])
            self.scene.add(self.showcase, "model", before="sky")
        else:
            self.showcase.start = start
            self.showcase.restart()
        self.showcase.set_features(self.world.features)
        self.scene.hidden.discard("model")
        self.frame_model()

    def frame_model(self) -> None:
        """Point the camera at the shown model pair, from their front quarter, near enough to fill the view."""
        if self._player_view is None:
            self._player_view = (self.camera.distance, self.camera.pitch)
        s = self.showcase
        self.camera.distance = min(DIST_MAX, max(DIST_MIN, MODEL_FRAMING * s.span()))
        self.camera.pitch = math.radians(MODEL_PITCH_DEG)
        self.camera.yaw = math.radians(s.start[2] + MODEL_VIEW_DEG)
        self.camera.snap(s.centre())
