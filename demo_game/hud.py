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
    ("1 2 3 4", "spider, mech spider, alien crab, centipede (spawned where the camera looks)"),
    ("K", "keyframe twins on/off (bluish tint)"),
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
        for s in self.shadow_lines:  # drawn first: a drop shadow keeps the text readable on the sky
            s.group = pyglet.graphics.Group(order=0)
        for lab in self.lines:
            lab.group = pyglet.graphics.Group(order=1)
        help_text = "\n".join(f"{k:>10}   {d}" for k, d in HELP)
        self.help = pyglet.text.Label(
            help_text, x=12, y=12, anchor_y="bottom", multiline=True, width=640, color=(255, 255, 255, 240),
            font_name=None, font_size=11, batch=self.batch, group=pyglet.graphics.Group(order=1),
        )
        self.hint = pyglet.text.Label("H: help", x=12, y=12, color=(255, 255, 255, 220), font_name=None,
                                      font_size=11, batch=self.batch, group=pyglet.graphics.Group(order=1))
        self.show_help = False
        self.help.visible = False
        self.resize(width, height)

    def resize(self, width: int, height: int) -> None:
        for i, (lab, sh) in enumerate(zip(self.lines, self.shadow_lines)):
            lab.y = height - 22 - 20 * i
            sh.y = lab.y - 1

    def set_lines(self, texts: list[str]) -> None:
        for i, lab in enumerate(self.lines):
            t = texts[i] if i < len(texts) else ""
            if lab.text != t:
                lab.text = t
                self.shadow_lines[i].text = t

    def toggle_help(self) -> None:
        self.show_help = not self.show_help
        self.help.visible = self.show_help
        self.hint.visible = not self.show_help

    def draw(self) -> None:
        self.batch.draw()
