"""On-screen text: frame timings, the creature and its live parameters, the feature switches,
the help panel (H) and the feature explanation panel (I; its text is :mod:`demo_game.features`)."""

from __future__ import annotations

import pyglet

from demo_game import features as ft
from demo_game.debug import VIEWS

HELP = [
    ("W / S", "walk forward / back"),
    ("A / D", "strafe left / right"),
    ("Q / E", "turn left / right"),
    ("Shift", "sprint"),
    ("mouse drag", "orbit the camera"),
    ("wheel", "zoom"),
    ("1 2 3 4", "spider, mech spider, alien crab, centipede (at the camera focus)"),
    ("K", "keyframe twins on/off (bluish tint)"),
    ("M", "--model creature: procedural beside its own clip, on/off"),
    ("L", "--model creature: its first clip layered on the procedural one's body, on/off"),
    ("Z / X", "step size - / +"),
    ("C / V", "step height - / +"),
    ("B / N", "body weight - / +"),
    (f"{ft.FEATURES[0].key}-{ft.FEATURES[-1].key}", "switches on every creature: " + ", ".join(f.label for f in ft.FEATURES)),
    ("I", "what each switch does, what to look at"),
    ("G", "footstep dust puffs on/off"),
    ("Space", "pause"),
    (".", "one tick while paused"),
] + [(k, d) for _, k, d in VIEWS] + [
    ("H", "this help"),
    ("Esc", "quit"),
]

#: Status lines at the top, and the height of their backdrop (px).
LINES = 5
TOP = 22 + 20 * LINES - 12
#: Width of the explanation panel (px).
PANEL_WIDTH = 600


class Hud:
    def __init__(self, width: int, height: int) -> None:
        self.batch = pyglet.graphics.Batch()
        self.font = {"font_name": None, "font_size": 12, "batch": self.batch}
        self.lines = [
            pyglet.text.Label("", x=12, y=height - 22 - 20 * i, color=(255, 255, 255, 235), **self.font)
            for i in range(LINES)
        ]
        self.shadow_lines = [
            pyglet.text.Label("", x=13, y=height - 23 - 20 * i, color=(0, 0, 0, 160), **self.font)
            for i in range(LINES)
        ]
        self.top_back = pyglet.shapes.Rectangle(0, height - TOP, 860, TOP, color=(10, 14, 24, 90), batch=self.batch,
                                                group=pyglet.graphics.Group(order=0))
        for s in self.shadow_lines:  # drawn first: a drop shadow keeps the text readable on the sky
            s.group = pyglet.graphics.Group(order=0)
        for lab in self.lines:
            lab.group = pyglet.graphics.Group(order=1)
        back, front = pyglet.graphics.Group(order=0), pyglet.graphics.Group(order=1)
        common = {"y": 22, "anchor_y": "bottom", "multiline": True, "font_name": None, "font_size": 11,
                  "batch": self.batch, "group": front}
        # Keys right-aligned in one column, what they do in the next: readable in any font.
        self.help_keys = pyglet.text.Label("\n".join(k for k, _ in HELP), x=112, width=100, align="right",
                                           anchor_x="right", color=(255, 225, 140, 255), **common)
        self.help = pyglet.text.Label("\n".join(d for _, d in HELP), x=126, width=560,
                                      color=(255, 255, 255, 245), **common)
        self.help_back = pyglet.shapes.Rectangle(8, 12, 640, self.help.content_height + 20,
                                                 color=(10, 14, 24, 170), batch=self.batch, group=back)
        self.hint = pyglet.text.Label("H: help    I: what the F1-F6 switches do", x=12, y=12, color=(255, 255, 255, 220), font_name=None,
                                      font_size=11, batch=self.batch, group=pyglet.graphics.Group(order=1))
        self.show_help = False
        self._show_help(False)
        # The explanation panel: top right, under the status lines' height.
        text = ft.panel_text()
        self.features = pyglet.text.Label("\n".join(text), x=0, y=0, anchor_y="top", multiline=True,
                                          width=PANEL_WIDTH - 24, font_name=None, font_size=10,
                                          color=(255, 255, 255, 245), batch=self.batch, group=front)
        self.features_back = pyglet.shapes.Rectangle(0, 0, PANEL_WIDTH, self.features.content_height + 20,
                                                     color=(10, 14, 24, 185), batch=self.batch, group=back)
        self.show_features = False
        self._show_features(False)
        self.resize(width, height)

    def resize(self, width: int, height: int) -> None:
        if hasattr(self, "features"):
            x0 = max(width - PANEL_WIDTH - 8, 8)
            top = height - TOP - 8
            self.features_back.x, self.features_back.y = x0, top - self.features_back.height
            self.features.x, self.features.y = x0 + 12, top - 10
        if hasattr(self, "top_back"):
            self.top_back.y = height - TOP
        for i, (lab, sh) in enumerate(zip(self.lines, self.shadow_lines)):
            lab.y = height - 22 - 20 * i
            sh.y = lab.y - 1

    def set_lines(self, texts: list[str]) -> None:
        for i, lab in enumerate(self.lines):
            t = texts[i] if i < len(texts) else ""
            if lab.text != t:
                lab.text = t
                self.shadow_lines[i].text = t

    def _show_help(self, on: bool) -> None:
        self.help.visible = self.help_keys.visible = self.help_back.visible = on
        self.hint.visible = not on

    def _show_features(self, on: bool) -> None:
        self.features.visible = self.features_back.visible = on

    def toggle_features(self) -> None:
        """The I panel: what each feature switch does and what to look at."""
        self.show_features = not self.show_features
        self._show_features(self.show_features)

    def toggle_help(self) -> None:
        self.show_help = not self.show_help
        self._show_help(self.show_help)

    def draw(self) -> None:
        self.batch.draw()
