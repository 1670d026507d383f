"""On-screen text: frame timings, the creature and its live parameters, the help panel."""

from __future__ import annotations

import pyglet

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
    ("Z / X", "step size - / +"),
    ("C / V", "step height - / +"),
    ("B / N", "body weight - / +"),
    ("Space", "pause"),
    (".", "one tick while paused"),
] + [(k, d) for _, k, d in VIEWS] + [
    ("H", "this help"),
    ("Esc", "quit"),
]


class Hud:
    def __init__(self, width: int, height: int) -> None:
        self.batch = pyglet.graphics.Batch()
        self.font = {"font_name": None, "font_size": 12, "batch": self.batch}
        self.lines = [
            pyglet.text.Label("", x=12, y=height - 22 - 20 * i, color=(255, 255, 255, 235), **self.font)
            for i in range(4)
        ]
        self.shadow_lines = [
            pyglet.text.Label("", x=13, y=height - 23 - 20 * i, color=(0, 0, 0, 160), **self.font)
            for i in range(4)
        ]
        self.top_back = pyglet.shapes.Rectangle(0, height - 88, 800, 88, color=(10, 14, 24, 90), batch=self.batch,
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
        self.hint = pyglet.text.Label("H: help", x=12, y=12, color=(255, 255, 255, 220), font_name=None,
                                      font_size=11, batch=self.batch, group=pyglet.graphics.Group(order=1))
        self.show_help = False
        self._show_help(False)
        self.resize(width, height)

    def resize(self, width: int, height: int) -> None:
        if hasattr(self, "top_back"):
            self.top_back.y = height - 88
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

    def toggle_help(self) -> None:
        self.show_help = not self.show_help
        self._show_help(self.show_help)

    def draw(self) -> None:
        self.batch.draw()
